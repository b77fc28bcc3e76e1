//! The bundled font: a subset of DejaVu Sans 2.37 (Latin-1, Greek, arrows, maths operators,
//! super- and subscripts), Bitstream Vera licence (`assets/fonts/LICENSE-DejaVu.txt`).
//! Text is laid out with it, PNGs are rasterised with it and `report.html` embeds it, so
//! no system font or network is needed. Made with `pyftsubset DejaVuSans.ttf --unicodes=U+0020-007E,U+00A0-00FF,
//! U+0391-03C9,U+2010-2027,U+2030-205E,U+2070-209F,U+2190-21FF,U+2200-22FF`.

use std::sync::{Once, OnceLock};

/// The font file.
pub const DEJAVU_SANS: &[u8] = include_bytes!("../assets/fonts/DejaVuSans-subset.ttf");

/// The family name figures ask for.
pub const FAMILY: &str = "sans-serif";

static REGISTER: Once = Once::new();

/// Makes [`FAMILY`] mean the bundled font for the raster backend (once per process).
pub fn register() {
    REGISTER.call_once(|| {
        // The bytes are a valid font (a test checks it), so this cannot fail at run time.
        let _ =
            plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS);
    });
}

/// Options for rasterising SVG with resvg: the bundled font, standing for `sans-serif`.
pub fn usvg_options() -> &'static resvg::usvg::Options<'static> {
    static OPTIONS: OnceLock<resvg::usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut o = resvg::usvg::Options::default();
        let db = o.fontdb_mut();
        db.load_font_data(DEJAVU_SANS.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        o.font_family = "DejaVu Sans".into();
        o
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_bundled_font_parses() {
        assert!(plotters::style::register_font(
            "test-family",
            plotters::style::FontStyle::Normal,
            super::DEJAVU_SANS
        )
        .is_ok());
    }
}
