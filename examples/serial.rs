//! A serial feed into the library's serial source, against a pseudo-terminal pair:
//! `cargo run --release --example serial`.
//!
//! A "board" thread plays the bundled recording into one end of the pair at 120 lines a second,
//! the way a sensor board would over a USB-serial cable: it first prints a boot banner and some
//! binary noise (a board that resets when the port is opened), then the CSV header and the
//! frames. `Source::serial` reads the other end by its path (`/dev/pts/N`): the banner and the
//! noise are counted as bad lines and skipped, the frames are matched. The run is stopped with
//! a `StopHandle` one second after the board's last line, and the summary printed.
//!
//! With `-- PORT BAUD` it watches a real port instead, until Ctrl-C.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use morphmatch::spotting::pipeline::{Source, WatchEvent, Watcher};
use serialport::{SerialPort, TTYPort};

fn main() -> ExitCode {
    let demo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/demo");
    let pack = std::fs::read(demo.join("demo.mmpk")).expect("the bundled pack");
    let watch = Watcher::with_defaults(pack)
        .expect("a valid pack")
        .on_event(|e: &WatchEvent| -> std::io::Result<bool> {
            println!(
                "{:>7.3} s  {:<10} distance {:>7.1}",
                e.decided_s, e.label, e.distance
            );
            Ok(true)
        });
    let stop = watch.stop_handle();
    let mut args = std::env::args().skip(1);
    if let Some(port) = args.next() {
        let baud = args.next().and_then(|b| b.parse().ok()).unwrap_or(115_200);
        let _ = ctrlc::set_handler(move || stop.stop());
        return report(watch.run(Source::serial(port, baud, Default::default())));
    }

    let (mut board, held) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = held.name().expect("the pair's device path");
    println!("board on {path}");
    let text = std::fs::read_to_string(demo.join("recording.csv")).expect("the recording");
    let lines: Vec<String> = text.lines().take(721).map(str::to_string).collect();
    let player = std::thread::spawn(move || -> std::io::Result<()> {
        board.write_all(b"\r\nboot v1.2 (sensor board)\r\n\x00\xff\xfe\x13garbage\r\n")?;
        let start = Instant::now();
        for (i, l) in lines.iter().enumerate() {
            let due = start + Duration::from_secs_f64(i as f64 / 120.0);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            board.write_all(l.as_bytes())?;
            board.write_all(b"\r\n")?;
        }
        board.flush()?;
        std::thread::sleep(Duration::from_secs(1));
        stop.stop();
        Ok(())
    });
    let result = watch.run(Source::serial(&path, 115_200, Default::default()));
    player
        .join()
        .expect("the board thread")
        .expect("writing to the pty");
    drop(held);
    report(result)
}

fn report<E: std::fmt::Display>(
    r: Result<
        morphmatch::spotting::pipeline::Summary,
        morphmatch::spotting::pipeline::WatchError<E>,
    >,
) -> ExitCode {
    match r {
        Ok(s) => {
            println!("{s}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("serial: {e}");
            ExitCode::from(2)
        }
    }
}
