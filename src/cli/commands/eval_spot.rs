//! `morphmatch eval-spot --templates PACK --truth TRUTH.csv FILES...`: spot every recording with
//! the core's matcher and score the events against truth action points (the protocol of
//! docs/measurements.md, "Spotting"; the rule is [`crate::spotting::score`]): per label precision, recall, F1, macro averages, latency.
//!
//! With `--train FILE,...` the thresholds are first calibrated on training recordings (never the
//! evaluated ones, nor those the templates were cut from): [`crate::spotting::calibrate::sweep`] multiplies
//! every pack threshold by each factor of its sweep, spots the training recordings with the real
//! matcher, and the factor of the best training macro F1 is used for the evaluated run.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use morphmatch_core::matcher::Templates;

use crate::cli::args::{MatchArgs, ReadArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::json;
use crate::spotting::calibrate::{detections, spot_all, sweep, Recording, Sweep};
use crate::spotting::plot::decision_plot;
use crate::spotting::score::TruthPoint;
use crate::spotting::score::{quantile, read_truth, score, SpotScore};
use crate::spotting::setup::{conform, pack_joint_names, parse_pack, read_pack_bytes};
use crate::spotting::templates::{new_matcher, stream_error, WithThresholds};
use crate::spotting::trace::trace;
use morphmatch_core::matcher::MatcherConfig;

/// Arguments of `eval-spot`.
#[derive(Debug, Args)]
pub struct EvalSpotArgs {
    /// The template pack.
    #[arg(long, value_name = "PACK")]
    pub templates: PathBuf,

    /// Truth action points: `file,time_s,label` (file matched by file name).
    #[arg(long, value_name = "TRUTH")]
    pub truth: PathBuf,

    /// Recordings to spot in.
    #[arg(value_name = "FILES", required = true)]
    pub files: Vec<PathBuf>,

    /// Seconds an event may be from its truth point.
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0)]
    pub tolerance: f64,

    /// Sequences (seq_id) of each file to spot separately, comma-separated (mocap6).
    ///
    /// Each becomes a stream named `<file name>#<id>` in the truth file.
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub sequences: Vec<String>,

    /// Training recordings to calibrate thresholds on, comma-separated.
    #[arg(long, value_name = "FILES", value_delimiter = ',')]
    pub train: Vec<PathBuf>,

    /// Training sequences (with --train on a multi-sequence file), comma-separated.
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub train_sequences: Vec<String>,

    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,

    /// Draw each recording's decisions into `DIR/RECORDING.png`, truth points included (as
    /// `spot --plot`).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

    /// How to match.
    #[command(flatten)]
    pub matching: MatchArgs,

    /// How to read the recordings (kinect20: relative to HipCenter unless --relative-to names
    /// another joint or `none`, as `templates build`).
    #[command(flatten)]
    pub read: ReadArgs,
}

/// One stream: a path, an optional sequence, its name in the truth file.
#[derive(Debug, Clone)]
struct Stream {
    path: PathBuf,
    sequence: Option<String>,
    name: String,
}

fn streams(files: &[PathBuf], sequences: &[String]) -> Vec<Stream> {
    let mut out = Vec::new();
    for p in files {
        let base = p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        if sequences.is_empty() {
            out.push(Stream {
                path: p.clone(),
                sequence: None,
                name: base,
            });
        } else {
            for s in sequences {
                out.push(Stream {
                    path: p.clone(),
                    sequence: Some(s.clone()),
                    name: format!("{base}#{s}"),
                });
            }
        }
    }
    out
}

/// Read every stream and put it in the pack's joint order and frame rate.
fn recordings<T: Templates>(
    set: &T,
    names: &[String],
    fps: f64,
    read: &ReadArgs,
    streams: &[Stream],
) -> Result<Vec<Recording>, Error> {
    streams
        .iter()
        .map(|st| {
            let mut r = read.clone();
            if st.sequence.is_some() {
                r.sequence.clone_from(&st.sequence);
            }
            let clip = r.read(&st.path)?;
            let clip = conform(&clip, set, names, fps).map_err(|e| e.context(st.name.clone()))?;
            Ok(Recording {
                name: st.name.clone(),
                clip,
                excluded: Vec::new(),
            })
        })
        .collect()
}

/// Run `eval-spot`.
///
/// # Errors
/// Reading the pack, the truth or a recording; a matcher error.
pub fn run(a: &EvalSpotArgs) -> Result<u8, Error> {
    let bytes = read_pack_bytes(&a.templates)?;
    let pack = parse_pack(&bytes, &a.templates)?;
    let names = pack_joint_names(&pack);
    let fps = f64::from(pack.fps());
    let truth = read_truth(&a.truth)?;
    let read = a.read.with_kinect_default();
    let settings = a.matching.for_pack(&pack, &a.templates);
    let cfg = settings.config(fps)?;
    let spring = cfg.metric == morphmatch_core::matcher::Metric::Spring;
    let mut calibrated: Option<Sweep> = None;
    let mut set = WithThresholds::scaled(&pack, settings.threshold_scale);
    if !a.train.is_empty() {
        let train = recordings(
            &pack,
            &names,
            fps,
            &read,
            &streams(&a.train, &a.train_sequences),
        )?;
        let sw = sweep(
            &pack,
            a.matching.threshold_scale,
            cfg,
            &train,
            &truth,
            a.tolerance,
        )?;
        set = WithThresholds::scaled(&pack, a.matching.threshold_scale * sw.factor);
        calibrated = Some(sw);
    }
    let test = recordings(&pack, &names, fps, &read, &streams(&a.files, &a.sequences))?;
    let events = spot_all(&set, cfg, &test)?;
    let sc = score(&truth, &detections(&events), a.tolerance);
    if let Some(dir) = &a.plot {
        plot_all(dir, &set, cfg, &test, &truth)?;
    }
    let thresholds: Vec<(String, f32)> = (0..set.count())
        .map(|k| {
            let t = if spring { set.spring[k] } else { set.emd[k] };
            (set.label(k).to_string(), t)
        })
        .collect();
    let mut w = io::stdout().lock();
    if a.json {
        writeln!(
            w,
            "{}",
            report_json(
                &sc,
                a,
                &thresholds,
                calibrated.as_ref(),
                cfg.compete.is_some()
            )
        )?;
    } else {
        print_report(
            &mut w,
            &sc,
            a,
            &thresholds,
            calibrated.as_ref(),
            &a.templates,
            cfg.compete.is_some(),
        )?;
    }
    w.flush()?;
    Ok(EXIT_OK)
}

/// Replay each recording again with an observer and draw its decisions into `dir`.
fn plot_all<T: Templates + Sync>(
    dir: &Path,
    set: &T,
    cfg: MatcherConfig,
    recordings: &[Recording],
    truth: &[TruthPoint],
) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::new(e).context(dir.display().to_string()))?;
    for r in recordings {
        let mut m = new_matcher(set, cfg).map_err(Error::new)?;
        let (out, t) = trace(&mut m, set, &r.clip)
            .map_err(|e| stream_error(e, &cfg).context(r.name.clone()))?;
        let points: Vec<(f64, String)> = truth
            .iter()
            .filter(|p| p.file == r.name)
            .map(|p| (p.time_s, p.label.clone()))
            .collect();
        let file: String = r
            .name
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let title = format!(
            "{}: {} events, {} truth points",
            r.name,
            out.events.len(),
            points.len()
        );
        decision_plot(&dir.join(format!("{file}.png")), &t, &points, &title)?;
    }
    Ok(())
}

fn report_json(
    sc: &SpotScore,
    a: &EvalSpotArgs,
    th: &[(String, f32)],
    cal: Option<&Sweep>,
    compete: bool,
) -> serde_json::Value {
    let (p, r, f) = sc.macro_prf();
    let lat = sc.latencies();
    let labels: Vec<serde_json::Value> = sc
        .labels
        .iter()
        .map(|(l, s)| {
            serde_json::json!({
                "label": l, "tp": s.tp, "fp": s.fp, "fn": s.fn_,
                "precision": s.precision(), "recall": s.recall(), "f1": s.f1(),
            })
        })
        .collect();
    serde_json::json!({
        "metric": format!("{:?}", a.matching.metric).to_lowercase(),
        "tolerance_s": json::secs(a.tolerance),
        "compete": compete,
        "calibration": cal.map(|sw| serde_json::json!({
            "factor": json::f32(sw.factor),
            "train_macro_f1": sw.points.iter().map(|(f, v)| serde_json::json!({"factor": json::f32(*f), "f1": v})).collect::<Vec<_>>(),
        })),
        "macro": {"precision": p, "recall": r, "f1": f},
        "latency_s": {"median": json::secs(quantile(&lat, 0.5)), "p90": json::secs(quantile(&lat, 0.9)), "n": lat.len()},
        "labels": labels,
        "thresholds": th.iter().map(|(l, t)| serde_json::json!({"label": l, "threshold": json::f32(*t)})).collect::<Vec<_>>(),
    })
}

fn print_report(
    w: &mut impl Write,
    sc: &SpotScore,
    a: &EvalSpotArgs,
    th: &[(String, f32)],
    cal: Option<&Sweep>,
    pack: &Path,
    compete: bool,
) -> io::Result<()> {
    writeln!(
        w,
        "{}: metric {:?}, tolerance {} s, competition {}, thresholds {}",
        pack.display(),
        a.matching.metric,
        a.tolerance,
        if compete { "on" } else { "off" },
        match cal {
            Some(sw) => format!("the pack's x {} (calibrated on --train)", sw.factor),
            None => "from the pack".into(),
        }
    )?;
    sc.write_table(w)?;
    let lat = sc.latencies();
    writeln!(
        w,
        "latency s    median {:.3} p90 {:.3} ({} true positives)",
        quantile(&lat, 0.5),
        quantile(&lat, 0.9),
        lat.len()
    )?;
    if let Some(sw) = cal {
        let line: Vec<String> = sw
            .points
            .iter()
            .map(|(f, v)| format!("x{f}: {v:.3}"))
            .collect();
        writeln!(w, "train f1     {}", line.join("  "))?;
        let line: Vec<String> = th.iter().map(|(l, t)| format!("{l}={t:.4}")).collect();
        writeln!(w, "thresholds   {}", line.join(" "))?;
    }
    Ok(())
}
