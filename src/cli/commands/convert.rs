//! `morphmatch convert FILE [--to csv] [-o OUT]`: a clip's frames as delimited text with a
//! `joint.channel` header and a `time` column in seconds, which the CSV reader reads back
//! exactly: values are printed in the shortest form that parses back to the same `f32` (Rust's
//! `Display`), so any clip can feed a pipe (`morphmatch convert walk.bvh | ... --input -`).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use morphmatch_core::motion::JointKind;

use crate::cli::args::ReadArgs;
use crate::cli::EXIT_OK;
use crate::error::Error;
use crate::motion::Clip;

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// Comma-separated text with a `joint.channel` header.
    Csv,
    /// Tab-separated text with a `joint.channel` header.
    Tsv,
}

/// Arguments of `convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// A motion file (`-` reads standard input).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,

    /// Output format.
    #[arg(long, value_name = "FORMAT", value_enum, default_value_t = Target::Csv)]
    pub to: Target,

    /// Output file; standard output by default.
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,

    /// How to read the file.
    #[command(flatten)]
    pub read: ReadArgs,
}

/// Write `clip` as delimited text: `time`, then per joint three columns (`rx ry rz` for angles,
/// `x y z` for positions), then per translation track `tx ty tz`.
///
/// # Errors
/// A joint name holding the delimiter or a line end, or a write failure.
pub fn write_clip(clip: &Clip, delim: char, out: &mut dyn Write) -> Result<(), Error> {
    let bad = |n: &str| n.contains(delim) || n.contains(['\n', '\r']) || n.is_empty();
    let mut header = vec!["time".to_string()];
    for (n, k) in clip.joint_names().iter().zip(clip.kinds()) {
        if bad(n) {
            return Err(Error::new(format!(
                "joint name {n:?} cannot be a column name"
            )));
        }
        let ch = if *k == JointKind::Angle {
            ["rx", "ry", "rz"]
        } else {
            ["x", "y", "z"]
        };
        header.extend(ch.iter().map(|c| format!("{n}.{c}")));
    }
    for t in clip.translations() {
        if bad(&t.joint) {
            return Err(Error::new(format!(
                "joint name {:?} cannot be a column name",
                t.joint
            )));
        }
        header.extend(
            ["tx", "ty", "tz"]
                .iter()
                .map(|c| format!("{}.{c}", t.joint)),
        );
    }
    let d = delim.to_string();
    writeln!(out, "{}", header.join(&d))?;
    let mut line = String::new();
    use std::fmt::Write as _;
    for i in 0..clip.frame_count() {
        line.clear();
        let _ = write!(line, "{}", clip.time(i));
        for s in clip
            .all_series()
            .iter()
            .map(|s| &s[i])
            .chain(clip.translations().iter().map(|t| &t.series[i]))
        {
            for v in s {
                let _ = write!(line, "{delim}{v}");
            }
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    out.flush()?;
    Ok(())
}

/// Run `convert`.
///
/// # Errors
/// A bad file or a write failure.
pub fn run(a: &ConvertArgs) -> Result<u8, Error> {
    let clip = a.read.read(&a.file)?;
    let delim = match a.to {
        Target::Csv => ',',
        Target::Tsv => '\t',
    };
    match &a.output {
        Some(p) => {
            let f = File::create(p).map_err(|e| Error::new(e).context(p.display().to_string()))?;
            write_clip(&clip, delim, &mut BufWriter::new(f))?;
        }
        None => {
            let stdout = io::stdout();
            write_clip(&clip, delim, &mut BufWriter::new(stdout.lock()))?;
        }
    }
    Ok(EXIT_OK)
}
