//! The moving root: the joint whose translation carries the body, its path in the world and its
//! heading, and the body's size from the skeleton (docs/design.md, "The root").
//!
//! Files from motion-capture pipelines (CMU) make the hips the hierarchy's root. Files exported
//! by game engines and animation tools often put a static root bone above the hips, at the
//! origin with all-zero channels; the hips, its child, carry the translation and the heading.
//! [`Clip::moving_root`] finds the moving one from the data: the topmost node whose translation
//! track varies.
//!
//! World position and rotation of the moving root come from forward kinematics along its chain
//! of ancestors (a static bone's constant rotation, e.g. an exporter's Z-up to Y-up turn, is
//! applied): `R_k = R_{k-1} · E_k`, `p_k = p_{k-1} + R_{k-1} · t_k`, where `E_k` is node k's
//! rotation from its Euler channels in the file's order (intrinsic: `Zrotation Yrotation
//! Xrotation` is `Rz · Ry · Rx`) and `t_k` its translation channels or else its rest offset.
//! Y is up, as in BVH and ASF files from CMU and most exporters.

use morphmatch_core::motion::{JointKind, Sample};

use super::{Clip, ClipError};

/// A 3x3 rotation, row-major.
type Mat = [[f32; 3]; 3];

const IDENTITY: Mat = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The moving root's path: its world position and the yaw of its forward axis, a frame each.
#[derive(Debug, Clone, PartialEq)]
pub struct RootPath {
    /// World positions, in the file's units.
    pub positions: Vec<Sample>,
    /// Per frame, the yaw (radians, about +y, 0 facing +z) of the root's forward axis (+z of
    /// its frame) projected on the ground plane.
    pub headings: Vec<f32>,
}

/// A track varies when its range on some axis exceeds this share of its largest magnitude (or
/// this much, for a track near zero): a static bone's channels are constant.
const VARIES: f32 = 1e-5;

impl Clip {
    /// The index (in [`Clip::translations`]) of the moving root's track: the track of joint
    /// `name` when given, else the topmost node (fewest ancestors in the skeleton, then file
    /// order) whose translation varies over the clip; the first track when none varies. `None`
    /// for a clip without translation tracks.
    ///
    /// # Errors
    /// [`ClipError::NoJoint`] for a `name` the clip does not know, [`ClipError::NoTranslation`]
    /// for a joint without translation channels.
    pub fn moving_root(&self, name: Option<&str>) -> Result<Option<usize>, ClipError> {
        if let Some(n) = name {
            return match self.tracks.iter().position(|t| t.joint == n) {
                Some(i) => Ok(Some(i)),
                None if self.joint_index(n).is_some()
                    || self.skeleton.iter().any(|s| s.name == n) =>
                {
                    Err(ClipError::NoTranslation(n.to_string()))
                }
                None => Err(ClipError::NoJoint(n.to_string())),
            };
        }
        if self.tracks.is_empty() {
            return Ok(None);
        }
        let depth = |joint: &str| -> usize {
            match self.skeleton.iter().position(|s| s.name == joint) {
                Some(i) => self.ancestors(i).len(),
                None => 0,
            }
        };
        let mut order: Vec<usize> = (0..self.tracks.len()).collect();
        order.sort_by_key(|&i| depth(&self.tracks[i].joint));
        Ok(Some(
            order
                .into_iter()
                .find(|&i| varies(&self.tracks[i].series))
                .unwrap_or(0),
        ))
    }

    /// The skeleton indices of node `i`'s ancestors, its parent first (cycles cut).
    fn ancestors(&self, i: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut at = self.skeleton.get(i).and_then(|n| n.parent);
        while let Some(p) = at {
            if p >= self.skeleton.len() || out.contains(&p) || p == i {
                break;
            }
            out.push(p);
            at = self.skeleton[p].parent;
        }
        out
    }

    /// The moving root's height above the lowest point of its descendants in the rest pose, from
    /// the skeleton's offsets (Y up), in the file's units: the hip height of a standing body.
    /// `None` without a skeleton, or when the skeleton does not reach below the root.
    pub fn body_height(&self, track: usize) -> Option<f32> {
        let joint = &self.tracks.get(track)?.joint;
        let root = self.skeleton.iter().position(|s| &s.name == joint)?;
        // Rest heights relative to the root, parents before children (file order is depth first,
        // but a parent index is not trusted to come first).
        let n = self.skeleton.len();
        let mut lowest = 0.0f32;
        for i in 0..n {
            if i == root {
                continue;
            }
            let chain = self.ancestors(i);
            let Some(k) = chain.iter().position(|&a| a == root) else {
                continue;
            };
            let y: f32 = std::iter::once(i)
                .chain(chain[..k].iter().copied())
                .map(|a| self.skeleton[a].offset[1])
                .sum();
            lowest = lowest.min(y);
        }
        let h = -lowest;
        (h.is_finite() && h > 0.0).then_some(h)
    }

    /// The moving root's world path (module docs) for track `track`.
    ///
    /// # Errors
    /// [`ClipError::BadTarget`] for a track index out of range or a rotation joint whose Euler
    /// order cannot be told from its channels.
    pub fn root_path(&self, track: usize) -> Result<RootPath, ClipError> {
        let t = self
            .tracks
            .get(track)
            .ok_or_else(|| ClipError::BadTarget(format!("no translation track {track}")))?;
        // The chain from the topmost ancestor down to the root's node.
        let chain: Vec<usize> = match self.skeleton.iter().position(|s| s.name == t.joint) {
            Some(i) => {
                let mut c = self.ancestors(i);
                c.reverse();
                c.push(i);
                c
            }
            None => Vec::new(),
        };
        struct Link<'a> {
            translation: Option<&'a [Sample]>,
            offset: [f32; 3],
            rotation: Option<(&'a [Sample], Vec<usize>)>,
        }
        let link = |name: &str, offset: [f32; 3]| -> Result<Link<'_>, ClipError> {
            let translation = self
                .tracks
                .iter()
                .find(|x| x.joint == name)
                .map(|x| x.series.as_slice());
            let rotation = match self.joint_index(name) {
                Some(j) if self.kinds[j] == JointKind::Angle => {
                    Some((self.series[j].as_slice(), euler_order(&self.channels[j])?))
                }
                _ => None,
            };
            Ok(Link {
                translation,
                offset,
                rotation,
            })
        };
        let links = if chain.is_empty() {
            vec![link(&t.joint, [0.0; 3])?]
        } else {
            chain
                .iter()
                .map(|&i| link(&self.skeleton[i].name, self.skeleton[i].offset))
                .collect::<Result<Vec<_>, _>>()?
        };
        let mut positions = Vec::with_capacity(self.frames);
        let mut headings = Vec::with_capacity(self.frames);
        for f in 0..self.frames {
            let (mut p, mut r) = ([0.0f32; 3], IDENTITY);
            for l in &links {
                let local = l.translation.map_or(l.offset, |s| s[f]);
                let d = apply(&r, local);
                for c in 0..3 {
                    p[c] += d[c];
                }
                if let Some((s, order)) = &l.rotation {
                    r = mul(&r, &euler(s[f], order));
                }
            }
            positions.push(p);
            headings.push(yaw(&r));
        }
        Ok(RootPath {
            positions,
            headings,
        })
    }
}

/// The joints a position layout's heading is taken from: the left and right hips of Kinect's
/// skeletons (`--layout kinect20`).
pub const HIPS: [&str; 2] = ["HipLeft", "HipRight"];

impl Clip {
    /// For a clip of positions (linear joints), the path of position joint `root` as the moving
    /// root: its positions, and the heading from the hips ([`HIPS`]): the yaw of the ground
    /// normal of the left-to-right hip vector, `(-(r_z - l_z), r_x - l_x)`. With the body
    /// height ([`Clip::position_body_height`]).
    ///
    /// # Errors
    /// [`ClipError::NoJoint`] for a missing root or hip joint, [`ClipError::BadTarget`] for a
    /// root that is not a position joint.
    pub fn position_root_path(&self, root: &str) -> Result<RootPath, ClipError> {
        let linear = |name: &str| -> Result<&[Sample], ClipError> {
            let j = self
                .joint_index(name)
                .ok_or_else(|| ClipError::NoJoint(name.to_string()))?;
            if self.kinds[j] != JointKind::Linear {
                return Err(ClipError::BadTarget(format!(
                    "joint {name:?} is not a position: it cannot be the moving root of a position layout"
                )));
            }
            Ok(&self.series[j])
        };
        let (c, l, r) = (linear(root)?, linear(HIPS[0])?, linear(HIPS[1])?);
        let headings = l
            .iter()
            .zip(r)
            .map(|(l, r)| {
                let (fx, fz) = (-(r[2] - l[2]), r[0] - l[0]);
                if (fx == 0.0 && fz == 0.0) || !(fx.is_finite() && fz.is_finite()) {
                    0.0
                } else {
                    fx.atan2(fz)
                }
            })
            .collect();
        Ok(RootPath {
            positions: c.to_vec(),
            headings,
        })
    }

    /// For a clip of positions, the body height from the positions: the median over frames of
    /// joint `root`'s height above the lowest joint (Y up), frames without height left out. `None` for a missing joint or a
    /// height that is not positive.
    pub fn position_body_height(&self, root: &str) -> Option<f32> {
        let j = self.joint_index(root)?;
        let mut h: Vec<f32> = (0..self.frames)
            .map(|f| {
                let low = (0..self.names.len())
                    .filter(|&k| self.kinds[k] == JointKind::Linear)
                    .map(|k| self.series[k][f][1])
                    .fold(f32::INFINITY, f32::min);
                self.series[j][f][1] - low
            })
            // A frame whose joints are all at one height (an untracked frame of zeros) says
            // nothing of the body's size.
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        if h.is_empty() {
            return None;
        }
        h.sort_by(f32::total_cmp);
        let m = h[h.len() / 2];
        (m > 0.0).then_some(m)
    }
}

/// Whether a track moves (see [`VARIES`]).
fn varies(s: &[Sample]) -> bool {
    (0..3).any(|c| {
        let (lo, hi) = s
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v[c]), hi.max(v[c]))
            });
        hi - lo > VARIES * hi.abs().max(lo.abs()).max(1.0)
    })
}

/// The axes (0 x, 1 y, 2 z) of a joint's rotation channels in the file's order, from their
/// names (`Zrotation Yrotation Xrotation`, `rx ry rz`); axes the file lacks follow, as identity
/// rotations (a sample pads them with 0).
///
/// # Errors
/// [`ClipError::BadTarget`] for a channel name that names no axis or an axis twice.
pub fn euler_order(channels: &str) -> Result<Vec<usize>, ClipError> {
    let mut order = Vec::with_capacity(3);
    for c in channels.split_whitespace() {
        let c = c.to_ascii_lowercase();
        let axis = match c.trim_start_matches('r').chars().next() {
            Some('x') => 0,
            Some('y') => 1,
            Some('z') => 2,
            _ => 3,
        };
        if axis == 3 || order.contains(&axis) {
            return Err(ClipError::BadTarget(format!(
                "cannot tell the Euler order from the channels {channels:?}"
            )));
        }
        order.push(axis);
    }
    for a in 0..3 {
        if !order.contains(&a) {
            order.push(a);
        }
    }
    Ok(order)
}

/// The rotation of Euler angles `r` (degrees; `r[a]` is the angle about axis `a`, as samples
/// store them) applied intrinsically in `order`.
pub fn euler(r: Sample, order: &[usize]) -> [[f32; 3]; 3] {
    let mut m = IDENTITY;
    for &axis in order {
        let (s, c) = r[axis].to_radians().sin_cos();
        let e = match axis {
            0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
            1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
            _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
        };
        m = mul(&m, &e);
    }
    m
}

fn mul(a: &Mat, b: &Mat) -> Mat {
    let mut p = [[0.0f32; 3]; 3];
    for (row, pr) in p.iter_mut().enumerate() {
        for (col, v) in pr.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[row][k] * b[k][col]).sum();
        }
    }
    p
}

fn apply(m: &Mat, v: [f32; 3]) -> [f32; 3] {
    let mut o = [0.0f32; 3];
    for (row, x) in o.iter_mut().enumerate() {
        *x = (0..3).map(|k| m[row][k] * v[k]).sum();
    }
    o
}

/// The yaw of a rotation's forward axis (its third column) on the ground plane.
fn yaw(m: &Mat) -> f32 {
    let (fx, fz) = (m[0][2], m[2][2]);
    if fx == 0.0 && fz == 0.0 || !(fx.is_finite() && fz.is_finite()) {
        0.0
    } else {
        fx.atan2(fz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Node, Track};

    /// A static root bone above moving hips with a leg below them.
    fn rerooted() -> Clip {
        let frames = 4;
        let mut c = Clip::new(
            vec!["Root".into(), "Hips".into(), "Knee".into()],
            vec![JointKind::Angle; 3],
            vec![
                vec![[0.0; 3]; frames],
                (0..frames).map(|f| [0.0, 30.0 * f as f32, 0.0]).collect(),
                vec![[5.0; 3]; frames],
            ],
            10.0,
        )
        .unwrap();
        c.set_skeleton(vec![
            Node {
                name: "Root".into(),
                parent: None,
                offset: [0.0; 3],
            },
            Node {
                name: "Hips".into(),
                parent: Some(0),
                offset: [0.0, 0.0, 0.0],
            },
            Node {
                name: "Knee".into(),
                parent: Some(1),
                offset: [0.0, -4.0, 1.0],
            },
            Node {
                name: "Foot".into(),
                parent: Some(2),
                offset: [0.0, -5.0, 0.0],
            },
        ]);
        c.push_track(Track {
            joint: "Root".into(),
            series: vec![[0.0; 3]; frames],
        })
        .unwrap();
        c.push_track(Track {
            joint: "Hips".into(),
            series: (0..frames).map(|f| [f as f32, 9.0, 0.0]).collect(),
        })
        .unwrap();
        c
    }

    #[test]
    fn the_moving_root_is_the_topmost_track_that_varies() {
        let c = rerooted();
        assert_eq!(c.moving_root(None).unwrap(), Some(1));
        assert_eq!(c.moving_root(Some("Root")).unwrap(), Some(0));
        assert_eq!(
            c.moving_root(Some("Knee")).unwrap_err(),
            ClipError::NoTranslation("Knee".into())
        );
        assert_eq!(
            c.moving_root(Some("Tail")).unwrap_err(),
            ClipError::NoJoint("Tail".into())
        );
    }

    #[test]
    fn body_height_is_the_lowest_rest_point_below_the_root() {
        let c = rerooted();
        assert_eq!(c.body_height(1), Some(9.0));
        assert_eq!(c.body_height(0), Some(9.0));
    }

    #[test]
    fn root_path_composes_the_static_parent() {
        let mut c = rerooted();
        let p = c.root_path(1).unwrap();
        assert_eq!(p.positions[2], [2.0, 9.0, 0.0]);
        assert!((p.headings[3] - 90f32.to_radians()).abs() < 1e-5);
        // A static root turned 90 degrees about y turns the hips' path and heading with it.
        c.series[0] = vec![[0.0, 90.0, 0.0]; 4];
        let p = c.root_path(1).unwrap();
        assert!(
            (p.positions[2][2] + 2.0).abs() < 1e-5,
            "{:?}",
            p.positions[2]
        );
        assert!((p.headings[0] - 90f32.to_radians()).abs() < 1e-5);
    }

    #[test]
    fn a_position_root_turns_with_the_hips() {
        // Hips 0.2 apart, walking along -z; then the same turned 90 degrees about +y.
        let walk = |turn: bool| {
            let p = |x: f32, y: f32, z: f32| if turn { [z, y, -x] } else { [x, y, z] };
            let f = 5;
            Clip::new(
                vec![
                    "HipCenter".into(),
                    "HipLeft".into(),
                    "HipRight".into(),
                    "Foot".into(),
                ],
                vec![JointKind::Linear; 4],
                vec![
                    (0..f).map(|i| p(0.0, 1.0, -0.1 * i as f32)).collect(),
                    (0..f).map(|i| p(-0.1, 1.0, -0.1 * i as f32)).collect(),
                    (0..f).map(|i| p(0.1, 1.0, -0.1 * i as f32)).collect(),
                    (0..f).map(|i| p(0.0, 0.1, -0.1 * i as f32)).collect(),
                ],
                10.0,
            )
            .unwrap()
        };
        let (a, b) = (walk(false), walk(true));
        assert_eq!(a.position_body_height("HipCenter"), Some(0.9));
        let (pa, pb) = (
            a.position_root_path("HipCenter").unwrap(),
            b.position_root_path("HipCenter").unwrap(),
        );
        // Left to right along +x: facing +z.
        assert!(pa.headings[0].abs() < 1e-5, "{:?}", pa.headings);
        let d = (pb.headings[0] - pa.headings[0]).rem_euclid(std::f32::consts::TAU);
        assert!((d - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{d}");
        assert!(a.position_root_path("Nose").is_err());
    }

    #[test]
    fn euler_orders() {
        assert_eq!(
            euler_order("Zrotation Yrotation Xrotation").unwrap(),
            [2, 1, 0]
        );
        assert_eq!(euler_order("rx rz").unwrap(), [0, 2, 1]);
        assert!(euler_order("Zrotation Zrotation").is_err());
        // Samples store angles by axis: ZYX with only an X angle is a rotation about x.
        let m = euler([90.0, 0.0, 0.0], &[2, 1, 0]);
        assert!((m[2][1] - 1.0).abs() < 1e-6);
    }
}
