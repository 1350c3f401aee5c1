//! `morphmatch eval-spot --templates PACK --truth TRUTH.csv FILES...`: spot every recording with
//! the core's matcher and score the events against truth action points (the protocol of
//! docs/measurements.md, "Spotting"; the rule is [`crate::spotting::score`]): per label precision, recall, F1, macro averages, latency.
//!
//! With `--train FILE,...` the thresholds are first calibrated on training recordings (never the
//! evaluated ones, nor those the templates were cut from): [`crate::spotting::calibrate::sweep`] multiplies
//! every pack threshold by each factor of its sweep, spots the training recordings with the real
//! matcher, and the factor of the best training macro F1 is used for the evaluated run.
//!
//! With `--protocol user|cross|lopo` it builds its own packs, as `templates build` does
//! ([`crate::cli::commands::templates::build_pack`]), per person or from some people, and pools
//! the counts of every fold (docs/measurements.md, "User-dependent protocol").

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use std::collections::BTreeMap;

use clap::{Args, Parser};
use morphmatch_core::matcher::Templates;
use regex::Regex;

use crate::cli::args::{matcher_config, MatchArgs, ReadArgs};
use crate::cli::commands::record::{auto_sources, CutCheck, END_SLACK};
use crate::cli::commands::templates::{build_from, build_pack, BuildArgs};
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::json;
use crate::spotting::calibrate::{spot_all, sweep, Recording, Sweep};
use crate::spotting::decide::cut_after;
use crate::spotting::plot::decision_plot;
use crate::spotting::score::{quantile, read_truth, score, Detection, SpotScore, TruthPoint};
use crate::spotting::segment::SegmentConfig;
use crate::spotting::setup::{conform, pack_joint_names, parse_pack, read_pack_bytes};
use crate::spotting::templates::{new_matcher, stream_error, SpotEvent, WithThresholds};
use crate::spotting::trace::trace;
use morphmatch_core::matcher::MatcherConfig;

/// Arguments of `eval-spot`.
#[derive(Debug, Args)]
pub struct EvalSpotArgs {
    /// The template pack (not with --protocol, which builds its own).
    #[arg(
        long,
        value_name = "PACK",
        required_unless_present = "protocol",
        conflicts_with = "protocol"
    )]
    pub templates: Option<PathBuf>,

    /// Build packs and score them by a protocol (docs/measurements.md): `user` (each person's
    /// pack from the first --first K points of their own recordings, scored after them),
    /// `cross` (packs from --train-people, scored on the others), `lopo` (leave one person out).
    ///
    /// Packs are built as `templates build --truth TRUTH [--first K]` builds them with its
    /// defaults, the read flags and the matcher flags given here. tp, fp and fn are summed over
    /// people, then F1 per label and the mean.
    #[arg(long, value_name = "PROTOCOL", value_enum)]
    pub protocol: Option<Protocol>,

    /// Examples per recording for the packs of --protocol (required for `user`; `cross` and
    /// `lopo` use every point without it).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    pub first: Option<u32>,

    /// Templates per label for the packs of --protocol, as `templates build --per-label`
    /// (default: its default).
    #[arg(long, value_name = "N", requires = "protocol", value_parser = clap::value_parser!(u32).range(0..=64))]
    pub per_label: Option<u32>,

    /// How the examples of `--protocol user` are cut: `truth` (around the first K action points)
    /// or `auto` (the first K repetitions `templates record`'s segmenter finds in the same
    /// stretch, each recording's truth label; docs/measurements.md, "Recording examples").
    #[arg(long, value_name = "HOW", value_enum, default_value_t = CutMode::Truth)]
    pub cut: CutMode,

    /// Score each recording only after its first K action points (the examples of `templates
    /// build --first K`): from halfway between the K-th and the (K+1)-th point; events and
    /// truth before that are ignored. With `--protocol user`, K is --first.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "protocol")]
    pub after_examples: Option<u32>,

    /// Recordings whose file name matches this regular expression are scored whole and give
    /// no examples (on MSRC-12 a second take of a gesture, `_<gesture>A_p<NN>`: `A_p\d+`).
    #[arg(long, value_name = "PATTERN")]
    pub whole: Option<String>,

    /// The person of a recording: capture group 1 of this regular expression on its file name
    /// (with --protocol).
    #[arg(long, value_name = "REGEX", default_value = r"_p(\d+)")]
    pub person: String,

    /// The people whose recordings build the pack of `--protocol cross`, comma-separated (as
    /// --person captures them, e.g. `01,02,03`); the others are scored.
    #[arg(long, value_name = "PEOPLE", value_delimiter = ',')]
    pub train_people: Vec<String>,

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

/// How `--protocol user` cuts its examples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CutMode {
    /// Around the truth action points.
    Truth,
    /// By the segmenter of `templates record`.
    Auto,
}

/// How `--protocol` builds and scores packs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Protocol {
    /// Per person: a pack from the first K points of their recordings, scored after them.
    User,
    /// A pack from --train-people, scored on every other person's recordings.
    Cross,
    /// Per person: a pack from every other person, scored on theirs.
    Lopo,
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
    if let Some(p) = a.protocol {
        return run_protocol(a, p);
    }
    let templates = a
        .templates
        .as_ref()
        .ok_or_else(|| Error::new("give --templates PACK or --protocol"))?;
    let whole = whole_pattern(a)?;
    let bytes = read_pack_bytes(templates)?;
    let pack = parse_pack(&bytes, templates)?;
    let names = pack_joint_names(&pack);
    let fps = f64::from(pack.fps());
    let truth = read_truth(&a.truth)?;
    let read = a.read.with_kinect_default();
    let settings = a.matching.for_pack(&pack, templates);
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
    let (det, kept) = scored_part(
        &test,
        &events,
        &truth,
        a.after_examples.map(|k| k as usize),
        whole.as_ref(),
    );
    let sc = score(&kept, &det, a.tolerance);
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
            templates,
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

fn whole_pattern(a: &EvalSpotArgs) -> Result<Option<Regex>, Error> {
    a.whole
        .as_deref()
        .map(|w| Regex::new(w).map_err(|e| Error::new(e).context("--whole")))
        .transpose()
}

/// The events (as the evaluation sees them) and truth points of `recs` that are scored: with
/// `k`, only from each recording's cut ([`cut_after`] its first `k` points; a recording with no
/// more points than that is not scored), except recordings whose name `whole` matches, which are
/// scored whole as they are without `k`.
fn scored_part(
    recs: &[Recording],
    events: &BTreeMap<String, Vec<SpotEvent>>,
    truth: &[TruthPoint],
    k: Option<usize>,
    whole: Option<&Regex>,
) -> (BTreeMap<String, Vec<Detection>>, Vec<TruthPoint>) {
    let mut det = BTreeMap::new();
    let mut kept = Vec::new();
    for r in recs {
        let pts: Vec<&TruthPoint> = truth.iter().filter(|p| p.file == r.name).collect();
        let cut = match k {
            Some(k) if !whole.is_some_and(|w| w.is_match(&r.name)) => {
                let times: Vec<f64> = pts.iter().map(|p| p.time_s).collect();
                cut_after(&times, k)
            }
            _ => Some(0.0),
        };
        let Some(cut) = cut else { continue };
        let t0 = if r.clip.frame_count() > 0 {
            r.clip.time(0)
        } else {
            0.0
        };
        let ev = events.get(&r.name).map_or(&[][..], Vec::as_slice);
        det.insert(
            r.name.clone(),
            ev.iter()
                .filter(|e| e.decided_s - t0 >= cut)
                .map(|e| Detection {
                    label: e.label.clone(),
                    time_s: e.decided_s,
                })
                .collect(),
        );
        kept.extend(pts.into_iter().filter(|p| p.time_s >= cut).cloned());
    }
    (det, kept)
}

/// One fold of a protocol: its name, the recordings its pack is built from, those it scores.
struct Fold {
    name: String,
    train: Vec<PathBuf>,
    test: Vec<PathBuf>,
}

fn folds(a: &EvalSpotArgs, p: Protocol, whole: Option<&Regex>) -> Result<Vec<Fold>, Error> {
    let re = Regex::new(&a.person).map_err(|e| Error::new(e).context("--person"))?;
    let mut people: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for f in &a.files {
        let name = f
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let who = re
            .captures(&name)
            .and_then(|c| c.get(1))
            .ok_or_else(|| {
                Error::new(format!(
                    "--person {:?} does not match {name:?} (group 1 names the person)",
                    a.person
                ))
            })?
            .as_str()
            .to_string();
        people.entry(who).or_default().push(f.clone());
    }
    let examples_of = |files: &[PathBuf]| -> Vec<PathBuf> {
        files
            .iter()
            .filter(|f| {
                !whole.is_some_and(|w| {
                    w.is_match(&f.file_name().unwrap_or_default().to_string_lossy())
                })
            })
            .cloned()
            .collect()
    };
    let all_but = |who: &str| -> Vec<PathBuf> {
        people
            .iter()
            .filter(|(p, _)| p.as_str() != who)
            .flat_map(|(_, f)| f.iter().cloned())
            .collect()
    };
    Ok(match p {
        Protocol::User => people
            .iter()
            .map(|(who, f)| Fold {
                name: who.clone(),
                train: examples_of(f),
                test: f.clone(),
            })
            .collect(),
        Protocol::Lopo => people
            .iter()
            .map(|(who, f)| Fold {
                name: who.clone(),
                train: examples_of(&all_but(who)),
                test: f.clone(),
            })
            .collect(),
        Protocol::Cross => {
            if a.train_people.is_empty() {
                return Err(Error::new("--protocol cross needs --train-people"));
            }
            if let Some(x) = a.train_people.iter().find(|x| !people.contains_key(*x)) {
                return Err(Error::new(format!(
                    "--train-people: no recording of person {x:?} among FILES"
                )));
            }
            let (train, test): (Vec<_>, Vec<_>) = people
                .iter()
                .partition(|(who, _)| a.train_people.contains(who));
            let cat = |v: Vec<(&String, &Vec<PathBuf>)>| -> Vec<PathBuf> {
                v.into_iter().flat_map(|(_, f)| f.iter().cloned()).collect()
            };
            vec![Fold {
                name: format!("{} -> others", a.train_people.join(",")),
                train: examples_of(&cat(train)),
                test: cat(test),
            }]
        }
    })
}

/// `templates build`'s arguments with its defaults, for a protocol's pack.
fn build_args(a: &EvalSpotArgs, train: &[PathBuf], first: Option<u32>) -> BuildArgs {
    #[derive(Parser)]
    struct Only {
        #[command(flatten)]
        b: BuildArgs,
    }
    let mut b = Only::parse_from([
        "morphmatch".into(),
        "--truth".into(),
        a.truth.clone().into_os_string(),
        "-o".into(),
        "-".into(),
        "-".into(),
    ])
    .b;
    b.files = train.to_vec();
    b.first = first;
    if let Some(n) = a.per_label {
        b.per_label = n;
    }
    b.tolerance = a.tolerance;
    b.read = a.read.clone();
    b.matcher = a.matching.matcher.clone();
    b
}

fn run_protocol(a: &EvalSpotArgs, p: Protocol) -> Result<u8, Error> {
    let whole = whole_pattern(a)?;
    if p == Protocol::User && a.first.is_none() {
        return Err(Error::new("--protocol user needs --first K"));
    }
    if a.cut == CutMode::Auto && p != Protocol::User {
        return Err(Error::new("--cut auto is for --protocol user"));
    }
    let mut check = CutCheck::default();
    let truth = read_truth(&a.truth)?;
    let read = a.read.with_kinect_default();
    let folds = folds(a, p, whole.as_ref())?;
    let mut all_det = BTreeMap::new();
    let mut all_truth = Vec::new();
    let mut per_fold = Vec::new();
    for (i, f) in folds.iter().enumerate() {
        eprintln!(
            "morphmatch: {}/{} {}: pack from {} recordings, scoring {}",
            i + 1,
            folds.len(),
            f.name,
            f.train.len(),
            f.test.len()
        );
        let built = if a.cut == CutMode::Auto {
            let k = a.first.unwrap_or(1) as usize;
            let b = build_args(a, &f.train, a.first);
            let (sources, c) = auto_sources(
                &f.train,
                &truth,
                k,
                &read,
                SegmentConfig::default(),
                (b.before, b.after),
            )?;
            eprintln!(
                "morphmatch: {}: {} automatic cuts, {} with a truth point in them or within {END_SLACK} s of their end; {} of {} recordings gave fewer than {k}",
                f.name, c.cuts, c.hits, c.short, c.recordings
            );
            check.cuts += c.cuts;
            check.hits += c.hits;
            check.short += c.short;
            check.recordings += c.recordings;
            build_from(&b, sources)?.built
        } else {
            build_pack(&build_args(a, &f.train, a.first))?.built
        };
        let set = WithThresholds::scaled(&built.set, a.matching.threshold_scale);
        let cfg = matcher_config(&a.matching, built.set.fps)?;
        let test = recordings(
            &built.set,
            &built.set.names,
            built.set.fps,
            &read,
            &streams(&f.test, &[]),
        )?;
        let events = spot_all(&set, cfg, &test)?;
        let k = (p == Protocol::User).then(|| a.first.unwrap_or(0) as usize);
        let (det, kept) = scored_part(&test, &events, &truth, k, whole.as_ref());
        let sc = score(&kept, &det, a.tolerance);
        eprintln!(
            "morphmatch: {}: {} templates, macro F1 {:.3}",
            f.name,
            built.set.templates.len(),
            sc.macro_prf().2
        );
        per_fold.push((f.name.clone(), built.set.templates.len(), sc));
        all_det.extend(det);
        all_truth.extend(kept);
    }
    let pooled = score(&all_truth, &all_det, a.tolerance);
    let mut w = io::stdout().lock();
    let name = format!("{p:?}").to_lowercase();
    if a.json {
        let (pp, r, f) = pooled.macro_prf();
        let v = serde_json::json!({
            "protocol": name,
            "first": a.first,
            "metric": format!("{:?}", a.matching.metric).to_lowercase(),
            "tolerance_s": json::secs(a.tolerance),
            "folds": per_fold.iter().map(|(n, t, sc)| serde_json::json!({
                "name": n, "templates": t, "macro_f1": sc.macro_prf().2,
            })).collect::<Vec<_>>(),
            "macro": {"precision": pp, "recall": r, "f1": f},
            "cuts": (a.cut == CutMode::Auto).then(|| serde_json::json!({
                "cuts": check.cuts, "hits": check.hits, "end_slack_s": END_SLACK,
                "short_recordings": check.short, "recordings": check.recordings,
            })),
            "labels": pooled.labels.iter().map(|(l, s)| serde_json::json!({
                "label": l, "tp": s.tp, "fp": s.fp, "fn": s.fn_,
                "precision": s.precision(), "recall": s.recall(), "f1": s.f1(),
            })).collect::<Vec<_>>(),
        });
        writeln!(w, "{v}")?;
    } else {
        writeln!(
            w,
            "protocol {name}, first {}, metric {:?}, tolerance {} s: tp, fp, fn pooled over {} folds",
            a.first.map_or("all".to_string(), |k| k.to_string()),
            a.matching.metric,
            a.tolerance,
            per_fold.len()
        )?;
        for (n, t, sc) in &per_fold {
            writeln!(
                w,
                "fold {n:<14} {t:>3} templates  macro f1 {:.3}",
                sc.macro_prf().2
            )?;
        }
        pooled.write_table(&mut w)?;
        if a.cut == CutMode::Auto {
            writeln!(
                w,
                "automatic cuts: {} of {} ({:.1}%) hold a truth point or end within {END_SLACK} s before one; {} of {} recordings gave fewer than K",
                check.hits,
                check.cuts,
                100.0 * check.hits as f64 / check.cuts.max(1) as f64,
                check.short,
                check.recordings
            )?;
        }
    }
    w.flush()?;
    Ok(EXIT_OK)
}
