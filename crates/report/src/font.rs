//! The embedded font: registered once, before anything is drawn, for plotters (which lays
//! out the text of an SVG) and for the rasteriser (which draws that SVG into a PNG).

use std::sync::{Arc, OnceLock};

use plotters::style::{FontStyle, register_font};
use resvg::usvg::fontdb;

use crate::ReportError;

/// The family name the charts use.
pub(crate) const FAMILY: &str = "sans-serif";

/// The family name of the embedded font itself.
const DEJAVU: &str = "DejaVu Sans";

/// Registers DejaVu Sans as `sans-serif` (idempotent, thread-safe).
pub(crate) fn ensure() -> Result<(), ReportError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok { Ok(()) } else { Err(ReportError::Font) }
}

/// A font database holding only the embedded DejaVu Sans (regular and bold), with every
/// generic family (`sans-serif`, `serif`, …) mapped to it: no system font is read.
pub(crate) fn database() -> Arc<fontdb::Database> {
    static DB: OnceLock<Arc<fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.load_font_data(dejavu::sans::bold().to_vec());
        db.set_sans_serif_family(DEJAVU);
        db.set_serif_family(DEJAVU);
        db.set_monospace_family(DEJAVU);
        db.set_cursive_family(DEJAVU);
        db.set_fantasy_family(DEJAVU);
        Arc::new(db)
    })
    .clone()
}

/// The name the rasteriser falls back to for text without a family.
pub(crate) const DEFAULT_FAMILY: &str = DEJAVU;
