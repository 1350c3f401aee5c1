//! `morphmatch templates build | show | segments | record`: build a template pack from labelled examples
//! (a manifest, or action points of a truth file), print a pack, and turn per-frame action labels
//! into a manifest (for mocap6). The building itself is [`crate::spotting::build`].

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use morphmatch_core::emd::DEFAULT_LAMBDA;
use morphmatch_core::matcher::FeatureMode;
use morphmatch_core::motion::JointKind;
use morphmatch_core::pack::Settings as PackSettings;
use morphmatch_core::pack::{validate, Pack};
use morphmatch_core::simplify::DEFAULT_EPSILON;
use morphmatch_core::Feature;

use crate::cli::args::ReadArgs;
use crate::cli::args::{ranged, Interval, MatcherArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::formats::weights::read_weights_file;
use crate::io::manifest;
use crate::json;
use crate::motion::weights::{self, Weighting};
use crate::spotting::build::{
    build, cut_example, emit_with, kind_name, label_runs, Built, Calibration, Example, Settings,
    TemplateReport, LINEAR_EPSILON, LINEAR_LAMBDA, MAX_TEMPLATES,
};
use crate::spotting::calibrate::Recording;
use crate::spotting::decide::{cut_after, decide, Decision, Decisions, Origin};
use crate::spotting::score::{read_truth, TruthPoint};
use crate::spotting::setup::conform;

/// The `templates` subcommands.
#[derive(Debug, Subcommand)]
pub enum TemplatesCommand {
    /// Build a template pack from a manifest or from truth points, and print how labels separate.
    Build(Box<BuildArgs>),
    /// Print a template pack: header, joints, templates.
    Show(ShowArgs),
    /// Turn per-frame action labels (`seq_id,tstep_id,action_name`) into a manifest.
    Segments(SegmentsArgs),
    /// Record a person's examples from a stream, cut them automatically and build a pack.
    Record(Box<crate::cli::commands::record::RecordArgs>),
}

/// Arguments of `templates build`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["manifest", "truth"])))]
pub struct BuildArgs {
    /// Labelled segments: a CSV of `file,start_frame,end_frame,label`.
    ///
    /// Paths are relative to the manifest's folder; every segment is one example.
    #[arg(long, value_name = "MANIFEST")]
    pub manifest: Option<PathBuf>,

    /// Action points: a CSV of `file,time_s,label` (as MSRC-12's truth.csv), optionally
    /// `file,time_s,label,start_s`.
    ///
    /// `file` is matched against the file name of each recording among FILES; `time_s` counts
    /// seconds from the recording's first frame. Each point gives the example
    /// [time - before, time + after], starting no earlier than `start_s` where given (the
    /// repetition's start: `templates record` writes it).
    #[arg(long, value_name = "TRUTH", requires = "files")]
    pub truth: Option<PathBuf>,

    /// Recordings to cut examples from (with --truth).
    #[arg(value_name = "FILES")]
    pub files: Vec<PathBuf>,

    /// From each recording, only its first K action points are examples (with --truth).
    ///
    /// The user's protocol (docs/measurements.md, "User-dependent protocol"): a person performs
    /// each gesture K times at the start of its recording. The training stretch the thresholds
    /// are set on ends halfway between the K-th and the (K+1)-th point; the rest of the
    /// recording is left for testing (`eval-spot --after-examples K`). Default: every point.
    #[arg(long, value_name = "K", requires = "truth", value_parser = clap::value_parser!(u32).range(1..))]
    pub first: Option<u32>,

    /// Seconds before each action point that an example starts.
    ///
    /// The default, 1 s, holds an MSRC-12 gesture's stroke up to its action point (the moment
    /// the system should fire).
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub before: f64,

    /// Seconds after each action point that an example ends.
    ///
    /// Small, so that the template ends where the event should fire.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.25, value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub after: f64,

    /// The pack to write.
    #[arg(short, long, value_name = "PACK")]
    pub output: PathBuf,

    /// Keep the example-based thresholds (with --truth): do not set them on the recordings.
    ///
    /// By default, with --truth, each template's threshold is set at its best F1 on the
    /// training streams: the matcher's candidates (every local minimum of the template's
    /// distance curve) near its label's other action points are its positives, all others its
    /// negatives (EMD and SPRING apart; docs/design.md, "Templates").
    #[arg(long)]
    pub no_calibrate: bool,

    /// Seconds an event may be from its truth point, for setting thresholds.
    #[arg(long, value_name = "SECONDS", default_value_t = 1.0, value_parser = ranged::<f64>("a number", Interval::NON_NEGATIVE))]
    pub tolerance: f64,

    /// Templates per label: every example up to N, N representatives by greedy k-medoids
    /// beyond (1: the medoid); 0: every example, up to an equal share of the matcher's 64
    /// templates.
    ///
    /// The default, 3, keeps each of a person's first three repetitions (more examples match
    /// more ways of performing a gesture) and bounds the cost of a pack built from many
    /// (docs/measurements.md, "User-dependent protocol").
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=64))]
    pub per_label: u32,

    /// The k of the example-based threshold rule mean(within) + k sigma(within) (with
    /// --manifest or --no-calibrate; with --truth thresholds are set on the streams).
    #[arg(long = "k", value_name = "SIGMAS", default_value_t = 2.0, value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub k: f32,

    /// Set a label's EMD threshold instead of calibrating it (repeatable).
    #[arg(long, value_name = "LABEL=VALUE", value_parser = parse_override)]
    pub threshold: Vec<(String, f32)>,

    /// Douglas-Peucker tolerance, in the data's units.
    ///
    /// Default: the paper's 10 (degrees), or 0.05 (metres) when every joint is a position.
    #[arg(long, value_name = "E", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub epsilon: Option<f32>,

    /// Time scale of the ground distance (paper eq. 3).
    ///
    /// Default: the paper's 128, or 0.3 when every joint is a position in metres.
    #[arg(long, value_name = "L", value_parser = ranged::<f32>("a number", Interval::NON_NEGATIVE))]
    pub lambda: Option<f32>,

    /// Joint weights file: `joint weight` lines; joints it omits keep the default.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,

    /// Default weights when no file is given (uniform by measurement, see docs/design.md).
    #[arg(long, value_name = "WEIGHTING", value_enum)]
    pub weighting: Option<Weighting>,

    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,

    /// How to read the files. With `--layout kinect20`, positions are made relative to
    /// HipCenter unless `--relative-to` names another joint (or `none`).
    #[command(flatten)]
    pub read: ReadArgs,

    /// The matcher the thresholds are set with (with --truth): its hop, scales and feature
    /// mode give the candidates (competition and gate are off while mining them). Give the
    /// flags `spot`, `eval-spot` and `watch` will be given; the pack does not record them.
    #[command(flatten, next_help_heading = "Matcher (for setting thresholds)")]
    pub matcher: MatcherArgs,
}

/// Arguments of `templates show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// The pack.
    #[arg(value_name = "PACK")]
    pub pack: PathBuf,

    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,

    /// Also print every key point.
    #[arg(long)]
    pub features: bool,
}

/// Arguments of `templates segments`.
#[derive(Debug, Args)]
pub struct SegmentsArgs {
    /// Per-frame labels: `seq_id,tstep_id,action_name` (mocap6's actions_per_tstep.csv).
    #[arg(value_name = "LABELS")]
    pub labels: PathBuf,

    /// The motion file the manifest's lines name (written as given).
    #[arg(long, value_name = "FILE")]
    pub file: String,

    /// Only this sequence (seq_id); frames count from its first row, as `--sequence` reads them.
    #[arg(long, value_name = "ID")]
    pub sequence: String,

    /// Cut runs longer than this many frames into chunks of this many (0: whole runs).
    #[arg(long, value_name = "FRAMES", default_value_t = 0)]
    pub chunk: usize,

    /// Write a truth file (`file,time_s,label`, a point at each segment's end) instead.
    #[arg(long)]
    pub truth: bool,

    /// Frame rate for --truth times.
    #[arg(long, value_name = "FPS", default_value_t = 10.0)]
    pub fps: f64,
}

fn parse_override(s: &str) -> Result<(String, f32), String> {
    let (l, v) = s
        .rsplit_once('=')
        .ok_or_else(|| format!("{s:?} is not LABEL=VALUE"))?;
    let v = ranged::<f32>("a number", Interval::NON_NEGATIVE)(v)?;
    if l.is_empty() {
        return Err(format!("{s:?} has an empty label"));
    }
    Ok((l.to_string(), v))
}

/// Run a `templates` subcommand.
///
/// # Errors
/// Reading, building, writing or a bad pack.
pub fn run(c: &TemplatesCommand) -> Result<u8, Error> {
    match c {
        TemplatesCommand::Build(a) => run_build(a),
        TemplatesCommand::Show(a) => run_show(a),
        TemplatesCommand::Segments(a) => run_segments(a),
        TemplatesCommand::Record(a) => crate::cli::commands::record::run(a),
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// What `templates build` reads: the examples, and with truth points the recordings they were
/// cut from and the points themselves (for the calibration).
#[derive(Debug, Default)]
pub struct Sources {
    /// The labelled examples.
    pub examples: Vec<Example>,
    /// The recordings read (with --truth): whole, or with --first their training stretch.
    pub recordings: Vec<Recording>,
    /// The truth points (with --truth).
    pub truth: Vec<TruthPoint>,
}

/// The examples of `templates build`, from a manifest or from truth points, and (with truth
/// points) the recordings they were cut from and the points.
pub fn examples(a: &BuildArgs) -> Result<Sources, Error> {
    let read = a.read.with_kinect_default();
    let mut out = Vec::new();
    let mut recordings = Vec::new();
    if let Some(m) = &a.manifest {
        if !a.files.is_empty() {
            return Err(Error::new(
                "FILES are only read with --truth; --manifest names its own",
            ));
        }
        for lc in manifest::read(m, &read.options())? {
            let mut clip = lc.clip;
            let name = format!(
                "{}:{}-{}",
                lc.entry.path.display(),
                lc.entry.start,
                lc.entry.end
            );
            if let Some(f) = read.fps {
                clip.set_fps(f);
            }
            if let Some(j) = &read.relative_to {
                clip.relative_to(j)
                    .map_err(|e| Error::new(e).context(name.clone()))?;
            }
            let clip = read.select(clip, &name)?;
            out.push(Example {
                label: lc.entry.label,
                name,
                clip,
                origin: None,
            });
        }
        return Ok(Sources {
            examples: out,
            ..Sources::default()
        });
    }
    let Some(truth_path) = &a.truth else {
        return Err(Error::new("give --manifest or --truth"));
    };
    let truth = read_truth(truth_path)?;
    for f in &a.files {
        let base = file_name(f);
        let points: Vec<_> = truth.iter().filter(|p| p.file == base).collect();
        if points.is_empty() {
            eprintln!(
                "morphmatch: {}: no action point in {}; skipped",
                f.display(),
                truth_path.display()
            );
            continue;
        }
        let clip = read.read(f)?;
        let mut points = points;
        points.sort_by(|x, y| x.time_s.total_cmp(&y.time_s));
        let mut head = clip.clone();
        if let Some(k) = a.first {
            let k = k as usize;
            let times: Vec<f64> = points.iter().map(|p| p.time_s).collect();
            if let Some(cut) = cut_after(&times, k) {
                let t0 = clip.time(0);
                let end = (0..clip.frame_count())
                    .find(|&i| clip.time(i) - t0 >= cut)
                    .unwrap_or(clip.frame_count());
                if end >= 2 {
                    head = clip
                        .range(0, end)
                        .map_err(|err| Error::new(err).context(f.display().to_string()))?;
                }
            }
            points.truncate(k);
        }
        for p in points {
            let Some((s, e)) = cut_example(&clip, p.time_s, p.start_s, a.before, a.after) else {
                eprintln!(
                    "morphmatch: {}: action point at {:.3} s is outside the recording; skipped",
                    f.display(),
                    p.time_s
                );
                continue;
            };
            let ex = clip
                .range(s, e)
                .map_err(|err| Error::new(err).context(f.display().to_string()))?;
            out.push(Example {
                label: p.label.clone(),
                name: format!("{base}:{s}-{e}"),
                clip: ex,
                origin: Some((base.clone(), p.time_s)),
            });
        }
        recordings.push(Recording {
            name: base,
            clip: head,
            excluded: Vec::new(),
        });
    }
    if out.is_empty() {
        return Err(Error::new(format!(
            "{}: no action point of the given files",
            truth_path.display()
        )));
    }
    Ok(Sources {
        examples: out,
        recordings,
        truth,
    })
}

/// The recordings in the pack's joint order and frame rate.
fn conformed(built: &Built, recordings: Vec<Recording>) -> Result<Vec<Recording>, Error> {
    let set = &built.set;
    recordings
        .into_iter()
        .map(|Recording { name, clip, .. }| {
            let clip =
                conform(&clip, set, &set.names, set.fps).map_err(|e| e.context(name.clone()))?;
            Ok(Recording {
                name,
                clip,
                excluded: Vec::new(),
            })
        })
        .collect()
}

/// A pack built as `templates build` builds it, before it is written.
#[derive(Debug)]
pub struct BuiltPack {
    /// The pack.
    pub built: Built,
    /// The settings it was built with.
    pub settings: Settings,
    /// With --truth (and without --no-calibrate): the decisions of the thresholds, and how many
    /// training streams they were set on.
    pub decisions: Option<(usize, Decisions)>,
}

/// Build the pack `a` asks for: the examples, the templates, then (with --truth) each
/// template's thresholds set against the training streams ([`decide`]).
///
/// # Errors
/// Reading, building, or a matcher error.
pub fn build_pack(a: &BuildArgs) -> Result<BuiltPack, Error> {
    build_from(a, examples(a)?)
}

/// Build the pack of `a`'s settings from `sources` (examples cut elsewhere, e.g. by `templates
/// record`): with recordings (and without --no-calibrate), each template's thresholds are set
/// against them ([`decide`]).
///
/// # Errors
/// Building, or a matcher error.
pub fn build_from(a: &BuildArgs, sources: Sources) -> Result<BuiltPack, Error> {
    let Sources {
        examples: ex,
        recordings,
        truth,
    } = sources;
    if ex.is_empty() {
        return Err(Error::new("no examples to build templates from"));
    }
    let first = &ex[0].clip;
    let all_linear = first.kinds().iter().all(|&k| k == JointKind::Linear);
    let epsilon = a.epsilon.unwrap_or(if all_linear {
        LINEAR_EPSILON
    } else {
        DEFAULT_EPSILON
    });
    let lambda = a.lambda.unwrap_or(if all_linear {
        LINEAR_LAMBDA
    } else {
        DEFAULT_LAMBDA
    });
    let w = match &a.weights {
        Some(p) => read_weights_file(p, first.joint_names())?,
        None => weights::weights(
            first.joint_names(),
            a.weighting.unwrap_or(weights::DEFAULT_WEIGHTING),
        ),
    };
    let settings = Settings {
        epsilon,
        lambda,
        per_label: a.per_label as usize,
        k: a.k,
        overrides: a.threshold.iter().cloned().collect::<BTreeMap<_, _>>(),
        weights: w,
    };
    let mut built = build(&ex, &settings)?;
    let mut decisions = None;
    if !recordings.is_empty() && !a.no_calibrate {
        let stretches = conformed(&built, recordings)?;
        let origins: Vec<Origin> = built
            .templates
            .iter()
            .map(|t| ex[t.source].origin.clone())
            .collect();
        let cfg = a.matcher.config(built.set.fps)?;
        let d = decide(&mut built, &origins, &stretches, &truth, a.tolerance, cfg)?;
        decisions = Some((stretches.len(), d));
    }
    // The pack records the matcher settings it was calibrated with.
    let recorded = a.matcher.settings().pack_settings(built.set.fps)?;
    built.bytes = emit_with(&built.set, &recorded)?;
    Ok(BuiltPack {
        built,
        settings,
        decisions,
    })
}

/// Run `templates build`: build, write the pack, print the report (the separation table).
///
/// # Errors
/// Reading, building or writing.
pub fn run_build(a: &BuildArgs) -> Result<u8, Error> {
    let BuiltPack {
        built,
        settings,
        decisions,
    } = build_pack(a)?;
    std::fs::write(&a.output, &built.bytes)
        .map_err(|e| Error::new(e).context(a.output.display().to_string()))?;
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    if a.json {
        writeln!(
            out,
            "{}",
            build_json(&built, &settings, &a.output, decisions.as_ref())
        )?;
    } else {
        print_build(&mut out, &built, &settings, &a.output, decisions.as_ref())?;
    }
    out.flush()?;
    Ok(EXIT_OK)
}

fn cal_json(c: &Calibration) -> serde_json::Value {
    let num = |v: f64| {
        if v.is_finite() {
            serde_json::json!(v)
        } else {
            serde_json::Value::Null
        }
    };
    serde_json::json!({
        "within": {"n": c.within.n, "mean": num(c.within.mean), "sd": num(c.within.sd)},
        "between": {"n": c.between.n, "min": num(c.between.min), "mean": num(c.between.mean)},
        "threshold": json::f32(c.threshold),
        "overridden": c.overridden,
        "between_below": c.between_below,
        "within_above": c.within_above,
        "auc": num(c.auc),
    })
}

/// The decisions of a build: the training streams, then per template EMD and SPRING.
type Calibrated = (usize, Decisions);

fn decision_json(d: &Decision) -> serde_json::Value {
    serde_json::json!({
        "positives": d.evidence.positives.len(),
        "synthetic": d.evidence.synthetic,
        "missed": d.evidence.missed,
        "negatives": d.evidence.negatives.len(),
        "threshold": d.choice.map(|c| json::f32(c.threshold)),
        "train_f1": d.choice.map(|c| c.f1),
        "tp": d.choice.map(|c| c.tp),
        "fp": d.choice.map(|c| c.fp),
        "fn": d.choice.map(|c| c.fn_),
    })
}

fn build_json(b: &Built, s: &Settings, path: &Path, cal: Option<&Calibrated>) -> serde_json::Value {
    serde_json::json!({
        "decision": cal.map(|(n, d)| serde_json::json!({
            "streams": n,
            "templates": d.iter().map(|(e, sp)| serde_json::json!({
                "emd": decision_json(e), "spring": decision_json(sp),
            })).collect::<Vec<_>>(),
        })),
        "pack": path.display().to_string(),
        "bytes": b.bytes.len(),
        "examples": b.examples,
        "fps": json::f32(b.fps),
        "epsilon": json::f32(s.epsilon),
        "lambda": json::f32(s.lambda),
        "k": s.k,
        "spring_metric": "spring",
        "templates": b.templates.iter().enumerate().map(|(i, t)| serde_json::json!({
            "label": t.label,
            "example": t.example,
            "label_examples": t.label_examples,
            "frames": t.frames,
            "key_points": t.key_points.iter().sum::<usize>(),
            "pack_threshold": json::f32(b.set.templates[i].threshold),
            "pack_spring_threshold": json::f32(b.set.templates[i].spring_threshold),
            "emd": cal_json(&t.emd),
            "spring": cal_json(&t.spring),
        })).collect::<Vec<_>>(),
    })
}

fn print_build(
    out: &mut impl Write,
    b: &Built,
    s: &Settings,
    path: &Path,
    cal: Option<&Calibrated>,
) -> io::Result<()> {
    writeln!(
        out,
        "{}: {} templates from {} examples, {} bytes (fps {:.2}, epsilon {}, lambda {}; example-based threshold = mean + {} sd of within)",
        path.display(),
        b.templates.len(),
        b.examples,
        b.bytes.len(),
        b.fps,
        s.epsilon,
        s.lambda,
        s.k
    )?;
    writeln!(
        out,
        "{:<18} {:>4} {:>6} {:>10} {:>9} {:>10} {:>10} {:>10} {:>9} {:>9} {:>6}",
        "label",
        "n",
        "frames",
        "within",
        "sd",
        "betw min",
        "betw mean",
        "threshold",
        "betw<=thr",
        "within>thr",
        "auc"
    )?;
    let row = |out: &mut dyn Write, name: &str, n: usize, frames: u32, c: &Calibration| {
        writeln!(
            out,
            "{:<18} {:>4} {:>6} {:>10.3} {:>9.3} {:>10.3} {:>10.3} {:>10.3}{} {:>8.1}% {:>8.1}% {:>6.3}",
            name,
            n,
            frames,
            c.within.mean,
            c.within.sd,
            c.between.min,
            c.between.mean,
            c.threshold,
            if c.overridden { "*" } else { " " },
            100.0 * c.between_below,
            100.0 * c.within_above,
            c.auc
        )
    };
    writeln!(out, "EMD (motion distance, paper eq. 1):")?;
    for t in &b.templates {
        row(out, &t.label, t.label_examples, t.frames, &t.emd)?;
    }
    writeln!(
        out,
        "SPRING (subsequence DTW of the template in each example, the core's Spring):"
    )?;
    for t in &b.templates {
        row(out, &t.label, t.label_examples, t.frames, &t.spring)?;
    }
    let n = b.templates.len().max(1) as f64;
    for (metric, pick) in [
        (
            "EMD",
            (|t: &TemplateReport| &t.emd) as fn(&TemplateReport) -> &Calibration,
        ),
        ("SPRING", |t: &TemplateReport| &t.spring),
    ] {
        let mean = |f: &dyn Fn(&Calibration) -> f64| {
            b.templates.iter().map(|t| f(pick(t))).sum::<f64>() / n
        };
        writeln!(
            out,
            "{metric} macro: {:.1}% of between-label distances at or under the threshold, {:.1}% of within-label above, auc {:.3}",
            100.0 * mean(&|c| c.between_below),
            100.0 * mean(&|c| c.within_above),
            mean(&|c| c.auc)
        )?;
    }
    writeln!(out, "(* = --threshold)")?;
    if let Some((n, d)) = cal {
        writeln!(
            out,
            "thresholds set on {n} training streams, each template's at its best F1 (candidates: \
             positives at its label's other action points + synthetic, missed, negatives):"
        )?;
        writeln!(
            out,
            "{:<18} {:>6} {:>4} {:>4} {:>6} {:>10} {:>6} {:>6} {:>4} {:>6} {:>10} {:>6}",
            "label",
            "EMD pos",
            "syn",
            "miss",
            "neg",
            "threshold",
            "f1",
            "SPRING",
            "syn",
            "neg",
            "threshold",
            "f1"
        )?;
        for (t, (e, sp)) in b.templates.iter().zip(d) {
            let th = |x: &Decision| {
                x.choice.map_or(("kept".to_string(), "-".to_string()), |c| {
                    (format!("{:.4}", c.threshold), format!("{:.3}", c.f1))
                })
            };
            let (et, ef) = th(e);
            let (st, sf) = th(sp);
            writeln!(
                out,
                "{:<18} {:>7} {:>4} {:>4} {:>6} {:>10} {:>6} {:>6} {:>4} {:>6} {:>10} {:>6}",
                t.label,
                e.evidence.positives.len(),
                e.evidence.synthetic,
                e.evidence.missed,
                e.evidence.negatives.len(),
                et,
                ef,
                sp.evidence.positives.len(),
                sp.evidence.synthetic,
                sp.evidence.negatives.len(),
                st,
                sf
            )?;
        }
        writeln!(
            out,
            "the pack holds these thresholds (--no-calibrate: the example-based ones above)"
        )?;
    }
    Ok(())
}

fn run_show(a: &ShowArgs) -> Result<u8, Error> {
    let name = a.pack.display().to_string();
    let bytes = std::fs::read(&a.pack).map_err(|e| Error::new(e).context(name.clone()))?;
    let header = validate(&bytes).map_err(|e| Error::new(e).context(name.clone()))?;
    if header.templates as usize > MAX_TEMPLATES {
        return Err(Error::new(format!(
            "{} templates: this build shows at most {MAX_TEMPLATES}",
            header.templates
        ))
        .context(name));
    }
    let pack = Box::new(
        Pack::<MAX_TEMPLATES>::parse(&bytes).map_err(|e| Error::new(e).context(name.clone()))?,
    );
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    let joints: Vec<_> = (0..pack.joints()).filter_map(|j| pack.joint(j)).collect();
    let mut buf = Vec::new();
    let mut feats = |t: &morphmatch_core::pack::TemplateView<'_>, j: usize| -> Vec<Feature> {
        buf.resize(t.key_points(j).unwrap_or(0), Feature::default());
        let n = t.features(j, &mut buf).unwrap_or(0);
        buf[..n].to_vec()
    };
    if a.json {
        let templates: Vec<_> = (0..pack.templates())
            .filter_map(|k| pack.template(k))
            .map(|t| {
                let mut v = serde_json::json!({
                    "label": t.label(),
                    "threshold": json::f32(t.threshold()),
                    "spring_threshold": json::f32(t.spring_threshold()),
                    "frames": t.frames(),
                    "key_points": (0..pack.joints()).map(|j| t.key_points(j).unwrap_or(0)).collect::<Vec<_>>(),
                    "spring_frames": t.spring_frames(),
                });
                if a.features {
                    v["features"] = (0..pack.joints())
                        .map(|j| feats(&t, j).iter().map(json::feature).collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                        .into();
                }
                v
            })
            .collect();
        let v = serde_json::json!({
            "pack": name,
            "bytes": bytes.len(),
            "version": pack.version(),
            "settings": settings_json(&pack.settings()),
            "lambda": json::f32(pack.lambda()),
            "epsilon": json::f32(pack.epsilon()),
            "fps": json::f32(pack.fps()),
            "joints": joints.iter().map(|j| serde_json::json!({
                "name": j.name, "kind": kind_name(j.kind), "weight": json::f32(j.weight),
            })).collect::<Vec<_>>(),
            "templates": templates,
        });
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "{name}: template pack v{}, {} bytes, {} joints, {} templates, lambda {}, epsilon {}, fps {}",
            pack.version(),
            bytes.len(),
            pack.joints(),
            pack.templates(),
            pack.lambda(),
            pack.epsilon(),
            pack.fps()
        )?;
        writeln!(
            out,
            "matcher settings{}: {}",
            if pack.version() == 1 {
                " (version 1 records none: those it was used with)"
            } else {
                ""
            },
            settings_text(&pack.settings())
        )?;
        writeln!(out, "joints:")?;
        for (j, info) in joints.iter().enumerate() {
            writeln!(
                out,
                "  {j:>3} {:<20} {:<6} weight {}",
                info.name,
                kind_name(info.kind),
                info.weight
            )?;
        }
        writeln!(out, "templates:")?;
        for k in 0..pack.templates() {
            let Some(t) = pack.template(k) else { continue };
            let counts: Vec<String> = (0..pack.joints())
                .map(|j| t.key_points(j).unwrap_or(0).to_string())
                .collect();
            writeln!(
                out,
                "  {k:>3} {:<18} threshold {:.4}  spring {:.4}  frames {}  spring frames {}  key points {}",
                t.label(),
                t.threshold(),
                t.spring_threshold(),
                t.frames(),
                t.spring_frames(),
                counts.join(" ")
            )?;
            if a.features {
                for (j, info) in joints.iter().enumerate() {
                    for f in feats(&t, j) {
                        writeln!(
                            out,
                            "      {:<16} t {:.4}  m {:.4}  p {} {} {}",
                            info.name, f.t, f.m, f.p[0], f.p[1], f.p[2]
                        )?;
                    }
                }
            }
        }
    }
    out.flush()?;
    Ok(EXIT_OK)
}

/// A pack's matcher settings in the words of the flags.
fn settings_text(s: &PackSettings) -> String {
    let scales: Vec<String> = s.scales().iter().map(f32::to_string).collect();
    let features = match (s.mode, s.refine) {
        (FeatureMode::Batch, _) => "batch".to_string(),
        (_, Some(f)) => format!("refined at {f}"),
        _ => "incremental".to_string(),
    };
    format!(
        "hop {}, scales {}, competition {} (hold {} frames, overlap {}), motion gate {}, budget {}, features {features}",
        s.hop,
        scales.join(","),
        if s.compete { "on" } else { "off" },
        s.hold,
        s.overlap,
        s.motion_gate.map_or("off".to_string(), |g| g.to_string()),
        s.budget.map_or("none".to_string(), |b| b.to_string()),
    )
}

/// A pack's matcher settings as JSON (0 for an off motion gate and no budget, as the flags).
fn settings_json(s: &PackSettings) -> serde_json::Value {
    serde_json::json!({
        "hop": s.hop,
        "scales": json::f32s(s.scales()),
        "compete": s.compete,
        "hold_frames": s.hold,
        "overlap": json::f32(s.overlap),
        "motion_gate": json::f32(s.motion_gate.unwrap_or(0.0)),
        "budget": s.budget.unwrap_or(0),
        "batch": s.mode == FeatureMode::Batch,
        "refine": s.refine.map(json::f32),
    })
}

fn run_segments(a: &SegmentsArgs) -> Result<u8, Error> {
    let name = a.labels.display().to_string();
    let text =
        std::fs::read_to_string(&a.labels).map_err(|e| Error::new(e).context(name.clone()))?;
    let mut labels = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.trim_end_matches('\r');
        if l.trim().is_empty() || (k == 0 && l.starts_with("seq_id")) {
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 3 {
            return Err(
                Error::new(format!("expected seq_id,tstep_id,action_name, found {l:?}"))
                    .context(format!("{name}:{}:1", k + 1)),
            );
        }
        if f[0].trim() == a.sequence {
            labels.push(f[2].trim().to_string());
        }
    }
    if labels.is_empty() {
        return Err(Error::new(format!("no row of sequence {:?}", a.sequence)).context(name));
    }
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    if a.truth {
        writeln!(out, "file,time_s,label")?;
    } else {
        writeln!(out, "file,start_frame,end_frame,label")?;
    }
    for (s, e, l) in label_runs(&labels, a.chunk) {
        if a.truth {
            writeln!(out, "{},{:.4},{l}", a.file, (e - 1) as f64 / a.fps)?;
        } else {
            writeln!(out, "{},{s},{e},{l}", a.file)?;
        }
    }
    out.flush()?;
    Ok(EXIT_OK)
}
