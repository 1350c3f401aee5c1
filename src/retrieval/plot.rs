//! PNG figures of `eval`: a distance matrix as a heatmap (the paper's Fig. 4) and
//! precision-recall curves (Fig. 5 and 6).
//!
//! Drawn with plotters' bitmap backend and its PNG encoder only. Text comes from the public-domain
//! 8x8 bitmaps of `font8x8`, drawn pixel by pixel, so no font file and no system library
//! (fontconfig, freetype) is needed: the figures build and render on any machine.

use std::path::Path;

use plotters::prelude::*;

use crate::error::Error;
use crate::retrieval::eval::{Matrix, RECALL_LEVELS};

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn err<E: std::error::Error + Send + Sync + 'static>(path: &Path) -> impl FnOnce(E) -> Error + '_ {
    move |e| Error::new(e).context(path.display().to_string())
}

/// Draw `s` with its top-left corner at `(x, y)`, each font pixel a `scale` x `scale` square.
pub(crate) fn text(
    area: &Area,
    s: &str,
    x: i32,
    y: i32,
    scale: i32,
    color: &RGBColor,
) -> Result<(), Error> {
    for (i, ch) in s.chars().enumerate() {
        let g = font8x8::legacy::BASIC_LEGACY
            .get(ch as usize)
            .copied()
            .unwrap_or([0; 8]);
        let x0 = x + i as i32 * 8 * scale;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    let (px, py) = (x0 + col * scale, y + row as i32 * scale);
                    for dy in 0..scale {
                        for dx in 0..scale {
                            area.draw_pixel((px + dx, py + dy), color)
                                .map_err(|e| Error::new(e.to_string()))?;
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// Pixels `s` spans at `scale`.
pub(crate) fn text_width(s: &str, scale: i32) -> i32 {
    s.chars().count() as i32 * 8 * scale
}

/// A viridis-like colour for `v` in [0, 1] (dark = small distance = similar).
fn viridis(v: f32) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = v * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let mix = |a: u8, b: u8| (f32::from(a) + (f32::from(b) - f32::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The distance matrix `m` as a heatmap, rows and columns in `order` (clips grouped by label),
/// each cell's colour its distance normalised by the matrix's own off-diagonal min and max
/// (dark = similar). The diagonal (left out) is drawn black. Label names mark the groups.
///
/// # Errors
/// The PNG cannot be written.
pub fn heatmap(
    path: &Path,
    m: &Matrix,
    order: &[usize],
    labels: &[String],
    title: &str,
) -> Result<(), Error> {
    let n = order.len().max(1) as i32;
    let cell = (640 / n).clamp(2, 24);
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as i32;
    let left = 16 + longest * 8;
    let top = 40;
    let side = cell * n;
    let (w, h) = ((left + side + 110) as u32, (top + side + 30) as u32);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    text(&root, title, 10, 6, 2, &BLACK)?;
    let (lo, hi) = m.range();
    let span = if hi > lo { hi - lo } else { 1.0 };
    for (r, &q) in order.iter().enumerate() {
        for (c, &k) in order.iter().enumerate() {
            let d = m.get(q, k);
            let color = if d.is_nan() {
                BLACK
            } else {
                viridis((d - lo) / span)
            };
            let (x, y) = (left + c as i32 * cell, top + r as i32 * cell);
            root.draw(&Rectangle::new(
                [(x, y), (x + cell, y + cell)],
                color.filled(),
            ))
            .map_err(err(path))?;
        }
    }
    // Group boundaries and names.
    let mut start = 0usize;
    while start < order.len() {
        let l = &labels[order[start]];
        let end = (start..order.len())
            .find(|&i| &labels[order[i]] != l)
            .unwrap_or(order.len());
        let mid = top + ((start + end) as i32 * cell) / 2 - 4;
        text(&root, l, left - 8 - text_width(l, 1), mid, 1, &BLACK)?;
        if end < order.len() {
            let p = end as i32 * cell;
            root.draw(&PathElement::new(
                vec![(left, top + p), (left + side, top + p)],
                WHITE.stroke_width(1),
            ))
            .map_err(err(path))?;
            root.draw(&PathElement::new(
                vec![(left + p, top), (left + p, top + side)],
                WHITE.stroke_width(1),
            ))
            .map_err(err(path))?;
        }
        start = end;
    }
    // Colour bar: min at the top, max at the bottom.
    let bx = left + side + 16;
    for y in 0..side {
        root.draw(&Rectangle::new(
            [(bx, top + y), (bx + 14, top + y + 1)],
            viridis(y as f32 / side.max(1) as f32).filled(),
        ))
        .map_err(err(path))?;
    }
    text(&root, &format!("{lo:.3}"), bx + 18, top, 1, &BLACK)?;
    text(
        &root,
        &format!("{hi:.3}"),
        bx + 18,
        top + side - 8,
        1,
        &BLACK,
    )?;
    root.present().map_err(err(path))?;
    Ok(())
}

/// The colours of successive curves.
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Precision against recall at [`RECALL_LEVELS`], one curve per `(name, precision)`, axes from 0
/// to 1, with a legend.
///
/// # Errors
/// The PNG cannot be written.
pub fn pr_chart(path: &Path, title: &str, curves: &[(String, [f64; 11])]) -> Result<(), Error> {
    let (w, h) = (640i32, 480i32);
    let (left, top, right, bottom) = (64, 40, w - 24, h - 48);
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    text(&root, title, 10, 6, 2, &BLACK)?;
    let px = |r: f64| left + ((right - left) as f64 * r).round() as i32;
    let py = |p: f64| bottom - ((bottom - top) as f64 * p).round() as i32;
    let grid = RGBColor(225, 225, 225);
    for i in 0..=10 {
        let v = f64::from(i) / 10.0;
        root.draw(&PathElement::new(
            vec![(px(v), top), (px(v), bottom)],
            grid.stroke_width(1),
        ))
        .map_err(err(path))?;
        root.draw(&PathElement::new(
            vec![(left, py(v)), (right, py(v))],
            grid.stroke_width(1),
        ))
        .map_err(err(path))?;
        let s = format!("{v:.1}");
        text(
            &root,
            &s,
            px(v) - text_width(&s, 1) / 2,
            bottom + 6,
            1,
            &BLACK,
        )?;
        text(
            &root,
            &s,
            left - 6 - text_width(&s, 1),
            py(v) - 4,
            1,
            &BLACK,
        )?;
    }
    root.draw(&Rectangle::new(
        [(left, top), (right, bottom)],
        BLACK.stroke_width(1),
    ))
    .map_err(err(path))?;
    text(
        &root,
        "recall",
        (left + right) / 2 - text_width("recall", 1) / 2,
        bottom + 22,
        1,
        &BLACK,
    )?;
    text(&root, "precision", left, top - 14, 1, &BLACK)?;
    for (i, (name, p)) in curves.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<(i32, i32)> = RECALL_LEVELS
            .iter()
            .zip(p)
            .map(|(&r, &p)| (px(r), py(p)))
            .collect();
        root.draw(&PathElement::new(pts.clone(), color.stroke_width(2)))
            .map_err(err(path))?;
        for &pt in &pts {
            root.draw(&Circle::new(pt, 3, color.filled()))
                .map_err(err(path))?;
        }
        let ly = bottom - 16 - (curves.len() - 1 - i) as i32 * 14;
        let lx = right - 12 - text_width(name, 1) - 24;
        root.draw(&PathElement::new(
            vec![(lx, ly + 4), (lx + 18, ly + 4)],
            color.stroke_width(3),
        ))
        .map_err(err(path))?;
        text(&root, name, lx + 24, ly, 1, &BLACK)?;
    }
    root.present().map_err(err(path))?;
    Ok(())
}
