//! The error of drawing a figure.

use std::path::PathBuf;

use plotters::prelude::DrawingAreaErrorKind;

/// Drawing or writing a figure failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A file could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The backend failed without an I/O error (an image encoding error, for example).
    #[error("the plot could not be drawn or encoded")]
    Draw,
    /// The embedded font could not be loaded or used.
    #[error("the plot font failed: {0}")]
    Font(String),
    /// plotters could not lay the figure out.
    #[error("the plot's layout could not be computed")]
    Layout,
    /// The in-memory image buffer does not have `3 · width · height` bytes.
    #[error("the image buffer has {got} bytes, {want} needed")]
    Buffer {
        /// Bytes given.
        got: usize,
        /// Bytes needed.
        want: usize,
    },
}

/// A plotters error as a [`PlotError`] (its own text is a `Debug` dump, never shown).
pub(crate) fn drawing<E: std::error::Error + Send + Sync + 'static>(
    path: Option<&std::path::Path>,
) -> impl Fn(DrawingAreaErrorKind<E>) -> PlotError + '_ {
    move |e| {
        use plotters::prelude::DrawingAreaErrorKind as Area;
        use plotters_backend::DrawingErrorKind as Drawing;
        match e {
            Area::BackendError(Drawing::DrawingError(b)) => {
                match (
                    (&b as &dyn std::any::Any).downcast_ref::<std::io::Error>(),
                    path,
                ) {
                    (Some(io), Some(p)) => PlotError::Write {
                        path: p.to_path_buf(),
                        source: std::io::Error::new(io.kind(), io.to_string()),
                    },
                    _ => PlotError::Draw,
                }
            }
            Area::BackendError(Drawing::FontError(f)) => PlotError::Font(f.to_string()),
            Area::SharingError | Area::LayoutError => PlotError::Layout,
        }
    }
}

/// Registers the embedded DejaVu Sans as `sans-serif` (once).
pub(crate) fn register_font() -> Result<(), PlotError> {
    use std::sync::OnceLock;
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font(
            "the embedded font could not be loaded".into(),
        ))
    }
}

/// Creates `path` before a backend does, so an unwritable path is the OS's sentence.
pub(crate) fn check_writable(path: &std::path::Path) -> Result<(), PlotError> {
    std::fs::File::create(path)
        .map(drop)
        .map_err(|source| PlotError::Write {
            path: path.to_path_buf(),
            source,
        })
}
