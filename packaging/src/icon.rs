//! The icon of an FMU, `model.png` at the root of its archive (FMI 2.0, section 2.3; shown by
//! OMEdit and fmpy's GUI): rendered from `packaging/icons/<model identifier>.svg` by resvg.

use anyhow::{Context, Result};
use resvg::{tiny_skia, usvg};

/// Width and height of `model.png`, in pixels.
pub const SIZE: u32 = 128;

/// `svg` rendered to a PNG of `SIZE` x `SIZE` pixels (scaled to fit, transparent outside).
pub fn render(svg: &str) -> Result<Vec<u8>> {
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default()).context("parsing the SVG")?;
    let mut pixmap = tiny_skia::Pixmap::new(SIZE, SIZE).context("allocating the image")?;
    let size = tree.size();
    let scale = SIZE as f32 / size.width().max(size.height());
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().context("encoding model.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_renders_to_a_png_of_the_icon_size() {
        let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="16" height="16"><rect width="16" height="8" fill="#ff0000"/></svg>"##;
        let png = render(svg).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let pixmap = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), (SIZE, SIZE));
        // top half red, bottom half transparent
        let top = pixmap.pixel(SIZE / 2, SIZE / 4).unwrap();
        let bottom = pixmap.pixel(SIZE / 2, 3 * SIZE / 4).unwrap();
        assert_eq!((top.red(), top.alpha()), (255, 255));
        assert_eq!(bottom.alpha(), 0);
        assert!(render("<svg").is_err());
    }
}
