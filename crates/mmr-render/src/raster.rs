//! SVG to pixels with resvg (usvg parses, tiny-skia rasterises); text uses the system
//! fonts (loaded once; without any font, text is left out and the rest still drawn).

use crate::error::{RenderError, Result};
use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

fn options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_system_fonts();
        db.set_sans_serif_family("DejaVu Sans");
        usvg::Options {
            fontdb: Arc::new(db),
            ..Default::default()
        }
    })
}

/// Rasterises `svg` at `scale` (1.0: its own pixel size) onto a pixmap.
pub fn pixmap(svg: &str, scale: f32, what: &str) -> Result<tiny_skia::Pixmap> {
    let raster = |message: String| RenderError::Raster {
        what: what.to_string(),
        message,
    };
    let tree = usvg::Tree::from_str(svg, options()).map_err(|e| raster(e.to_string()))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or_else(|| raster("empty image".into()))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
        raster(format!(
            "cannot allocate {}x{} pixels",
            size.width(),
            size.height()
        ))
    })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
}

/// Rasterises `svg` at `scale` and encodes it as PNG.
pub fn png(svg: &str, scale: f32, what: &str) -> Result<Vec<u8>> {
    pixmap(svg, scale, what)?
        .encode_png()
        .map_err(|e| RenderError::Raster {
            what: what.to_string(),
            message: e.to_string(),
        })
}

/// One text element as the rasteriser lays it out.
#[derive(Debug, Clone)]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Its bounding box in image pixels `[x0, y0, x1, y1]`.
    pub bounds: [f32; 4],
}

/// The image size `(width, height)` of `svg` and every text element in it as laid out with
/// the system fonts (what a test needs to see that no label leaves the image).
pub fn text_boxes(svg: &str, what: &str) -> Result<((f32, f32), Vec<TextBox>)> {
    let tree = usvg::Tree::from_str(svg, options()).map_err(|e| RenderError::Raster {
        what: what.to_string(),
        message: e.to_string(),
    })?;
    fn walk(group: &usvg::Group, out: &mut Vec<TextBox>) {
        for node in group.children() {
            match node {
                usvg::Node::Group(g) => walk(g, out),
                usvg::Node::Text(t) => {
                    let b = t.abs_bounding_box();
                    out.push(TextBox {
                        text: t.chunks().iter().map(|c| c.text()).collect(),
                        bounds: [b.left(), b.top(), b.right(), b.bottom()],
                    });
                }
                _ => {}
            }
        }
    }
    let mut boxes = Vec::new();
    walk(tree.root(), &mut boxes);
    let size = tree.size();
    Ok(((size.width(), size.height()), boxes))
}
