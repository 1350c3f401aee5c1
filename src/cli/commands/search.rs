//! `morphmatch search --db MANIFEST_OR_DIR --query FILE`: the k nearest clips of a database to a
//! query clip under EMD, DTW or Uniform Scaling, with lower bounds skipping full computations
//! (see [`crate::retrieval::search`]); and the protocol flags that `search`, `eval` and `classify` share.

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use crate::cli::args::ProtocolArgs;
use crate::cli::args::ReadArgs;
use crate::cli::{EXIT_NOT_FOUND, EXIT_OK};
use crate::error::Error;
use crate::json;
use crate::retrieval::metric::{prepare_all, Matcher, Metric};
use crate::retrieval::search::{self, knn};

/// Arguments of `search`.
#[derive(Debug, Args)]
pub struct SearchArgs {
    /// The database: a manifest (`file,start_frame,end_frame,label`) or a folder of motion files.
    ///
    /// In a folder, every file with an `--ext` extension, whole; its label is the sub-folder
    /// holding it, or its stem for a file directly in the folder.
    #[arg(long, value_name = "MANIFEST_OR_DIR")]
    pub db: PathBuf,

    /// The query motion file (`--start`/`--end` cut a range of it).
    #[arg(long, value_name = "FILE")]
    pub query: PathBuf,

    /// How many neighbours.
    #[arg(short, long, value_name = "K", default_value_t = 10,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub k: u32,

    /// The distance.
    ///
    /// `emd` (the paper's method), `dtw` (banded, LB_Keogh prunes), `us` (Uniform Scaling).
    #[arg(long, value_name = "METRIC", value_enum, default_value_t = Metric::Emd)]
    pub metric: Metric,

    /// Compute every distance (no lower bounds, no abandoning): for checking the pruned answer.
    #[arg(long)]
    pub exhaustive: bool,

    /// Motion file extensions taken from a database folder, comma-separated.
    #[arg(
        long,
        value_name = "EXTS",
        value_delimiter = ',',
        default_value = "bvh,amc"
    )]
    pub ext: Vec<String>,

    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,

    /// How clips are prepared and compared.
    #[command(flatten)]
    pub protocol: ProtocolArgs,

    /// How to read the query (and the database's files, range flags aside).
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Run `search`.
///
/// # Errors
/// Unreadable files, clips of another skeleton, an unavailable metric, or a failure to write.
pub fn run(a: &SearchArgs) -> Result<u8, Error> {
    let opts = a.read.options();
    let db = search::load(&a.db, &opts, &a.ext)?;
    let query = a.read.read(&a.query)?;
    let like = db.first().map_or(&query, |i| &i.clip);
    let mut protocol = a.protocol.paper();
    let shortest = db
        .iter()
        .map(|i| i.clip.frame_count())
        .chain([query.frame_count()])
        .min()
        .unwrap_or(0);
    if let Some(n) = a.protocol.adapt_us_query(&mut protocol, shortest) {
        if a.metric == Metric::Us && !a.json {
            eprintln!(
                "morphmatch: Uniform Scaling's query: {n} frames, the shortest clip's length (128 at most; --us-query sets it)"
            );
        }
    }
    let space = a.protocol.space(a.metric, protocol, like)?;
    let t0 = Instant::now();
    let items = prepare_all(&space, db.iter().map(|i| &i.clip))?;
    let q = space.prepare(&query)?;
    let prepare_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut m = Matcher::new();
    let (hits, stats) = knn(
        &space,
        &mut m,
        &items,
        &q,
        a.k as usize,
        None,
        !a.exhaustive,
    )?;
    let search_s = t1.elapsed().as_secs_f64();
    write_hits(a, &db, &hits, stats, prepare_s, search_s)?;
    Ok(if hits.is_empty() {
        EXIT_NOT_FOUND
    } else {
        EXIT_OK
    })
}

fn write_hits(
    a: &SearchArgs,
    db: &[search::Item],
    hits: &[search::Hit],
    stats: search::SearchStats,
    prepare_s: f64,
    search_s: f64,
) -> Result<(), Error> {
    let mut out = io::BufWriter::new(io::stdout().lock());
    let qname = display(&a.query, a.read.start, a.read.end);
    if a.json {
        let v = serde_json::json!({
            "query": qname,
            "db": a.db.display().to_string(),
            "metric": a.metric.name(),
            "k": a.k,
            "database_size": db.len(),
            "computed": stats.computed,
            "skipped": stats.skipped,
            "prepare_s": json::secs(prepare_s),
            "search_s": json::secs(search_s),
            "hits": hits.iter().enumerate().map(|(r, h)| serde_json::json!({
                "rank": r + 1,
                "name": db[h.index].name,
                "label": db[h.index].label,
                "distance": json::f32(h.distance),
            })).collect::<Vec<_>>(),
        });
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "{qname}: {} nearest of {} by {} ({} computed, {} skipped by a lower bound or abandoned; {:.1} ms)",
            hits.len(),
            db.len(),
            a.metric,
            stats.computed,
            stats.skipped,
            search_s * 1e3
        )?;
        for (r, h) in hits.iter().enumerate() {
            let it = &db[h.index];
            writeln!(
                out,
                "{:>4}  {:>12.3}  {:<12} {}",
                r + 1,
                h.distance,
                it.label,
                it.name
            )?;
        }
    }
    out.flush()?;
    Ok(())
}

fn display(p: &Path, s: Option<usize>, e: Option<usize>) -> String {
    match (s, e) {
        (None, None) => p.display().to_string(),
        _ => format!(
            "{}[{}..{}]",
            p.display(),
            s.unwrap_or(0),
            e.map_or_else(String::new, |e| e.to_string())
        ),
    }
}
