//! `morphmatch spot --templates PACK FILE`: replay a recording through the core's streaming
//! matcher and print the events, one JSON object a line with `--json`.
//!
//! The recording's joints are matched to the pack's by name (the pack's order wins; a joint the
//! recording lacks is an error), and a recording at another frame rate than the pack's is
//! resampled to it, since template durations are counted in frames.
//!
//! The matcher runs with the settings the pack records (`templates build`'s); a flag given
//! overrides its setting, with a line on stderr when it changes one.
//!
//! `--metric spring` runs SPRING (streaming subsequence DTW over the templates' raw frames)
//! through the same matcher; competition among overlapping events of different templates is on
//! unless `--no-compete` (docs/design.md, "Streaming, in the core").

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Args;

use crate::cli::args::{MatchArgs, ReadArgs};
use crate::cli::{EXIT_NOT_FOUND, EXIT_OK};
use crate::error::Error;
use crate::spotting::plot::decision_plot;
use crate::spotting::setup::{conform, pack_joint_names, parse_pack, read_pack_bytes};
use crate::spotting::templates::{new_matcher, replay, stream_error, SpotEvent, WithThresholds};
use crate::spotting::trace::trace;

/// Arguments of `spot`.
#[derive(Debug, Args)]
pub struct SpotArgs {
    /// The template pack (from `morphmatch templates build`).
    #[arg(long, value_name = "PACK")]
    pub templates: PathBuf,

    /// The recording to spot gestures in.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// How to match.
    #[command(flatten)]
    pub matching: MatchArgs,

    /// Print one JSON object per event instead of a table.
    #[arg(long)]
    pub json: bool,

    /// Draw the decisions into a PNG: per label, each template's distance / threshold over
    /// time, the events, the windows skipped or ruled out.
    ///
    /// One panel per label, time in seconds across, distance over threshold up (the threshold
    /// is the dashed line at 1): the events fired (dots), those the competition removed
    /// (crossed rings), the windows the motion gate skipped (shaded) and those a lower bound
    /// ruled out (carets at the bound: the distance is at least there, never computed).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,

    /// How to read the recording.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Run `spot`.
pub fn run(a: &SpotArgs) -> Result<u8, Error> {
    let bytes = read_pack_bytes(&a.templates)?;
    let pack = parse_pack(&bytes, &a.templates)?;
    let names = pack_joint_names(&pack);
    let clip = a.read.with_kinect_default().read(&a.file)?;
    let file = a.file.display().to_string();
    let clip = conform(&clip, &pack, &names, f64::from(pack.fps()))
        .map_err(|e| e.context(file.clone()))?;
    let settings = a.matching.for_pack(&pack, &a.templates);
    let cfg = settings.config(f64::from(pack.fps()))?;
    let set = WithThresholds::scaled(&pack, settings.threshold_scale);
    let mut matcher = new_matcher(&set, cfg)
        .map_err(|e| Error::new(e).context(a.templates.display().to_string()))?;
    let stream = |e| stream_error(e, &cfg).context(file.clone());
    let out = match &a.plot {
        None => replay(&mut matcher, &clip).map_err(stream)?,
        Some(png) => {
            let (out, t) = trace(&mut matcher, &set, &clip).map_err(stream)?;
            let title = format!("{file}: {} events", out.events.len());
            decision_plot(png, &t, &[], &title)?;
            out
        }
    };
    print_events(&out.events, a.json)?;
    if out.rejected > 0 {
        eprintln!(
            "morphmatch: {file}: {} frames rejected (non-finite or out of order)",
            out.rejected
        );
    }
    if let Some(budget) = cfg.budget {
        let st = out.stats;
        eprintln!(
            "morphmatch: {file}: budget {}: {} frames carried an evaluation on, decisions up to {} frames late, {} evaluations dropped",
            budget, st.budget_stops, st.max_lag, st.dropped_evaluations
        );
    }
    Ok(if out.events.is_empty() {
        EXIT_NOT_FOUND
    } else {
        EXIT_OK
    })
}

/// Print events as JSON lines or a table.
///
/// # Errors
/// Writing to stdout.
pub fn print_events(events: &[SpotEvent], json: bool) -> Result<(), Error> {
    let mut w = io::stdout().lock();
    if json {
        for e in events {
            writeln!(w, "{}", e.to_json())?;
        }
    } else {
        writeln!(
            w,
            "{:>9}  {:<16} {:>10} {:>6} {:>6}  window",
            "time s", "label", "distance", "ratio", "scale"
        )?;
        for e in events {
            writeln!(
                w,
                "{:>9.3}  {:<16} {:>10.1} {:>6.3} {:>6.2}  {:.3}-{:.3}",
                e.decided_s, e.label, e.distance, e.ratio, e.scale, e.start_s, e.end_s
            )?;
        }
    }
    w.flush()?;
    Ok(())
}
