//! Frames through a pipe into the library's standard-input source: `cargo run --release --example
//! stdin_pipe`.
//!
//! Run as is, it starts itself again as a child (`--watch`), writes the first 1,200 frames of the
//! bundled recording (10 s) into the child's standard input at five times their rate (600 lines a
//! second, each flushed), and prints the events the child reports on its standard output as they
//! come. With `--watch [PACK]` it is the child: `Source::stdin` reads the frames as lines arrive,
//! never waiting for the end of input, and prints one line per event, so
//! `morphmatch convert clip.bvh | cargo run --example stdin_pipe -- --watch PACK` works too.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use morphmatch::spotting::pipeline::{Source, WatchEvent, Watcher};

fn demo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/demo")
}

/// The child: watch standard input.
fn watch(pack: PathBuf) -> ExitCode {
    let bytes = match std::fs::read(&pack) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("stdin_pipe: {}: {e}", pack.display());
            return ExitCode::from(2);
        }
    };
    let run = Watcher::with_defaults(bytes).map(|w| {
        w.on_event(|e: &WatchEvent| -> std::io::Result<bool> {
            let mut out = std::io::stdout().lock();
            writeln!(
                out,
                "{:.3} {} {:.1} frame {}",
                e.decided_s, e.label, e.distance, e.frame
            )?;
            out.flush()?;
            Ok(true)
        })
        .run(Source::stdin(Default::default()))
    });
    match run {
        Ok(Ok(summary)) => {
            eprintln!("child: {summary}");
            ExitCode::SUCCESS
        }
        Ok(Err(e)) => {
            eprintln!("stdin_pipe: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("stdin_pipe: {e}");
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    if args.next().is_some_and(|a| a == "--watch") {
        return watch(
            args.next()
                .map_or_else(|| demo().join("demo.mmpk"), PathBuf::from),
        );
    }
    let text = match std::fs::read_to_string(demo().join("recording.csv")) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("stdin_pipe: {e}");
            return ExitCode::from(2);
        }
    };
    let exe = std::env::current_exe().expect("the example's own path");
    let mut child = Command::new(exe)
        .arg("--watch")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting the child");
    let mut stdin = child.stdin.take().expect("piped");
    let lines: Vec<String> = text.lines().take(1201).map(str::to_string).collect();
    let writer = std::thread::spawn(move || -> std::io::Result<()> {
        let start = Instant::now();
        for (i, l) in lines.iter().enumerate() {
            let due = start + Duration::from_secs_f64(i as f64 / 600.0);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            writeln!(stdin, "{l}")?;
            stdin.flush()?;
        }
        Ok(()) // dropping stdin ends the child's input
    });
    let mut events = 0;
    for line in BufReader::new(child.stdout.take().expect("piped")).lines() {
        match line {
            Ok(l) => {
                events += 1;
                println!("event: {l}");
            }
            Err(e) => {
                eprintln!("stdin_pipe: {e}");
                break;
            }
        }
    }
    let wrote = writer.join().expect("the writer thread");
    let status = child.wait().expect("waiting for the child");
    println!("{events} events from 1200 frames piped in");
    if wrote.is_err() || !status.success() {
        eprintln!("stdin_pipe: the child failed ({status}) or the pipe broke ({wrote:?})");
        return ExitCode::from(2);
    }
    ExitCode::SUCCESS
}
