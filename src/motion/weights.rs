//! Per-joint weights `W_j` of the motion distance (paper eq. 1: `sum_j W_j * EMD_j`).
//!
//! Three perceptual tables, one per known skeleton (CMU BVH, CMU ASF, Kinect v1), each weight
//! explained in one line; a weights file overrides them (read by [`crate::io::formats::weights`]).
//! Which one is used by default is the single switch [`DEFAULT_WEIGHTING`]: docs/design.md
//! records that in a reference prototype a simple perceptual table (fingers 0.1, toes 0.2, wrists
//! 0.3, the rest 1) lost mAP against uniform weights on both benchmarks, so the default is
//! uniform; the tables are kept so that the measurement can be redone.

use crate::motion::Clip;

/// How default weights are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Weighting {
    /// Every joint 1.
    Uniform,
    /// The perceptual table of the detected skeleton (joints it does not list: 1).
    Perceptual,
}

/// The default weighting: uniform, by measurement (see the module doc); the one place that
/// chooses it.
pub const DEFAULT_WEIGHTING: Weighting = Weighting::Uniform;

/// A known skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Skeleton {
    /// CMU's BVH conversions (Hips, LeftUpLeg, ..., 31 joints).
    CmuBvh,
    /// CMU's Acclaim skeleton (root, lfemur, ...).
    CmuAsf,
    /// Kinect v1, 20 joints (MSRC-12).
    Kinect,
}

/// One table entry: joint, weight, why.
pub type Entry = (&'static str, f32, &'static str);

const FINGER: &str = "fingers: small, noisy in optical capture, rarely carry the action (0.1)";
const TOE: &str = "toes: follow the foot, small amplitude, marker noise (0.2)";
const WRIST: &str =
    "wrists/hands: fast small rotations, noisy, partly redundant with the forearm (0.3)";
const BODY: &str = "limbs, spine, head and root carry the action (1)";

/// The CMU BVH skeleton's perceptual weights.
pub const CMU_BVH: &[Entry] = &[
    ("Hips", 1.0, BODY),
    ("LHipJoint", 1.0, BODY),
    ("LeftUpLeg", 1.0, BODY),
    ("LeftLeg", 1.0, BODY),
    ("LeftFoot", 1.0, BODY),
    ("LeftToeBase", 0.2, TOE),
    ("RHipJoint", 1.0, BODY),
    ("RightUpLeg", 1.0, BODY),
    ("RightLeg", 1.0, BODY),
    ("RightFoot", 1.0, BODY),
    ("RightToeBase", 0.2, TOE),
    ("LowerBack", 1.0, BODY),
    ("Spine", 1.0, BODY),
    ("Spine1", 1.0, BODY),
    ("Neck", 1.0, BODY),
    ("Neck1", 1.0, BODY),
    ("Head", 1.0, BODY),
    ("LeftShoulder", 1.0, BODY),
    ("LeftArm", 1.0, BODY),
    ("LeftForeArm", 1.0, BODY),
    ("LeftHand", 0.3, WRIST),
    ("LeftFingerBase", 0.1, FINGER),
    ("LeftHandIndex1", 0.1, FINGER),
    ("LThumb", 0.1, FINGER),
    ("RightShoulder", 1.0, BODY),
    ("RightArm", 1.0, BODY),
    ("RightForeArm", 1.0, BODY),
    ("RightHand", 0.3, WRIST),
    ("RightFingerBase", 0.1, FINGER),
    ("RightHandIndex1", 0.1, FINGER),
    ("RThumb", 0.1, FINGER),
];

/// The CMU ASF skeleton's perceptual weights.
pub const CMU_ASF: &[Entry] = &[
    ("root", 1.0, BODY),
    ("lfemur", 1.0, BODY),
    ("ltibia", 1.0, BODY),
    ("lfoot", 1.0, BODY),
    ("ltoes", 0.2, TOE),
    ("rfemur", 1.0, BODY),
    ("rtibia", 1.0, BODY),
    ("rfoot", 1.0, BODY),
    ("rtoes", 0.2, TOE),
    ("lowerback", 1.0, BODY),
    ("upperback", 1.0, BODY),
    ("thorax", 1.0, BODY),
    ("lowerneck", 1.0, BODY),
    ("upperneck", 1.0, BODY),
    ("head", 1.0, BODY),
    ("lclavicle", 1.0, BODY),
    ("lhumerus", 1.0, BODY),
    ("lradius", 1.0, BODY),
    ("lwrist", 0.3, WRIST),
    ("lhand", 0.3, WRIST),
    ("lfingers", 0.1, FINGER),
    ("lthumb", 0.1, FINGER),
    ("rclavicle", 1.0, BODY),
    ("rhumerus", 1.0, BODY),
    ("rradius", 1.0, BODY),
    ("rwrist", 0.3, WRIST),
    ("rhand", 0.3, WRIST),
    ("rfingers", 0.1, FINGER),
    ("rthumb", 0.1, FINGER),
];

/// The Kinect v1 skeleton's perceptual weights (positions).
pub const KINECT: &[Entry] = &[
    (
        "HipCenter",
        1.0,
        "the body's centre: whole-body motion (crouch, bow)",
    ),
    ("Spine", 1.0, BODY),
    ("ShoulderCenter", 1.0, BODY),
    ("Head", 1.0, BODY),
    ("ShoulderLeft", 1.0, BODY),
    ("ElbowLeft", 1.0, BODY),
    (
        "WristLeft",
        1.0,
        "Kinect gestures are mostly arm motions: wrists carry them (1)",
    ),
    (
        "HandLeft",
        0.3,
        "hand points jitter most in Kinect tracking and duplicate the wrist (0.3)",
    ),
    ("ShoulderRight", 1.0, BODY),
    ("ElbowRight", 1.0, BODY),
    (
        "WristRight",
        1.0,
        "Kinect gestures are mostly arm motions: wrists carry them (1)",
    ),
    (
        "HandRight",
        0.3,
        "hand points jitter most in Kinect tracking and duplicate the wrist (0.3)",
    ),
    ("HipLeft", 1.0, BODY),
    ("KneeLeft", 1.0, BODY),
    ("AnkleLeft", 1.0, BODY),
    (
        "FootLeft",
        0.2,
        "feet are often occluded or inferred by the Kinect tracker (0.2)",
    ),
    ("HipRight", 1.0, BODY),
    ("KneeRight", 1.0, BODY),
    ("AnkleRight", 1.0, BODY),
    (
        "FootRight",
        0.2,
        "feet are often occluded or inferred by the Kinect tracker (0.2)",
    ),
];

/// The table of a skeleton.
pub fn table(s: Skeleton) -> &'static [Entry] {
    match s {
        Skeleton::CmuBvh => CMU_BVH,
        Skeleton::CmuAsf => CMU_ASF,
        Skeleton::Kinect => KINECT,
    }
}

/// The known skeleton whose table names most of these joints (at least half), if any.
pub fn detect(names: &[String]) -> Option<Skeleton> {
    [Skeleton::CmuBvh, Skeleton::CmuAsf, Skeleton::Kinect]
        .into_iter()
        .map(|s| {
            let t = table(s);
            (
                s,
                names
                    .iter()
                    .filter(|n| t.iter().any(|e| e.0 == n.as_str()))
                    .count(),
            )
        })
        .filter(|&(_, hits)| hits > 0 && 2 * hits >= names.len())
        .max_by_key(|&(_, hits)| hits)
        .map(|(s, _)| s)
}

/// Weights for these joints under a weighting: 1 for every joint, or the detected skeleton's
/// table (1 for joints it does not list, and for an unknown skeleton).
pub fn weights(names: &[String], w: Weighting) -> Vec<f32> {
    let t = match (w, detect(names)) {
        (Weighting::Perceptual, Some(s)) => table(s),
        _ => &[],
    };
    names
        .iter()
        .map(|n| t.iter().find(|e| e.0 == n.as_str()).map_or(1.0, |e| e.1))
        .collect()
}

/// The default weights of a clip ([`DEFAULT_WEIGHTING`]).
pub fn default_weights(clip: &Clip) -> Vec<f32> {
    weights(clip.joint_names(), DEFAULT_WEIGHTING)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn detects_skeletons() {
        let bvh: Vec<String> = CMU_BVH.iter().map(|e| e.0.to_string()).collect();
        assert_eq!(detect(&bvh), Some(Skeleton::CmuBvh));
        assert_eq!(detect(&names(&["root", "lfemur"])), Some(Skeleton::CmuAsf));
        assert_eq!(detect(&names(&["a", "b"])), None);
    }

    #[test]
    fn default_is_uniform_and_tables_apply() {
        let n = names(&["Hips", "LThumb"]);
        assert_eq!(weights(&n, DEFAULT_WEIGHTING), vec![1.0, 1.0]);
        assert_eq!(weights(&n, Weighting::Perceptual), vec![1.0, 0.1]);
        for t in [CMU_BVH, CMU_ASF, KINECT] {
            assert!(t.iter().all(|e| e.1 > 0.0 && !e.2.is_empty()));
        }
    }
}
