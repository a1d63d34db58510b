//! The font the report's plots are labelled with: a TrueType font of the system (or the one
//! `SACNAV_FONT` names), registered once for the plotting crate.

use std::path::PathBuf;
use std::sync::OnceLock;

/// Where Debian, Fedora and Arch install a sans-serif TrueType font, in the order tried.
const FONT_PATHS: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
];

/// The family name the plots ask for.
pub(crate) const PLOT_FONT_FAMILY: &str = "sans-serif";

/// Why no font could be registered.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlotFontError {
    /// No font file was found.
    #[error(
        "no TrueType font for the plots: looked in {tried}; install one (Debian: apt-get install fonts-dejavu-core) or set SACNAV_FONT to a .ttf file"
    )]
    NotFound {
        /// The paths tried, comma-separated.
        tried: String,
    },
    /// The font file could not be read.
    #[error("reading the font {path}: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The file is not a font the plotting crate can use.
    #[error("{0} is not a TrueType or OpenType font")]
    Invalid(PathBuf),
}

/// Finds and registers the plots' font (once per process); returns the file used.
pub fn register_plot_font() -> Result<PathBuf, PlotFontError> {
    static REGISTERED: OnceLock<Result<PathBuf, PlotFontError>> = OnceLock::new();
    REGISTERED.get_or_init(register).clone()
}

fn register() -> Result<PathBuf, PlotFontError> {
    let explicit = std::env::var_os("SACNAV_FONT").map(PathBuf::from);
    let path = match &explicit {
        Some(p) => p.clone(),
        None => FONT_PATHS
            .iter()
            .map(PathBuf::from)
            .find(|p| p.is_file())
            .ok_or_else(|| PlotFontError::NotFound {
                tried: FONT_PATHS.join(", "),
            })?,
    };
    let bytes = std::fs::read(&path).map_err(|e| PlotFontError::Read {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    // The plotting crate keeps fonts for the whole process; this one is read once.
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font(PLOT_FONT_FAMILY, plotters::style::FontStyle::Normal, bytes)
        .map_err(|_| PlotFontError::Invalid(path.clone()))?;
    Ok(path)
}
