//! `morphmatch info FILE...`: format, joints, channels, frames, frame rate (at 6 significant
//! digits: `30` for a time column in steps of 0.033333 s, `29.97`) and duration of each file; a bad file prints its error and makes the exit code 2 (the other files are still read).

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Args;

use crate::cli::args::ReadArgs;
use crate::cli::{EXIT_ERROR, EXIT_OK};
use crate::error::Error;
use crate::json;
use crate::motion::Clip;

/// Arguments of `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Motion files (`-` reads standard input).
    #[arg(value_name = "FILE", required = true)]
    pub files: Vec<PathBuf>,

    /// Print one JSON object a file instead of text.
    #[arg(long)]
    pub json: bool,

    /// The moving root to report instead of the one found from the data (as `eval --root`).
    #[arg(long, value_name = "JOINT")]
    pub root: Option<String>,

    /// How to read the files.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// The moving root (docs/design.md, "The root"): the joint `root` names, else the one found from
/// the data, and the body height from the skeleton (from the positions for a clip of positions,
/// whose root must be named); `None` without translation tracks.
///
/// # Errors
/// A `root` the clip does not have or that has no translation channels.
pub fn moving_root(
    clip: &Clip,
    root: Option<&str>,
) -> Result<Option<(String, Option<f32>)>, Error> {
    if let (Some(r), true) = (root, clip.translations().is_empty()) {
        // A clip of positions: the named centre joint, its height from the positions.
        clip.position_root_path(r)
            .map_err(|e| Error::new(e).context(clip.source.clone()))?;
        return Ok(Some((r.to_string(), clip.position_body_height(r))));
    }
    let t = clip
        .moving_root(root)
        .map_err(|e| Error::new(e).context(clip.source.clone()))?;
    Ok(t.map(|t| (clip.translations()[t].joint.clone(), clip.body_height(t))))
}

/// Channel layouts grouped: `Zrotation Yrotation Xrotation x31`.
fn layout_summary(clip: &Clip) -> String {
    let mut groups: Vec<(&str, usize)> = Vec::new();
    for c in clip.channels() {
        match groups.iter_mut().find(|g| g.0 == c.as_str()) {
            Some(g) => g.1 += 1,
            None => groups.push((c, 1)),
        }
    }
    groups
        .iter()
        .map(|(c, n)| format!("[{c}] x{n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The text report of one clip, with its moving root (see [`moving_root`]).
pub fn report(clip: &Clip, root: Option<&(String, Option<f32>)>) -> String {
    let channels: usize = clip
        .channels()
        .iter()
        .map(|c| c.split_whitespace().count())
        .sum();
    let mut s = format!(
        "{}\n  format: {}\n  joints: {} ({})\n  channels: {} ({})\n",
        clip.source,
        clip.format,
        clip.joint_count(),
        clip.joint_names().join(" "),
        channels,
        layout_summary(clip),
    );
    if !clip.translations().is_empty() {
        let t: Vec<&str> = clip
            .translations()
            .iter()
            .map(|t| t.joint.as_str())
            .collect();
        s.push_str(&format!("  translation (kept apart): {}\n", t.join(" ")));
    }
    if let Some((joint, height)) = root {
        s.push_str(&format!(
            "  moving root: {joint} (body height {})\n",
            height.map_or("unknown: no skeleton below it".to_string(), |h| json::f32(
                h
            )
            .to_string())
        ));
    }
    if !clip.ignored_columns().is_empty() {
        s.push_str(&format!(
            "  ignored columns: {}\n",
            clip.ignored_columns().join(" ")
        ));
    }
    s.push_str(&format!(
        "  frames: {}\n  fps: {}{}\n  duration: {:.3} s\n",
        clip.frame_count(),
        json::significant(clip.fps(), 6),
        if clip.fps_assumed() {
            " (assumed; set with --fps)"
        } else {
            ""
        },
        clip.duration()
    ));
    s
}

/// The JSON report of one clip (fields in docs/json.md): the frame rate as its shortest
/// round-trip text, the duration to the microsecond.
pub fn report_json(clip: &Clip, root: Option<&(String, Option<f32>)>) -> serde_json::Value {
    serde_json::json!({
        "file": clip.source,
        "format": clip.format,
        "joints": clip.joint_names(),
        "channels": clip.channels(),
        "translations": clip.translations().iter().map(|t| t.joint.clone()).collect::<Vec<_>>(),
        "moving_root": root.map(|r| r.0.clone()),
        "body_height": root.and_then(|r| r.1.map(json::f32)),
        "frames": clip.frame_count(),
        "fps": json::f64(clip.fps()),
        "fps_assumed": clip.fps_assumed(),
        "duration_s": json::secs(clip.duration()),
    })
}

/// Run `info`.
///
/// # Errors
/// Only a failure to write to standard output; bad files are reported and give exit code 2.
pub fn run(a: &InfoArgs) -> Result<u8, Error> {
    let stdout = io::stdout();
    let mut out = stdout.lock();
    let mut code = EXIT_OK;
    for f in &a.files {
        match a
            .read
            .read(f)
            .and_then(|c| moving_root(&c, a.root.as_deref()).map(|r| (c, r)))
        {
            Ok((clip, root)) => {
                if a.json {
                    writeln!(out, "{}", report_json(&clip, root.as_ref()))?;
                } else {
                    write!(out, "{}", report(&clip, root.as_ref()))?;
                }
            }
            Err(e) => {
                out.flush()?;
                eprintln!("morphmatch: {e}");
                code = EXIT_ERROR;
            }
        }
    }
    out.flush()?;
    Ok(code)
}
