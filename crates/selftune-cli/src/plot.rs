//! Plots with plotters: line charts and heat maps, each as PNG and SVG.
//!
//! Text is rendered with ab_glyph from DejaVu Sans embedded in the binary
//! (the `dejavu` crate), so nothing depends on system fonts or fontconfig.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

const SIZE: (u32, u32) = (960, 540);

/// A drawing failure as a sentence (the bitmap backend's own message is a
/// `Debug` dump, so it is not shown; an I/O error of the SVG backend is).
fn plot_error<E: std::error::Error + Send + Sync + 'static>(
    e: DrawingAreaErrorKind<E>,
) -> anyhow::Error {
    use plotters::prelude::DrawingAreaErrorKind as Area;
    use plotters_backend::DrawingErrorKind as Drawing;
    match e {
        Area::BackendError(Drawing::DrawingError(b)) => {
            match (&b as &dyn std::any::Any).downcast_ref::<std::io::Error>() {
                Some(io) => anyhow!("the plot could not be written: {io}"),
                None => anyhow!("the plot could not be drawn or encoded"),
            }
        }
        Area::BackendError(Drawing::FontError(f)) => anyhow!("the plot font failed: {f}"),
        Area::SharingError => anyhow!("the plot's drawing area is in use elsewhere"),
        Area::LayoutError => anyhow!("the plot's layout could not be computed"),
    }
}

/// Opens `path` for writing before a backend does, so an unwritable path is
/// reported as the operating system's sentence.
fn check_writable(path: &Path) -> Result<()> {
    std::fs::File::create(path)
        .map(drop)
        .with_context(|| format!("cannot write {}", path.display()))
}

fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded plot font could not be loaded"))
    }
}

/// One curve of a line chart.
pub struct Series<'a> {
    /// The legend label.
    pub label: String,
    /// x values.
    pub x: &'a [f64],
    /// y values (non-finite values are skipped).
    pub y: &'a [f64],
}

/// A line chart.
pub struct LineChart<'a> {
    /// The title.
    pub title: String,
    /// The x axis label.
    pub x_label: String,
    /// The y axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series<'a>>,
}

const COLORS: [RGBColor; 11] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(0, 0, 0),
    RGBColor(127, 127, 127),
];

fn bounds<'a>(values: impl Iterator<Item = &'a f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        let pad = 1e-3 * (1.0 + lo.abs());
        return Some((lo - pad, hi + pad));
    }
    let pad = 0.05 * (hi - lo);
    Some((lo - pad, hi + pad))
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &LineChart<'_>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = plot_error::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = bounds(chart.series.iter().flat_map(|s| s.x.iter())).unwrap_or((0.0, 1.0));
    let (y0, y1) = bounds(chart.series.iter().flat_map(|s| s.y.iter())).unwrap_or((0.0, 1.0));
    let mut ctx = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for (i, s) in chart.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let points: Vec<(f64, f64)> =
            s.x.iter()
                .zip(s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect();
        ctx.draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(err)?
            .label(s.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    if chart.series.len() > 1 {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`.
pub fn line_chart(stem: &Path, chart: &LineChart<'_>) -> Result<()> {
    register_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    check_writable(&png)?;
    check_writable(&svg)?;
    draw_lines(BitMapBackend::new(&png, SIZE).into_drawing_area(), chart)
        .with_context(|| format!("writing {}", png.display()))?;
    draw_lines(SVGBackend::new(&svg, SIZE).into_drawing_area(), chart)
        .with_context(|| format!("writing {}", svg.display()))?;
    Ok(())
}

/// A heat map of `values[i][j]` over `x[i]` (columns) and `y[j]` (rows).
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
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn cell_edges(v: &[f64]) -> Vec<f64> {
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

fn draw_heat<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, map: &HeatMap<'_>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = plot_error::<DB::ErrorType>;
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(SIZE.0 - 130);
    let xe = cell_edges(map.x);
    let ye = cell_edges(map.y);
    let (lo, hi) = bounds(map.values.iter().flatten()).unwrap_or((0.0, 1.0));
    let mut ctx = ChartBuilder::on(&main)
        .caption(&map.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(80)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(err)?;
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc(map.x_label.as_str())
        .y_desc(map.y_label.as_str())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let mut cells = Vec::new();
    for (i, col) in map.values.iter().enumerate() {
        for (j, &v) in col.iter().enumerate() {
            let c = if v.is_finite() {
                colour((v - lo) / (hi - lo))
            } else {
                RGBColor(200, 200, 200)
            };
            cells.push(Rectangle::new(
                [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                c.filled(),
            ));
        }
    }
    ctx.draw_series(cells).map_err(err)?;
    // colour bar
    let mut bar_ctx = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    bar_ctx
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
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
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg`.
pub fn heat_map(stem: &Path, map: &HeatMap<'_>) -> Result<()> {
    register_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    check_writable(&png)?;
    check_writable(&svg)?;
    draw_heat(BitMapBackend::new(&png, SIZE).into_drawing_area(), map)
        .with_context(|| format!("writing {}", png.display()))?;
    draw_heat(SVGBackend::new(&svg, SIZE).into_drawing_area(), map)
        .with_context(|| format!("writing {}", svg.display()))?;
    Ok(())
}
