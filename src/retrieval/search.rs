//! Retrieval: a database of labelled clips and the k nearest neighbours of a query under a
//! [`Metric`](crate::retrieval::metric::Metric), with lower bounds skipping full computations.
//!
//! A database is a manifest (`file,start_frame,end_frame,label`, see [`crate::io::manifest`]) or a
//! folder: every motion file under it (by extension, `.bvh` and `.amc` by default), whole, the
//! label being the name of the sub-folder that holds the file, or the file's stem for a file
//! directly in the folder.
//!
//! [`knn`] scans the database once, keeping the k best so far; the current k-th best distance is
//! the bound every further comparison is made under ([`Matcher::distance`]): EMD abandons once its
//! exact-plus-centroid-bound sum passes it, DTW skips when LB_Keogh passes it, US when its bound
//! does. A skipped candidate is provably no better than the k-th best, and a tie with it is never
//! skipped (bounds are compared strictly), so the answer is the exhaustive scan's: same clips,
//! same order (distance, then database order), same distances.

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::io::formats::ReadOptions;
use crate::io::manifest;
use crate::motion::Clip;
use crate::retrieval::metric::{Matcher, Outcome, Prepared, QueryBounds, Space};

/// A database clip.
#[derive(Debug, Clone)]
pub struct Item {
    /// A display name: `file` for a whole file, `file[start..end]` for a manifest segment.
    pub name: String,
    /// Its label.
    pub label: String,
    /// Its frames.
    pub clip: Clip,
}

/// Read a database: a manifest file, or a folder of motion files with the given extensions
/// (lower-case, without the dot).
///
/// # Errors
/// An unreadable manifest, folder or motion file; an empty folder.
pub fn load(path: &Path, opts: &ReadOptions, extensions: &[String]) -> Result<Vec<Item>, Error> {
    if path.is_dir() {
        let mut files = Vec::new();
        walk(path, extensions, &mut files)
            .map_err(|e| Error::new(e).context(path.display().to_string()))?;
        files.sort();
        if files.is_empty() {
            return Err(Error::new(format!(
                "no motion file (.{}) in the folder",
                extensions.join(", .")
            ))
            .context(path.display().to_string()));
        }
        files
            .into_iter()
            .map(|f| {
                let clip = crate::io::formats::read_path(&f, opts)?;
                let label = match f.parent() {
                    Some(p) if p != path => p.file_name(),
                    _ => f.file_stem(),
                }
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                Ok(Item {
                    name: f.display().to_string(),
                    label,
                    clip,
                })
            })
            .collect()
    } else {
        Ok(manifest::read(path, opts)?
            .into_iter()
            .map(|lc| Item {
                name: format!(
                    "{}[{}..{}]",
                    lc.entry.path.display(),
                    lc.entry.start,
                    lc.entry.end
                ),
                label: lc.entry.label,
                clip: lc.clip,
            })
            .collect())
    }
}

fn walk(dir: &Path, ext: &[String], out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            walk(&p, ext, out)?;
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| ext.iter().any(|e| e.eq_ignore_ascii_case(x)))
        {
            out.push(p);
        }
    }
    Ok(())
}

/// One neighbour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Its index in the database.
    pub index: usize,
    /// Its distance from the query.
    pub distance: f32,
}

/// What a search cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SearchStats {
    /// Candidates compared in full.
    pub computed: usize,
    /// Candidates a lower bound (or early abandoning) ruled out.
    pub skipped: usize,
}

/// The `k` nearest items to `query`, nearest first (ties in database order), leaving out the
/// index `exclude` (the query itself, in leave-one-out use). With `prune`, each comparison is
/// bounded by the current k-th best distance; without, every distance is computed (the
/// reference the pruned search must equal).
///
/// # Errors
/// A comparison's error, with the candidate's index as context.
pub fn knn(
    space: &Space,
    matcher: &mut Matcher,
    items: &[Prepared],
    query: &Prepared,
    k: usize,
    exclude: Option<usize>,
    prune: bool,
) -> Result<(Vec<Hit>, SearchStats), Error> {
    let mut best: Vec<Hit> = Vec::with_capacity(k + 1);
    let mut stats = SearchStats::default();
    if k == 0 {
        return Ok((best, stats));
    }
    // DTW: the query's envelope, built once for the scan.
    let mut qb = QueryBounds::new();
    let qenv = if prune {
        qb.envelope(space, query)?
    } else {
        None
    };
    for (i, c) in items.iter().enumerate() {
        if Some(i) == exclude {
            continue;
        }
        let bound = if prune && best.len() == k {
            best[k - 1].distance
        } else {
            f32::INFINITY
        };
        let d = match matcher
            .distance_in(space, query, c, bound, qenv.as_ref())
            .map_err(|e| e.context(format!("candidate {i}")))?
        {
            Outcome::Exact(d) => d,
            Outcome::Pruned => {
                stats.skipped += 1;
                continue;
            }
        };
        stats.computed += 1;
        // Insert after every hit at or below d: ties keep database order.
        let at = best.partition_point(|h| h.distance <= d);
        if at < k {
            best.insert(
                at,
                Hit {
                    index: i,
                    distance: d,
                },
            );
            best.truncate(k);
        }
    }
    Ok((best, stats))
}
