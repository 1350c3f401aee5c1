//! `spot --plot` and `eval-spot --plot`: the picture of the decisions is a PNG of the expected
//! size, drawn without changing the events printed.

use crate::fixtures::{bin, demo_data, fresh_dir};

/// The PNG at `path`: its width, height and RGB pixels.
fn decode(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Pixels of colour `c` in RGB bytes.
fn count(rgb: &[u8], c: [u8; 3]) -> usize {
    rgb.chunks_exact(3).filter(|p| *p == c).count()
}

#[test]
fn spot_plot_writes_a_png_and_prints_the_same_events() {
    let dir = fresh_dir("spot-plot");
    let png = dir.join("why.png");
    let spot = |plot: bool| {
        let mut c = bin();
        c.args(["spot", "--json", "--templates"])
            .arg(demo_data("demo.mmpk"))
            .arg(demo_data("recording.csv"));
        if plot {
            c.arg("--plot").arg(&png);
        }
        let out = c.output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{out:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let plain = spot(false);
    assert_eq!(spot(true), plain);
    let (w, h, rgb) = decode(&png);
    // One panel per label of the demo pack, at least one.
    assert_eq!(w, 1400);
    assert!(h > 200, "{h}");
    // The threshold lines (red), curves (the first template's blue) and event dots are drawn.
    assert!(count(&rgb, [214, 39, 40]) > 100);
    assert!(count(&rgb, [31, 119, 180]) > 100);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_spot_plot_draws_one_png_a_recording() {
    let dir = fresh_dir("eval-spot-plot");
    let out = bin()
        .args(["eval-spot", "--templates"])
        .arg(demo_data("demo.mmpk"))
        .arg("--truth")
        .arg(demo_data("truth.csv"))
        .arg("--plot")
        .arg(dir.join("plots"))
        .arg(demo_data("recording.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let (w, _, rgb) = decode(&dir.join("plots").join("recording.csv.png"));
    assert_eq!(w, 1400);
    // The truth points (green dashes).
    assert!(count(&rgb, [44, 160, 44]) > 100);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn spot_plot_to_a_missing_folder_is_an_error() {
    let out = bin()
        .args(["spot", "--templates"])
        .arg(demo_data("demo.mmpk"))
        .args(["--plot", "/nonexistent-dir/x.png"])
        .arg(demo_data("recording.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let e = String::from_utf8(out.stderr).unwrap();
    assert!(e.contains("/nonexistent-dir/x.png"), "{e}");
}
