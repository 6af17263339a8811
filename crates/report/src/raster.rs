//! An SVG drawn into a PNG by resvg (a pure-Rust rasteriser) with the embedded font: the
//! PNG of a chart is its SVG's picture, thick lines whole.

use std::path::Path;
use std::sync::OnceLock;

use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg::{self, FontdbResolver, ImageHrefResolver, Options, Resolvers};

use crate::{ReportError, font};

/// The style sheet put into every chart's SVG: rectangles (heat-map cells, bars) edge to
/// edge without anti-aliased seams between them, in the PNG and in a browser alike.
const CRISP_CELLS: &str = "<style>rect{shape-rendering:crispEdges}</style>";

/// `svg` with [`CRISP_CELLS`] right after its opening `<svg …>` tag.
pub(crate) fn with_crisp_cells(mut svg: String) -> String {
    if let Some(at) = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
    {
        svg.insert_str(at, CRISP_CELLS);
    }
    svg
}

/// The font resolver over the embedded font only.
fn resolver() -> &'static FontdbResolver {
    static R: OnceLock<FontdbResolver> = OnceLock::new();
    R.get_or_init(|| FontdbResolver::new(font::database))
}

/// The PNG bytes of `svg` at its own size; `file` names the output in errors.
pub(crate) fn png_of_svg(svg: &str, file: &Path) -> Result<Vec<u8>, ReportError> {
    let err = |reason: String| ReportError::Draw {
        file: file.display().to_string(),
        reason,
    };
    let options = Options {
        font_family: font::DEFAULT_FAMILY.to_string(),
        ..Options::default()
    };
    let resolvers = Resolvers {
        image_href: ImageHrefResolver::default(),
        font: resolver(),
    };
    let tree = usvg::Tree::from_str(svg, &options, &resolvers)
        .map_err(|e| err(format!("cannot read the chart's SVG: {e}")))?;
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height())
        .ok_or_else(|| err(format!("cannot make a {size:?} picture")))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, Transform::identity(), &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| err(format!("cannot encode the PNG: {e}")))
}
