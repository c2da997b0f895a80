//! Heat maps of a sweep.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::chart::SIZE;
use crate::error::{check_writable, drawing, register_font, PlotError};
use crate::range::AxisRange;

/// A heat map of `values[i][j]` over `x[i]` (columns) and `y[j]` (rows).
#[derive(Debug, Clone)]
pub struct HeatMap<'a> {
    /// The title.
    pub title: String,
    /// The x axis label.
    pub x_label: String,
    /// The y axis label.
    pub y_label: String,
    /// The x grid.
    pub x: &'a [f64],
    /// The y grid.
    pub y: &'a [f64],
    /// `values[i][j]` at `(x[i], y[j])`; non-finite cells are grey.
    pub values: Vec<Vec<f64>>,
}

/// A blue → yellow colour scale (viridis-like) for `t ∈ [0, 1]`.
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The cell edges of a grid, in display units of `r`.
fn cell_edges(v: &[f64], r: &AxisRange) -> Vec<f64> {
    let v: Vec<f64> = v.iter().map(|x| r.to_display(*x)).collect();
    if v.len() == 1 {
        let d = 0.5 * v[0].abs().max(1e-3) * 0.1;
        return vec![v[0] - d, v[0] + d];
    }
    let mut e = Vec::with_capacity(v.len() + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for w in v.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    let n = v.len();
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

fn draw_heat<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    map: &HeatMap<'_>,
    path: &Path,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let err = drawing::<DB::ErrorType>(Some(path));
    root.fill(&WHITE).map_err(&err)?;
    let (main, bar) = root.split_horizontally(SIZE.0 - 130);
    let xr = AxisRange::of(map.x.iter().copied()).unwrap_or(AxisRange::spanning(0.0, 1.0));
    let yr = AxisRange::of(map.y.iter().copied()).unwrap_or(AxisRange::spanning(0.0, 1.0));
    let xe = cell_edges(map.x, &xr);
    let ye = cell_edges(map.y, &yr);
    let vr = AxisRange::of(map.values.iter().flatten().copied())
        .unwrap_or(AxisRange::spanning(0.0, 1.0));
    let (lo, hi) = (vr.lo, vr.hi);
    let mut ctx = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(80)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(&err)?;
    let fx = |v: &f64| tick(*v, &xe);
    let fy = |v: &f64| tick(*v, &ye);
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc(format!("{}{}", map.x_label, xr.label_suffix()))
        .y_desc(format!("{}{}", map.y_label, yr.label_suffix()))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(&err)?;
    let mut cells = Vec::new();
    for (i, col) in map.values.iter().enumerate() {
        for (j, &v) in col.iter().enumerate() {
            let c = if v.is_finite() {
                colour((vr.to_display(v) - lo) / (hi - lo))
            } else {
                RGBColor(200, 200, 200)
            };
            cells.push(Rectangle::new(
                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                c.filled(),
            ));
        }
    }
    ctx.draw_series(cells).map_err(&err)?;
    draw_colour_bar(&bar, &vr, path)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// The colour bar beside the map: 64 bands from `vr.lo` to `vr.hi`.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    vr: &AxisRange,
    path: &Path,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let err = drawing::<DB::ErrorType>(Some(path));
    let (lo, hi) = (vr.lo, vr.hi);
    let mut bar_ctx = ChartBuilder::on(bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(10)
        .y_label_area_size(70)
        .caption(vr.label_suffix().trim(), ("sans-serif", 12))
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(&err)?;
    let fv = |v: &f64| vr.tick(*v);
    bar_ctx
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&fv)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(&err)?;
    let steps = 64;
    bar_ctx
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour(k as f64 / (steps - 1) as f64).filled(),
            )
        }))
        .map_err(&err)?;
    Ok(())
}

fn tick(v: f64, edges: &[f64]) -> String {
    crate::range::tick_label(v, edges[edges.len() - 1] - edges[0])
}

/// Writes `stem.png` and `stem.svg`.
///
/// # Errors
///
/// [`PlotError::Write`] naming the file that cannot be written; [`PlotError::Font`],
/// [`PlotError::Draw`] or [`PlotError::Layout`] if drawing fails.
///
/// # Panics
///
/// If `x` or `y` is empty.
pub fn heat_map(stem: &Path, map: &HeatMap<'_>) -> Result<(), PlotError> {
    register_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    check_writable(&png)?;
    check_writable(&svg)?;
    draw_heat(
        BitMapBackend::new(&png, SIZE).into_drawing_area(),
        map,
        &png,
    )?;
    draw_heat(SVGBackend::new(&svg, SIZE).into_drawing_area(), map, &svg)?;
    Ok(())
}
