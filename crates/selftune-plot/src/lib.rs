//! Traces and plots of selftune runs, for any plant.
//!
//! - [`write_trace`] (feature `csv`) writes a [`Trace`](selftune_sim::Trace) as CSV to any
//!   [`Write`](std::io::Write): `time,reference,output,input,<plant outputs>,<parameters>,trace_p`.
//! - [`line_chart`] and [`heat_map`] (feature `plot`) draw PNG and SVG figures with plotters,
//!   text rendered from DejaVu Sans embedded in the binary (no fontconfig, no system fonts).
//!   [`standard_plots`] draws a run's output, input and parameter figures.
//!
//! Every figure draws inside its plotting area only (lines are 1 px and clipped to the
//! frame), the axis range of any finite data is computed without overflow (values near
//! `f64::MAX` are shown in units of a power of ten, see [`AxisRange`]), and a non-finite
//! value breaks a curve: it is drawn up to where it ends.
//!
//! # Examples
//!
//! The CSV of a one-second open-loop run of a first-order plant:
//!
//! ```
//! # #[cfg(feature = "csv")] {
//! use selftune_plants::Fopdt;
//! use selftune_sim::Simulation;
//!
//! let plant = Fopdt::new(1.0, 0.2, 0.0, 0.01)?;
//! let result = Simulation::open_loop(plant, 0.5, 0.01)?.duration(1.0).run()?;
//! let mut csv = Vec::new();
//! selftune_plot::write_trace(&mut csv, &result.trace)?;
//! let text = String::from_utf8(csv)?;
//! assert!(text.starts_with("time,reference,output,input,"));
//! assert_eq!(text.lines().count(), 1 + result.trace.len());
//! # }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "csv")]
mod trace_csv;
#[cfg(feature = "csv")]
pub use trace_csv::{trace_header, write_trace, write_trace_file, TraceCsvError};

mod range;
pub use range::{tick_label, AxisRange};

#[cfg(feature = "plot")]
mod chart;
#[cfg(feature = "plot")]
mod error;
#[cfg(feature = "plot")]
mod heat;
#[cfg(feature = "plot")]
mod standard;
#[cfg(feature = "plot")]
pub use chart::{
    line_chart, render_line_chart, Band, ChartLayout, LineChart, Marker, PixelRect, Series, SIZE,
    ZOOM_SIZE,
};
#[cfg(feature = "plot")]
pub use error::PlotError;
#[cfg(feature = "plot")]
pub use heat::{heat_map, HeatMap};
#[cfg(feature = "plot")]
pub use standard::{standard_charts, standard_plots};
