//! The picture of a clip's decisions (`spot --plot`, `eval-spot --plot`): one panel per label,
//! time in seconds across, each template's distance over its threshold up (the threshold is the
//! line at 1, an event fires at a local minimum under it), with the events fired, the events the
//! competition removed, the windows the motion gate skipped, the windows a lower bound ruled out
//! and the truth points.
//!
//! A window a bound ruled out has no distance, only a lower bound over the threshold (the
//! abandoning stops as soon as it passes, so the bound itself says little): an evaluation whose
//! every scale was ruled out is drawn as a tick at the top of the panel, one row of ticks per
//! template, and its curve is broken there. Distances above the scale are clipped to its top. Drawn like [`crate::retrieval::plot`]: the
//! bitmap backend, text from font8x8 bitmaps.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use plotters::prelude::*;

use crate::error::Error;
use crate::retrieval::plot::{text, text_width, Area};
use crate::spotting::trace::Trace;

/// The top of the vertical scale: distance / threshold.
const TOP: f64 = 2.0;
const WIDTH: i32 = 1400;
const LEFT: i32 = 150;
const RIGHT: i32 = 20;
const HEAD: i32 = 78;
const PANEL: i32 = 130;
const GAP: i32 = 22;
const FOOT: i32 = 44;

/// Colours of the templates of one label, in order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
const THRESHOLD: RGBColor = RGBColor(214, 39, 40);
const TRUTH: RGBColor = RGBColor(44, 160, 44);
const GATED: RGBColor = RGBColor(228, 228, 228);
const GRID: RGBColor = RGBColor(200, 200, 200);

fn err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |e| Error::new(e).context(path.display().to_string())
}

/// A lighter shade of `c` (for the ticks of bounds).
fn tint(c: RGBColor) -> RGBColor {
    let m = |v: u8| (u16::from(v) + (255 - u16::from(v)) / 2) as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// `v` with three significant digits (thresholds of any scale).
fn short(v: f32) -> String {
    let digits = if v.abs() >= 1.0 {
        (2 - v.abs().log10().floor() as i32).max(0)
    } else {
        3
    };
    format!("{v:.*}", digits as usize)
}

/// A step of 1, 2 or 5 times a power of ten giving about `n` ticks over `span`.
fn tick_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(1e-9);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// Panel geometry and the mapping from (seconds, ratio) to pixels.
struct Frame {
    x0: i32,
    x1: i32,
    top: i32,
    bottom: i32,
    duration: f64,
}

impl Frame {
    fn x(&self, t: f64) -> i32 {
        let f = if self.duration > 0.0 {
            (t / self.duration).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.x0 + (f * f64::from(self.x1 - self.x0)).round() as i32
    }

    fn y(&self, ratio: f64) -> i32 {
        let f = ratio.clamp(0.0, TOP) / TOP;
        self.bottom - (f * f64::from(self.bottom - self.top)).round() as i32
    }
}

/// A dashed line from `a` to `b` (dashes of `on`, gaps of `off` pixels).
fn dashed(
    area: &Area,
    a: (i32, i32),
    b: (i32, i32),
    on: i32,
    off: i32,
    style: ShapeStyle,
) -> Result<(), String> {
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = dx.hypot(dy);
    let mut s = 0.0;
    while s < len {
        let e = (s + f64::from(on)).min(len);
        let p = |u: f64| {
            (
                a.0 + (dx * u / len).round() as i32,
                a.1 + (dy * u / len).round() as i32,
            )
        };
        area.draw(&PathElement::new(vec![p(s), p(e)], style))
            .map_err(|e| e.to_string())?;
        s = e + f64::from(off);
    }
    Ok(())
}

/// A cross in a ring at `(x, y)`: an event the competition removed.
fn removed_mark(area: &Area, x: i32, y: i32, c: RGBColor) -> Result<(), String> {
    area.draw(&Circle::new((x, y), 6, c.stroke_width(2)))
        .map_err(|e| e.to_string())?;
    for (a, b) in [((-4, -4), (4, 4)), ((-4, 4), (4, -4))] {
        area.draw(&PathElement::new(
            vec![(x + a.0, y + a.1), (x + b.0, y + b.1)],
            c.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A filled dot ringed in black at `(x, y)`: an event fired.
fn fired_mark(area: &Area, x: i32, y: i32, c: RGBColor) -> Result<(), String> {
    area.draw(&Circle::new((x, y), 6, c.filled()))
        .map_err(|e| e.to_string())?;
    area.draw(&Circle::new((x, y), 6, BLACK.stroke_width(1)))
        .map_err(|e| e.to_string())
}

/// Draw the decisions of `trace` into a PNG at `path`, with `truth` points (seconds, label) and
/// a `title`.
///
/// # Errors
/// The PNG cannot be written.
pub fn decision_plot(
    path: &Path,
    trace: &Trace,
    truth: &[(f64, String)],
    title: &str,
) -> Result<(), Error> {
    draw(path, trace, truth, title).map_err(err(path))
}

fn draw(path: &Path, trace: &Trace, truth: &[(f64, String)], title: &str) -> Result<(), String> {
    // Labels in the order their first template comes, each with its templates.
    let mut labels: Vec<(&str, Vec<usize>)> = Vec::new();
    for (k, (l, _)) in trace.templates.iter().enumerate() {
        match labels.iter_mut().find(|(m, _)| m == l) {
            Some((_, ks)) => ks.push(k),
            None => labels.push((l, vec![k])),
        }
    }
    let panels = labels.len().max(1) as i32;
    let height = HEAD + panels * (PANEL + GAP) + FOOT;
    let root = BitMapBackend::new(path, (WIDTH as u32, height as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let e = |r: Result<(), Error>| r.map_err(|e| e.to_string());
    e(text(&root, title, 10, 6, 2, &BLACK))?;
    legend(&root, 10, 30)?;
    let duration = trace
        .duration_s
        .max(truth.iter().map(|t| t.0).fold(0.0, f64::max));
    let step = tick_step(duration, 14.0);
    // Events by template, for the marks.
    let mut fired: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
    for ev in &trace.fired {
        fired
            .entry(ev.template)
            .or_default()
            .push((ev.end_s, f64::from(ev.ratio)));
    }
    let mut removed: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
    for (ev, _) in &trace.removed {
        removed
            .entry(ev.template)
            .or_default()
            .push((ev.end_s, f64::from(ev.ratio)));
    }
    for (i, (label, ks)) in labels.iter().enumerate() {
        let top = HEAD + i as i32 * (PANEL + GAP);
        let f = Frame {
            x0: LEFT,
            x1: WIDTH - RIGHT,
            top,
            bottom: top + PANEL,
            duration,
        };
        // The windows the motion gate skipped for every template of the label: shaded.
        let curves: Vec<_> = ks.iter().map(|&k| trace.curve(k)).collect();
        let gated: Vec<BTreeSet<u64>> = curves
            .iter()
            .map(|c| {
                c.iter()
                    .filter(|p| p.gated)
                    .map(|p| p.end_s.to_bits())
                    .collect()
            })
            .collect();
        if let Some(c0) = curves.first() {
            for (j, p) in c0.iter().enumerate() {
                if gated.iter().all(|g| g.contains(&p.end_s.to_bits())) {
                    let prev = if j > 0 { c0[j - 1].end_s } else { p.end_s };
                    let (xa, xb) = (f.x(prev), f.x(p.end_s).max(f.x(prev) + 1));
                    root.draw(&Rectangle::new(
                        [(xa, f.top), (xb, f.bottom)],
                        GATED.filled(),
                    ))
                    .map_err(|e| e.to_string())?;
                }
            }
        }
        // Axes, grid, ticks.
        root.draw(&Rectangle::new(
            [(f.x0, f.top), (f.x1, f.bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?;
        let mut t = 0.0;
        while t <= duration + 1e-9 {
            let x = f.x(t);
            dashed(&root, (x, f.top), (x, f.bottom), 1, 3, GRID.stroke_width(1))?;
            if i + 1 == labels.len() {
                let s = format!("{t}");
                e(text(
                    &root,
                    &s,
                    x - text_width(&s, 1) / 2,
                    f.bottom + 6,
                    1,
                    &BLACK,
                ))?;
            }
            t += step;
        }
        for r in [0.0, 0.5, 1.0, 1.5, 2.0] {
            let y = f.y(r);
            let s = format!("{r:.1}");
            e(text(
                &root,
                &s,
                f.x0 - 6 - text_width(&s, 1),
                y - 4,
                1,
                &BLACK,
            ))?;
        }
        dashed(
            &root,
            (f.x0, f.y(1.0)),
            (f.x1, f.y(1.0)),
            6,
            4,
            THRESHOLD.stroke_width(1),
        )?;
        e(text(&root, label, 8, f.top + 4, 1, &BLACK))?;
        for (n, &k) in ks.iter().enumerate() {
            let c = PALETTE[n % PALETTE.len()];
            let th = trace.templates[k].1;
            let s = format!("#{k} th {}", short(th));
            let y = f.top + 18 + n as i32 * 12;
            root.draw(&Rectangle::new([(8, y), (16, y + 7)], c.filled()))
                .map_err(|e| e.to_string())?;
            e(text(&root, &s, 20, y, 1, &BLACK))?;
        }
        // Truth points of this label (or of a label no template has).
        for (ts, tl) in truth {
            if tl == label || !labels.iter().any(|(l, _)| l == tl) {
                let x = f.x(*ts);
                dashed(
                    &root,
                    (x, f.top),
                    (x, f.bottom),
                    4,
                    3,
                    TRUTH.stroke_width(2),
                )?;
            }
        }
        // Curves: distance over threshold, broken where no window was computed in full.
        for (n, (&k, curve)) in ks.iter().zip(&curves).enumerate() {
            let c = PALETTE[n % PALETTE.len()];
            let th = f64::from(trace.templates[k].1);
            let ratio = |d: f32| {
                if th > 0.0 {
                    f64::from(d) / th
                } else {
                    TOP
                }
            };
            let mut run: Vec<(i32, i32)> = Vec::new();
            for p in curve {
                match p.distance {
                    Some(d) => run.push((f.x(p.end_s), f.y(ratio(d)))),
                    None => {
                        if run.len() > 1 {
                            root.draw(&PathElement::new(run.clone(), c.stroke_width(2)))
                                .map_err(|e| e.to_string())?;
                        }
                        run.clear();
                        if p.lower_bound.is_some() {
                            let (x, y) = (f.x(p.end_s), f.top + 2 + 6 * n as i32);
                            root.draw(&PathElement::new(
                                vec![(x, y), (x, y + 4)],
                                tint(c).stroke_width(1),
                            ))
                            .map_err(|e| e.to_string())?;
                        }
                    }
                }
            }
            if run.len() > 1 {
                root.draw(&PathElement::new(run, c.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
            for &(t, r) in removed.get(&k).into_iter().flatten() {
                removed_mark(&root, f.x(t), f.y(r), c)?;
            }
            for &(t, r) in fired.get(&k).into_iter().flatten() {
                fired_mark(&root, f.x(t), f.y(r), c)?;
            }
        }
    }
    let s = "time, s (an event's mark is at its window's end; distance / threshold up)";
    e(text(
        &root,
        s,
        (WIDTH - text_width(s, 1)) / 2,
        height - 18,
        1,
        &BLACK,
    ))?;
    root.present().map_err(|e| e.to_string())
}

/// The legend, one row from `(x, y)`.
fn legend(area: &Area, x: i32, y: i32) -> Result<(), String> {
    let e = |r: Result<(), Error>| r.map_err(|e| e.to_string());
    let mut x = x;
    let gap = 22;
    let c = PALETTE[0];
    area.draw(&PathElement::new(
        vec![(x, y + 4), (x + 20, y + 4)],
        c.stroke_width(2),
    ))
    .map_err(|e| e.to_string())?;
    let s = "distance/threshold (best scale)";
    e(text(area, s, x + 24, y, 1, &BLACK))?;
    x += 24 + text_width(s, 1) + gap;
    for dx in 0..5 {
        area.draw(&PathElement::new(
            vec![(x + 3 * dx, y + 1), (x + 3 * dx, y + 6)],
            tint(c).stroke_width(1),
        ))
        .map_err(|e| e.to_string())?;
    }
    let s = "ruled out by a bound: distance over the bound, not computed (ticks at the top)";
    e(text(area, s, x + 18, y, 1, &BLACK))?;
    x += 18 + text_width(s, 1) + gap;
    dashed(
        area,
        (x, y + 4),
        (x + 20, y + 4),
        6,
        4,
        THRESHOLD.stroke_width(1),
    )?;
    let s = "threshold";
    e(text(area, s, x + 24, y, 1, &BLACK))?;
    x += 24 + text_width(s, 1) + gap;
    fired_mark(area, x + 6, y + 4, c)?;
    let s = "event fired";
    e(text(area, s, x + 18, y, 1, &BLACK))?;
    let (mut x, y) = (10, y + 20);
    removed_mark(area, x + 6, y + 4, c)?;
    let s = "removed by competition";
    e(text(area, s, x + 18, y, 1, &BLACK))?;
    x += 18 + text_width(s, 1) + gap;
    area.draw(&Rectangle::new(
        [(x, y - 2), (x + 20, y + 10)],
        GATED.filled(),
    ))
    .map_err(|e| e.to_string())?;
    let s = "motion gate skipped";
    e(text(area, s, x + 24, y, 1, &BLACK))?;
    x += 24 + text_width(s, 1) + gap;
    dashed(
        area,
        (x + 10, y - 2),
        (x + 10, y + 10),
        4,
        3,
        TRUTH.stroke_width(2),
    )?;
    let s = "truth point";
    e(text(area, s, x + 24, y, 1, &BLACK))?;
    x += 24 + text_width(s, 1) + gap;
    let s = "a gap in a curve: no window evaluated (refractory after an event, or too early)";
    e(text(area, s, x, y, 1, &BLACK))?;
    Ok(())
}
