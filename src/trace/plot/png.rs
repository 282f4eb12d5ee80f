//! trace/plot/png: a `Figure` as PNG bytes, by rasterising its SVG with resvg.
//!
//! Text uses Ubuntu Light from the `epaint_default_fonts` crate (Ubuntu Font Licence 1.0), the
//! only font in the font database, so the picture does not depend on the machine's fonts and
//! no system font library is needed.

use super::{to_svg, Figure, PlotError};
use resvg::{tiny_skia, usvg};

/// The PNG of a figure, `scale` times its size in px (1 gives `width` × `height`).
pub fn to_png(fig: &Figure, scale: f32) -> Result<Vec<u8>, PlotError> {
    let svg = to_svg(fig);
    let mut opt = usvg::Options::default();
    let family = {
        let db = opt.fontdb_mut();
        db.load_font_data(epaint_default_fonts::UBUNTU_LIGHT.to_vec());
        let family = db.faces().next().and_then(|f| f.families.first()).map(|(n, _)| n.clone());
        let family = family.ok_or_else(|| PlotError::Render("the bundled font did not load".into()))?;
        db.set_sans_serif_family(family.clone());
        family
    };
    opt.font_family = family;
    let tree = usvg::Tree::from_str(&svg, &opt).map_err(|e| PlotError::Render(e.to_string()))?;
    let size = tree.size().to_int_size().scale_by(scale).ok_or_else(|| PlotError::Render("bad scale".into()))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| PlotError::Render(format!("cannot allocate {}×{} px", size.width(), size.height())))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PlotError::Render(e.to_string()))
}
