//! The one font every plot uses, bundled so text renders without system fonts.

use std::sync::OnceLock;

use crate::{Error, Result};

/// The font family name plots ask for.
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans (assets/fonts, licence beside it).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font with plotters once per process.
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, plotters::style::FontStyle::Normal, FONT_BYTES)
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "--plot",
            "the bundled font assets/fonts/DejaVuSans.ttf is not a valid TrueType font",
        ))
    }
}
