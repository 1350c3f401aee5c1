//! `watch`: stdin end to end (a pack from a manifest over the bundled clips, `convert` output
//! piped in), event lines as JSON, and a bad line in the middle counted and skipped.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::fixtures::{bin, demo, demo_data, pty_pair, temp_dir};

fn tmp(name: &str) -> PathBuf {
    temp_dir("watch").join(name)
}

/// A pack of walks, runs and jumps of the bundled clips.
fn pack(name: &str) -> PathBuf {
    pack_with(name, &[])
}

/// [`pack`], `templates build` given the flags `extra` too.
fn pack_with(name: &str, extra: &[&str]) -> PathBuf {
    let m = tmp(&format!("{name}.csv"));
    crate::fixtures::write_demo_manifest(&m);
    let p = tmp(&format!("{name}.mmpk"));
    let out = bin()
        .args(["templates", "build"])
        .args(extra)
        .arg("--manifest")
        .arg(&m)
        .arg("-o")
        .arg(&p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

/// `convert`'s CSV of a bundled clip, as lines.
fn csv(clip: &str) -> Vec<String> {
    let out = bin().arg("convert").arg(demo(clip)).output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// Run `watch` on `lines` written to its stdin; its stdout and stderr.
fn watch(pack: &Path, lines: &[String]) -> (String, String) {
    let mut child = bin()
        .args(["watch", "--input", "-", "--templates"])
        .arg(pack)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = lines.join("\n") + "\n";
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "exit {:?}: {err}", out.status.code());
    (String::from_utf8(out.stdout).unwrap(), err)
}

#[test]
fn stdin_events_are_json_lines_with_the_fields() {
    let p = pack("events");
    let lines = csv("07_01.bvh");
    let (out, err) = watch(&p, &lines);
    let events: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(!events.is_empty(), "no events; stderr: {err}");
    for e in &events {
        for f in ["label", "distance", "ratio", "scale", "template", "time_s"] {
            assert!(e.get(f).is_some(), "{f} missing in {e}");
        }
        assert_eq!(e["label"], "walk", "{e}");
    }
    let frames = lines.len() - 1;
    assert!(
        err.contains(&format!("{frames} frames, {} events", events.len()))
            && err.contains("0 bad lines")
            && err.contains("latency p50"),
        "{err}"
    );
}

#[test]
fn a_bad_line_in_stdin_is_counted_and_skipped() {
    let p = pack("bad-line");
    let mut lines = csv("07_01.bvh");
    let frames = lines.len() - 1;
    lines.insert(150, "garbage,1,2".to_string());
    let (out, err) = watch(&p, &lines);
    assert!(err.contains("1 bad lines"), "{err}");
    assert!(err.contains(&format!("{frames} frames")), "{err}");
    assert!(out.lines().count() > 0, "the run stopped: {err}");
    assert!(err.contains(":151:"), "the bad line's position: {err}");
}

/// `watch` on a file: the event objects printed.
fn watch_file(pack: &Path, file: &Path, extra: &[&str]) -> Vec<serde_json::Value> {
    let out = bin()
        .args(["watch", "--templates"])
        .arg(pack)
        .arg("--input")
        .arg(file)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `spot --json` on a file.
fn spot_file(pack: &Path, file: &Path) -> Vec<serde_json::Value> {
    spot_file_with(pack, file, &[])
}

/// [`spot_file`] with the flags `extra`.
fn spot_file_with(pack: &Path, file: &Path, extra: &[&str]) -> Vec<serde_json::Value> {
    let out = bin()
        .args(["spot", "--json"])
        .args(extra)
        .arg("--templates")
        .arg(pack)
        .arg(file)
        .output()
        .unwrap();
    assert!(out.status.code() == Some(0) || out.status.code() == Some(1));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The same events: labels, templates, distances and scales equal, times within `dt` seconds.
fn assert_same_events(a: &[serde_json::Value], b: &[serde_json::Value], dt: f64) {
    assert_eq!(a.len(), b.len(), "{a:?}\n{b:?}");
    for (x, y) in a.iter().zip(b) {
        for f in ["label", "template", "distance", "scale", "ratio"] {
            assert_eq!(x[f], y[f], "{f}: {x} vs {y}");
        }
        for f in ["time_s", "window_start_s", "window_end_s"] {
            let (p, q) = (x[f].as_f64().unwrap(), y[f].as_f64().unwrap());
            assert!((p - q).abs() <= dt, "{f}: {x} vs {y}");
        }
    }
}

#[test]
fn watch_a_file_and_spot_it_agree() {
    // At the pack's rate (BVH at 120 Hz, a 120 Hz pack): the same events to the microsecond.
    let p = pack("agree");
    let clip = demo("07_01.bvh");
    let w = watch_file(&p, &clip, &[]);
    assert!(!w.is_empty());
    assert_same_events(&w, &spot_file(&p, &clip), 1e-9);
    // The demo's recording (CSV with a time column): spot takes the rate from the time column's
    // span, so times may differ by a microsecond of rounding; the events are the same.
    let (dp, rec) = (demo_data("demo.mmpk"), demo_data("recording.csv"));
    let w = watch_file(&dp, &rec, &[]);
    assert!(w.len() > 10, "{}", w.len());
    assert_same_events(&w, &spot_file(&dp, &rec), 2e-6);
}

#[test]
fn refined_features_agree_between_watch_and_spot_and_a_bad_fraction_exits_2() {
    let (dp, clip) = (demo_data("demo.mmpk"), demo("02_09.bvh"));
    let refined = spot_file_with(&dp, &clip, &["--refine", "0.25"]);
    assert!(!refined.is_empty());
    assert_same_events(
        &watch_file(&dp, &clip, &["--refine", "0.25"]),
        &refined,
        1e-9,
    );
    // Not the plain features' events (distances differ), and a fraction too small for the
    // matcher's key-point capacity says which flag to change.
    assert_ne!(refined, spot_file(&dp, &clip));
    let out = bin()
        .args(["spot", "--refine", "0.05", "--templates"])
        .arg(&dp)
        .arg(&clip)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("02_09.bvh: capacity exceeded") && err.contains("a larger --refine"),
        "{err}"
    );
    for bad in ["0", "1.5", "nan"] {
        let out = bin()
            .args(["spot", "--refine", bad, "--templates"])
            .arg(&dp)
            .arg(&clip)
            .output()
            .unwrap();
        assert!(String::from_utf8_lossy(&out.stderr).contains("not a fraction in (0, 1]"));
    }
}

#[test]
fn watch_resamples_to_the_pack_rate_as_spot_does() {
    // A pack at 60 Hz (its examples read with --fps 60) against a 120 Hz clip: both resample.
    let p = pack_with("sixty", &["--fps", "60"]);
    // 317 frames at 120 Hz span 316 periods: 158 at 60 Hz, so batch and streaming resampling
    // take the same frames.
    let clip = demo("07_01.bvh");
    let (w, s) = (watch_file(&p, &clip, &[]), spot_file(&p, &clip));
    assert_same_events(&w, &s, 1e-9);
}

/// A child `watch` with piped stdio; its stdout lines and stderr lines arrive on channels.
struct Live {
    child: std::process::Child,
    out: std::sync::mpsc::Receiver<String>,
    err: std::sync::mpsc::Receiver<String>,
}

fn lines_of(r: impl std::io::Read + Send + 'static) -> std::sync::mpsc::Receiver<String> {
    use std::io::BufRead;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in std::io::BufReader::new(r).lines() {
            let Ok(l) = l else { break };
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    rx
}

impl Live {
    fn start(args: &[&std::ffi::OsStr]) -> Live {
        let mut child = bin()
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = lines_of(child.stdout.take().unwrap());
        let err = lines_of(child.stderr.take().unwrap());
        Live { child, out, err }
    }

    /// The next event; a generous guard against a hang, not a timing assertion.
    fn event(&self) -> serde_json::Value {
        let l = self
            .out
            .recv_timeout(std::time::Duration::from_secs(300))
            .expect("an event line");
        serde_json::from_str(&l).unwrap()
    }

    /// Stderr lines until one contains `what`.
    fn wait_stderr(&self, what: &str) -> Vec<String> {
        let mut seen = Vec::new();
        loop {
            let l = self
                .err
                .recv_timeout(std::time::Duration::from_secs(300))
                .unwrap_or_else(|_| panic!("no {what:?} on stderr: {seen:?}"));
            let hit = l.contains(what);
            seen.push(l);
            if hit {
                return seen;
            }
        }
    }
}

#[test]
fn stdin_each_event_arrives_before_the_next_frame_is_written() {
    // A hold of 0.3 s: no event of the clip's last is held past its last frame (it would come
    // only when stdin closes).
    let p = pack_with("slow-stdin", &["--hold", "0.3"]);
    let clip = demo("07_01.bvh");
    // Where the events fall, from the same frames as a file.
    let expected: Vec<u64> = watch_file(&p, &clip, &[])
        .iter()
        .map(|e| e["frame"].as_u64().unwrap())
        .collect();
    assert!(!expected.is_empty());
    let lines = csv("07_01.bvh");
    let live = Live::start(&["watch".as_ref(), "--templates".as_ref(), p.as_os_str()]);
    let mut stdin = live.child.stdin.as_ref().unwrap();
    writeln!(stdin, "{}", lines[0]).unwrap();
    let mut got = Vec::new();
    for (i, l) in lines[1..].iter().enumerate() {
        writeln!(stdin, "{l}").unwrap();
        stdin.flush().unwrap();
        if expected.contains(&(i as u64)) {
            // The event released by frame i comes out while the rest is still unwritten.
            let e = live.event();
            assert_eq!(e["frame"].as_u64(), Some(i as u64), "{e}");
            got.push(e);
        }
    }
    let Live {
        mut child,
        out,
        err,
    } = live;
    drop(child.stdin.take());
    assert!(child.wait().unwrap().success());
    assert!(out.try_recv().is_err(), "an event after the last frame");
    let err: Vec<String> = err.iter().collect();
    assert!(
        err.iter().any(|l| l.contains(&format!(
            "{} frames, {} events, 0 dropped",
            lines.len() - 1,
            got.len()
        ))),
        "{err:?}"
    );
}

#[test]
fn exec_gets_the_event_in_its_environment() {
    use std::os::unix::fs::PermissionsExt;
    let p = pack("exec");
    let dir = tmp("exec-out");
    std::fs::create_dir_all(&dir).unwrap();
    let hook = tmp("hook.sh");
    std::fs::write(
        &hook,
        "#!/bin/sh\nenv | grep '^MORPHMATCH_' | sort > \"$HOOK_DIR/event-$MORPHMATCH_FRAME\"\n",
    )
    .unwrap();
    std::fs::set_permissions(&hook, std::fs::Permissions::from_mode(0o755)).unwrap();
    let clip = demo("07_01.bvh");
    let out = bin()
        .args(["watch", "--templates"])
        .arg(&p)
        .arg("--input")
        .arg(&clip)
        .arg("--exec")
        .arg(&hook)
        .env("HOOK_DIR", &dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let events: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(!events.is_empty());
    for e in &events {
        let f = dir.join(format!("event-{}", e["frame"]));
        let env = std::fs::read_to_string(&f).unwrap_or_else(|_| panic!("no {f:?} for {e}"));
        let var = |k: &str| -> String {
            env.lines()
                .find_map(|l| l.strip_prefix(&format!("MORPHMATCH_{k}=")))
                .unwrap_or_else(|| panic!("{k} missing: {env}"))
                .to_string()
        };
        assert_eq!(var("LABEL"), e["label"].as_str().unwrap());
        assert_eq!(var("TEMPLATE"), e["template"].to_string());
        assert_eq!(var("FRAME"), e["frame"].to_string());
        let num = |k: &str| var(k).parse::<f64>().unwrap();
        assert!((num("DISTANCE") - e["distance"].as_f64().unwrap()).abs() < 1e-3);
        assert!((num("RATIO") - e["ratio"].as_f64().unwrap()).abs() < 1e-6);
        assert!((num("TIME") - e["time_s"].as_f64().unwrap()).abs() < 1e-9);
        assert!((num("WINDOW_START") - e["window_start_s"].as_f64().unwrap()).abs() < 1e-9);
        assert!((num("WINDOW_END") - e["window_end_s"].as_f64().unwrap()).abs() < 1e-9);
        assert!((num("SCALE") - e["scale"].as_f64().unwrap()).abs() < 1e-6);
    }
}

/// The first `n` frames of the demo's recording as CSV text.
fn demo_text(n: usize) -> String {
    let t = std::fs::read_to_string(demo_data("recording.csv")).unwrap();
    t.lines().take(n + 1).collect::<Vec<_>>().join("\n") + "\n"
}

fn demo_watcher(frames: usize, events: usize) -> morphmatch::spotting::pipeline::Watcher {
    let bytes = std::fs::read(demo_data("demo.mmpk")).unwrap();
    let fps = morphmatch::spotting::pipeline::Watcher::with_defaults(bytes.clone())
        .unwrap()
        .fps();
    let m = morphmatch::cli::args::MatchArgs::default();
    let cfg = morphmatch::spotting::pipeline::WatchConfig {
        matcher: morphmatch::cli::args::matcher_config(&m, fps).unwrap(),
        frame_capacity: frames,
        event_capacity: events,
        ..Default::default()
    };
    morphmatch::spotting::pipeline::Watcher::new(bytes, cfg).unwrap()
}

#[test]
fn a_slow_callback_loses_no_event_of_a_file() {
    use morphmatch::spotting::pipeline::{Source, WatchEvent};
    let file = tmp("slow-sink.csv");
    std::fs::write(&file, demo_text(1200)).unwrap();
    let collect = |slow: bool| {
        let mut got: Vec<WatchEvent> = Vec::new();
        let s = demo_watcher(if slow { 2 } else { 256 }, 1)
            .on_event(|e: &WatchEvent| -> Result<bool, std::io::Error> {
                if slow {
                    std::thread::sleep(std::time::Duration::from_millis(30));
                }
                got.push(e.clone());
                Ok(true)
            })
            .run(Source::file(&file, Default::default()))
            .unwrap();
        (got, s)
    };
    let (fast, fs) = collect(false);
    let (slow, ss) = collect(true);
    assert!(fast.len() >= 5, "{}", fast.len());
    assert_eq!(slow, fast);
    assert_eq!((fs.dropped, ss.dropped), (0, 0));
    assert_eq!((fs.frames, ss.frames), (1200, 1200));
}

#[test]
fn a_pipe_written_as_fast_as_possible_loses_nothing() {
    // The bundled recording written into watch's stdin at once: the reader waits for the
    // matcher, so the events are --input FILE's and no frame is dropped.
    let file = demo_data("recording.csv");
    let run = |args: &[&std::ffi::OsStr], stdin: Option<&Path>| {
        let mut child = bin()
            .args(["watch", "--templates"])
            .arg(demo_data("demo.mmpk"))
            .args(args)
            .stdin(match stdin {
                Some(_) => Stdio::piped(),
                None => Stdio::null(),
            })
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let writer = stdin.map(|f| {
            let text = std::fs::read(f).unwrap();
            let mut w = child.stdin.take().unwrap();
            std::thread::spawn(move || w.write_all(&text))
        });
        let out = child.wait_with_output().unwrap();
        if let Some(w) = writer {
            w.join().unwrap().unwrap();
        }
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(out.status.success(), "{err}");
        (String::from_utf8(out.stdout).unwrap(), err)
    };
    let (piped, piped_err) = run(&[], Some(&file));
    let (direct, direct_err) = run(&["--input".as_ref(), file.as_os_str()], None);
    let n = piped.lines().count();
    assert!(n >= 20, "{n} events: {piped_err}");
    assert_eq!(piped, direct);
    for err in [&piped_err, &direct_err] {
        assert!(
            err.contains(&format!(
                "4125 frames, {n} events, 0 dropped frames (policy: lossless)"
            )),
            "{err}"
        );
    }
}

#[test]
fn drop_late_drops_the_oldest_frames_of_a_live_source_and_counts_them() {
    use morphmatch::spotting::pipeline::{Overflow, Source, WatchEvent};
    // All 1,200 frames arrive at once and the callback is slow: the matcher falls behind.
    let text = demo_text(1200);
    let mut events = 0u64;
    let w = demo_watcher(4, 1);
    let w = morphmatch::spotting::pipeline::Watcher::new(
        std::fs::read(demo_data("demo.mmpk")).unwrap(),
        morphmatch::spotting::pipeline::WatchConfig {
            overflow: Overflow::DropLate,
            ..w.config()
        },
    )
    .unwrap();
    let s = w
        .on_event(|_: &WatchEvent| -> Result<bool, std::io::Error> {
            std::thread::sleep(std::time::Duration::from_millis(50));
            events += 1;
            Ok(true)
        })
        .run(Source::reader(
            std::io::Cursor::new(text),
            Default::default(),
        ))
        .unwrap();
    assert_eq!(s.frames, 1200);
    assert!(s.dropped > 0, "{s}");
    assert_eq!(s.matched + s.dropped, s.frames, "{s}");
    assert_eq!(s.events, events);
    assert_eq!(s.policy, Overflow::DropLate);
    assert!(s
        .to_string()
        .contains(&format!("{} dropped frames (policy: drop-late)", s.dropped)));
}

#[test]
fn a_slow_callback_on_a_lossless_reader_loses_no_frame() {
    use morphmatch::spotting::pipeline::{Overflow, Source, WatchEvent};
    // The same slow callback and small channels, the default policy: the reader waits.
    let text = demo_text(1200);
    let s = demo_watcher(4, 1)
        .on_event(|_: &WatchEvent| -> Result<bool, std::io::Error> {
            std::thread::sleep(std::time::Duration::from_millis(20));
            Ok(true)
        })
        .run(Source::reader(
            std::io::Cursor::new(text),
            Default::default(),
        ))
        .unwrap();
    assert_eq!(s.policy, Overflow::Lossless);
    assert_eq!((s.frames, s.matched, s.dropped), (1200, 1200, 0), "{s}");
    assert!(s.events > 0, "{s}");
}

#[test]
fn serial_over_a_pty_with_garbage_a_disconnect_and_a_reconnect() {
    use serialport::SerialPort;
    // The hold this test's timing is written for (below).
    let p = pack_with("serial", &["--hold", "0.3"]);
    let lines = csv("07_01.bvh");
    let link = tmp("ttyFAKE");
    let point = |target: &str| {
        let t = tmp("ttyFAKE.new");
        let _ = std::fs::remove_file(&t);
        std::os::unix::fs::symlink(target, &t).unwrap();
        std::fs::rename(&t, &link).unwrap();
    };
    let (mut board, held) = pty_pair();
    point(&held.name().unwrap());
    let live = Live::start(&[
        "watch".as_ref(),
        "--templates".as_ref(),
        p.as_os_str(),
        "--serial".as_ref(),
        link.as_os_str(),
        "--baud".as_ref(),
        "115200".as_ref(),
    ]);
    // A board that resets when the port opens: noise and a banner before the header.
    board
        .write_all(b"\x00\xff\xfe noise\r\nboot v1.2\r\n")
        .unwrap();
    board
        .write_all(format!("{}\r\n", lines[0]).as_bytes())
        .unwrap();
    let mut bad = 2;
    for (i, l) in lines[1..].iter().enumerate() {
        if i == 20 {
            board.write_all(b"1,2,3\r\n").unwrap(); // the wrong field count
            board.write_all(b"\xfe\xfe\x01\x02\n").unwrap(); // binary noise
            board.write_all(&vec![b'7'; 70_000]).unwrap(); // a line that never ends...
            board.write_all(b"\n").unwrap(); // ...until here
            bad += 3;
        }
        if i == 40 {
            board.write_all(&l.as_bytes()[..l.len() / 2]).unwrap(); // half a line, then a new one
            board.write_all(b"\n").unwrap();
            bad += 1;
        }
        board.write_all(l.as_bytes()).unwrap();
        board.write_all(b"\n").unwrap();
    }
    let first = live.event();
    assert_eq!(first["label"], "walk", "{first}");
    // Unplugged: both ends of the pair go away, the path dangles.
    drop(board);
    drop(held);
    live.wait_stderr("disconnected");
    let (mut board, held) = pty_pair();
    point(&held.name().unwrap());
    live.wait_stderr("reconnected");
    // The board restarts: its header again (skipped), its clock from 0 (the stream goes on).
    // Paced as a board sends (a serial port drops the frames the matcher is late for), and
    // twice: an event is released only by frames after its hold, so the second pass's events
    // are released by the third's frames.
    for _ in 0..2 {
        for l in &lines {
            board.write_all(l.as_bytes()).unwrap();
            board.write_all(b"\n").unwrap();
            std::thread::sleep(std::time::Duration::from_millis(4));
        }
    }
    // The first pass's last event (07_01's second walk, decided at 2.28 s) is held for its
    // competitors for 0.3 s, past the pass's end at 2.64 s: it is released by the second pass's
    // frames, so it may come after the reconnect. Nothing is lost: it comes, then the second
    // pass's own events, their times going on from the first pass's end.
    let mut later = live.event();
    let mut first_pass = vec![first["time_s"].as_f64().unwrap()];
    while later["time_s"].as_f64().unwrap() <= 2.64 {
        first_pass.push(later["time_s"].as_f64().unwrap());
        later = live.event();
    }
    assert!(
        first_pass.windows(2).all(|w| w[0] < w[1]) && first_pass.len() <= 2,
        "first pass events {first_pass:?}, then {later}"
    );
    let status = Command::new("kill")
        .args(["-INT", &live.child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let Live { mut child, err, .. } = live;
    assert!(child.wait().unwrap().success(), "Ctrl-C is a clean stop");
    drop(held);
    let err: Vec<String> = err.iter().collect();
    let summary = err
        .iter()
        .find(|l| l.starts_with("morphmatch: watch:"))
        .unwrap_or_else(|| panic!("no summary: {err:?}"));
    assert!(summary.contains(" 1 reconnects"), "{summary}");
    let n: u64 = summary
        .split(", ")
        .find_map(|f| f.strip_suffix(" bad lines"))
        .unwrap()
        .parse()
        .unwrap();
    assert!(n >= bad, "{n} bad lines, {bad} written: {summary}");
}

#[test]
fn the_demo_scores_a_macro_f1_of_at_least_0_5() {
    let out = bin().arg("--fast").output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{text}");
    assert!(text.contains("morphmatch: watch: 4125 frames"), "{text}");
    let f1: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("macro").and_then(|r| r.rsplit(' ').next()))
        .unwrap()
        .parse()
        .unwrap();
    // The bundled pack's score is in docs/measurements.md, "Spotting" (the demo).
    assert!(f1 >= 0.5, "macro F1 {f1}: {text}");
}

#[test]
fn the_bundled_demo_pack_is_what_templates_build_makes() {
    let out = tmp("regen.mmpk");
    let o = bin()
        .current_dir(demo_data(""))
        .args([
            "templates",
            "build",
            "--truth",
            "train-truth.csv",
            "train.csv",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(demo_data("demo.mmpk")).unwrap(),
        "templates build no longer makes data/demo/demo.mmpk: if the change is meant, run \
         `data/demo/make.sh pack` and update the demo's figures in the README"
    );
}
