//! `morphmatch eval --manifest MANIFEST`: the paper's section 4 in one command. Every clip is a
//! query against all the others (itself left out) under each metric; out come (a) a distance
//! matrix heatmap per metric, clips grouped by label, normalised by its own min and max (Fig. 4);
//! (b) the average precision-recall curve of every metric in one plot and a CSV (Fig. 5), and one
//! plot per label (Fig. 6); (c) mAP and interpolated precision at recall 0.1 ... 1.0 per metric;
//! (d) the matching time per label and metric (Table 1) and the all-pairs time. Definitions are in
//! [`crate::retrieval::eval`].

use std::fmt::Write as _;
use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use crate::cli::args::ProtocolArgs;
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::io::formats::{Layout, ReadOptions};
use crate::io::manifest;
use crate::json;
use crate::motion::Clip;
use crate::retrieval::eval::{self, Matrix, PrSummary, RECALL_LEVELS};
use crate::retrieval::metric::prepare_all;
use crate::retrieval::metric::{Metric, Protocol};
use crate::retrieval::plot;

/// Arguments of `eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The labelled segments: `file,start_frame,end_frame,label` lines.
    #[arg(long, value_name = "MANIFEST")]
    pub manifest: PathBuf,

    /// The metrics to compare, comma-separated.
    ///
    /// By default every metric this build has among emd, dtw and us.
    #[arg(long, value_name = "METRICS", value_enum, value_delimiter = ',')]
    pub metrics: Option<Vec<Metric>>,

    /// Write the figures here: `matrix-<metric>.png`, `pr.png`, `pr.csv`, `pr-<label>.png`,
    /// `eval.json`.
    ///
    /// The folder is created if needed. Without it, only the figures' numbers are printed.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Print one JSON object with every figure instead of text.
    #[arg(long)]
    pub json: bool,

    /// Column layout preset of the manifest's motion files.
    #[arg(long, value_name = "LAYOUT", value_enum, default_value_t = Layout::Auto)]
    pub layout: Layout,

    /// How clips are prepared and compared.
    #[command(flatten)]
    pub protocol: ProtocolArgs,
}

/// A progress bar on standard error that shows itself only once its work has taken a second,
/// and never when standard error is not a terminal.
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: bool,
    tty: bool,
}

impl Progress {
    /// A bar of `len` steps, labelled `what`.
    pub fn new(len: usize, what: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::hidden());
        if let Ok(s) = ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}") {
            bar.set_style(s.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        Progress {
            bar,
            start: Instant::now(),
            shown: false,
            tty: io::stderr().is_terminal(),
        }
    }

    /// One step done.
    pub fn tick(&mut self) {
        self.bar.inc(1);
        if !self.shown && self.tty && self.start.elapsed() > Duration::from_secs(1) {
            self.shown = true;
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Remove the bar.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// One metric's results.
#[derive(Debug)]
struct MetricRun {
    metric: Metric,
    prepare_s: f64,
    matrix: Matrix,
    all: PrSummary,
    per_label: Vec<(String, PrSummary, f64)>,
}

/// Run `eval`.
///
/// # Errors
/// An unreadable manifest or motion file, an unavailable metric, a figure that cannot be
/// written, or a failure to write to standard output.
pub fn run(a: &EvalArgs) -> Result<u8, Error> {
    let opts = ReadOptions {
        layout: a.layout,
        ..ReadOptions::default()
    };
    let segs = manifest::read(&a.manifest, &opts)?;
    if segs.len() < 2 {
        return Err(Error::new("fewer than 2 segments: nothing to compare")
            .context(a.manifest.display().to_string()));
    }
    let labels: Vec<String> = segs.iter().map(|s| s.entry.label.clone()).collect();
    let names: Vec<String> = segs
        .iter()
        .map(|s| {
            format!(
                "{}[{}..{}]",
                s.entry.path.display(),
                s.entry.start,
                s.entry.end
            )
        })
        .collect();
    let metrics: Vec<Metric> = match &a.metrics {
        Some(m) => m.clone(),
        None => [Metric::Emd, Metric::Dtw, Metric::Us]
            .into_iter()
            .filter(|m| m.available())
            .collect(),
    };
    let mut protocol = a.protocol.paper();
    let shortest = segs.iter().map(|s| s.clip.frame_count()).min().unwrap_or(0);
    let mut notes = Vec::new();
    if let Some(n) = a.protocol.adapt_us_query(&mut protocol, shortest) {
        if metrics.contains(&Metric::Us) {
            notes.push(format!(
                "Uniform Scaling's query: {n} frames, the shortest clip's length (128 at most; --us-query sets it)"
            ));
        }
    }
    let order = eval::label_order(&labels);
    let mut runs = Vec::new();
    for &metric in &metrics {
        let space = a.protocol.space(metric, protocol.clone(), &segs[0].clip)?;
        if runs.is_empty() {
            notes.push(root_note(
                &space.protocol,
                &segs[0].clip,
                !a.protocol.no_root_velocity,
            ));
        }
        let protocol_used = space.protocol.clone();
        let t0 = Instant::now();
        let items = prepare_all(&space, segs.iter().map(|s| &s.clip))?;
        let prepare_s = t0.elapsed().as_secs_f64();
        let mut bar = Progress::new(items.len(), metric.name());
        let matrix = eval::matrix(&space, &items, || bar.tick())?;
        bar.finish();
        let per_query: Vec<_> = (0..matrix.n)
            .map(|q| eval::query_pr(&matrix, &labels, q))
            .collect();
        let every: Vec<usize> = (0..matrix.n).collect();
        let all = eval::summarise(&per_query, &every);
        let per_label = order
            .iter()
            .map(|l| {
                let qs: Vec<usize> = every.iter().copied().filter(|&q| &labels[q] == l).collect();
                let ms = qs.iter().map(|&q| matrix.query_s[q]).sum::<f64>() * 1e3
                    / qs.len().max(1) as f64;
                (l.clone(), eval::summarise(&per_query, &qs), ms)
            })
            .collect();
        runs.push(MetricRun {
            metric,
            prepare_s,
            matrix,
            all,
            per_label,
        });
        protocol = protocol_used;
    }
    let report = to_json(a, &protocol, &labels, &runs);
    if let Some(dir) = &a.out {
        write_figures(dir, &labels, &names, &order, &runs, &report)?;
    }
    let mut out = io::BufWriter::new(io::stdout().lock());
    if a.json {
        writeln!(out, "{report}")?;
    } else {
        out.write_all(text_report(a, &labels, &order, &runs, &notes).as_bytes())?;
    }
    out.flush()?;
    Ok(EXIT_OK)
}

fn round(x: f64, digits: i32) -> f64 {
    let p = 10f64.powi(digits);
    (x * p).round() / p
}

fn pr_json(s: &PrSummary) -> serde_json::Value {
    json!({
        "queries": s.queries,
        "map": round(s.map, 4),
        "precision_at_recall": RECALL_LEVELS.iter().zip(&s.precision)
            .map(|(r, p)| json!({"recall": r, "precision": round(*p, 4)}))
            .collect::<Vec<_>>(),
    })
}

fn to_json(
    a: &EvalArgs,
    p: &crate::retrieval::metric::Protocol,
    labels: &[String],
    runs: &[MetricRun],
) -> serde_json::Value {
    let mut metrics = serde_json::Map::new();
    for r in runs {
        let per_label: serde_json::Map<String, serde_json::Value> = r
            .per_label
            .iter()
            .map(|(l, s, ms)| {
                let mut v = pr_json(s);
                v["clips"] = json!(labels.iter().filter(|x| *x == l).count());
                v["query_ms"] = json!(round(*ms, 3));
                (l.clone(), v)
            })
            .collect();
        let mut v = pr_json(&r.all);
        v["prepare_s"] = json!(round(r.prepare_s, 4));
        v["all_pairs_s"] = json!(round(r.matrix.all_pairs_s(), 4));
        v["pairs"] = json!(r.matrix.n * (r.matrix.n - 1));
        v["per_label"] = serde_json::Value::Object(per_label);
        metrics.insert(r.metric.name().to_string(), v);
    }
    json!({
        "manifest": a.manifest.display().to_string(),
        "clips": labels.len(),
        "labels": eval::label_order(labels),
        "protocol": {
            "frames": p.frames,
            "band": json::f32(p.band),
            "us_query": p.us_query,
            "us_max_stretch": json::f32(p.us_max_stretch),
            "epsilon": json::f32(p.epsilon),
            "lambda": json::f32(p.lambda),
            "unwrap": p.unwrap,
            "weighting": a.protocol.weights.as_ref().map_or_else(
                || format!("{:?}", a.protocol.weighting.unwrap_or(crate::motion::weights::DEFAULT_WEIGHTING)).to_lowercase(),
                |w| w.display().to_string()),
            "root_velocity": p.root_velocity.map(|r| json!({"scale": json::f32(r.scale), "weight": json::f32(r.weight), "epsilon": json::f32(r.epsilon)})),
            "root": p.root,
        },
        "metrics": metrics,
    })
}

/// What the report says of the root-velocity pseudo-joint: on (scale, weight, the moving root of
/// the first clip) or off, and why when it was not turned off (`asked`).
pub fn root_note(p: &Protocol, like: &Clip, asked: bool) -> String {
    match p.root_velocity {
        Some(rv) => {
            let root = match like.moving_root(p.root.as_deref()) {
                Ok(Some(t)) => like.translations()[t].joint.as_str(),
                _ => p.root.as_deref().unwrap_or("?"),
            };
            format!(
                "root velocity: on, scale {} body heights/s, weight {}, moving root {root}",
                json::f32(rv.scale),
                json::f32(rv.weight)
            )
        }
        None if asked => "root velocity: off, the clips have no translation track or no skeleton to give a body height".to_string(),
        None => "root velocity: off".to_string(),
    }
}

fn text_report(
    a: &EvalArgs,
    labels: &[String],
    order: &[String],
    runs: &[MetricRun],
    notes: &[String],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} clips, {} labels ({})",
        a.manifest.display(),
        labels.len(),
        order.len(),
        order
            .iter()
            .map(|l| format!("{l} {}", labels.iter().filter(|x| *x == l).count()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for n in notes {
        let _ = writeln!(s, "{n}");
    }
    let _ = writeln!(
        s,
        "\nmean average precision and interpolated precision at recall:"
    );
    let _ = write!(s, "{:<8} {:>6}", "metric", "mAP");
    for r in &RECALL_LEVELS[1..] {
        let _ = write!(s, " {:>5.1}", r);
    }
    let _ = writeln!(s);
    for r in runs {
        let _ = write!(s, "{:<8} {:>6.3}", r.metric.name(), r.all.map);
        for p in &r.all.precision[1..] {
            let _ = write!(s, " {p:>5.3}");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\nmAP per label:");
    let _ = write!(s, "{:<12}", "label");
    for r in runs {
        let _ = write!(s, " {:>8}", r.metric.name());
    }
    let _ = writeln!(s);
    for (i, l) in order.iter().enumerate() {
        let _ = write!(s, "{l:<12}");
        for r in runs {
            let _ = write!(s, " {:>8.3}", r.per_label[i].1.map);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "\nmatching time, ms per query against the other {} clips (Table 1):",
        labels.len() - 1
    );
    let _ = write!(s, "{:<12}", "label");
    for r in runs {
        let _ = write!(s, " {:>10}", r.metric.name());
    }
    let _ = writeln!(s);
    for (i, l) in order.iter().enumerate() {
        let _ = write!(s, "{l:<12}");
        for r in runs {
            let _ = write!(s, " {:>10.3}", r.per_label[i].2);
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "{:<12}", "all pairs s");
    for r in runs {
        let _ = write!(s, " {:>10.3}", r.matrix.all_pairs_s());
    }
    let _ = writeln!(s);
    let _ = write!(s, "{:<12}", "prepare s");
    for r in runs {
        let _ = write!(s, " {:>10.3}", r.prepare_s);
    }
    let _ = writeln!(s);
    if let Some(d) = &a.out {
        let _ = writeln!(s, "\nfigures in {}", d.display());
    }
    s
}

fn file_safe(l: &str) -> String {
    l.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn write_figures(
    dir: &Path,
    labels: &[String],
    names: &[String],
    order: &[String],
    runs: &[MetricRun],
    report: &serde_json::Value,
) -> Result<(), Error> {
    let ctx = |p: &Path| p.display().to_string();
    std::fs::create_dir_all(dir).map_err(|e| Error::new(e).context(ctx(dir)))?;
    let grouped = eval::grouped(labels);
    for r in runs {
        let p = dir.join(format!("matrix-{}.png", r.metric.name()));
        let title = format!("{} distances, grouped by label", r.metric.name());
        plot::heatmap(&p, &r.matrix, &grouped, labels, &title)?;
        let p = dir.join(format!("matrix-{}.csv", r.metric.name()));
        let mut csv = String::from("query,label");
        for n in names {
            let _ = write!(csv, ",\"{}\"", n.replace('"', "\"\""));
        }
        csv.push('\n');
        for q in 0..r.matrix.n {
            let _ = write!(csv, "\"{}\",{}", names[q].replace('"', "\"\""), labels[q]);
            for c in 0..r.matrix.n {
                let d = r.matrix.get(q, c);
                if d.is_nan() {
                    csv.push(',');
                } else {
                    let _ = write!(csv, ",{d}");
                }
            }
            csv.push('\n');
        }
        std::fs::write(&p, csv).map_err(|e| Error::new(e).context(ctx(&p)))?;
    }
    let curves: Vec<(String, [f64; 11])> = runs
        .iter()
        .map(|r| (r.metric.name().to_string(), r.all.precision))
        .collect();
    plot::pr_chart(
        &dir.join("pr.png"),
        "precision-recall, all queries",
        &curves,
    )?;
    let mut csv = String::from("metric,label,recall,precision\n");
    for r in runs {
        let rows = std::iter::once(("all", &r.all))
            .chain(r.per_label.iter().map(|(l, s, _)| (l.as_str(), s)));
        for (l, s) in rows {
            for (rc, p) in RECALL_LEVELS.iter().zip(&s.precision) {
                let _ = writeln!(csv, "{},{l},{rc:.1},{p:.6}", r.metric.name());
            }
        }
    }
    let p = dir.join("pr.csv");
    std::fs::write(&p, csv).map_err(|e| Error::new(e).context(ctx(&p)))?;
    for (i, l) in order.iter().enumerate() {
        let curves: Vec<(String, [f64; 11])> = runs
            .iter()
            .map(|r| (r.metric.name().to_string(), r.per_label[i].1.precision))
            .collect();
        plot::pr_chart(
            &dir.join(format!("pr-{}.png", file_safe(l))),
            &format!("precision-recall, {l}"),
            &curves,
        )?;
    }
    let p = dir.join("eval.json");
    std::fs::write(&p, format!("{report}\n")).map_err(|e| Error::new(e).context(ctx(&p)))?;
    Ok(())
}
