//! What the charts share (`converge`'s residuals, `illuminance`'s iso-lux plots): the font the
//! plotters bitmap backend draws text with (DejaVu Sans, built in: no system fonts), and the
//! RGB buffer encoded as PNG.

use plotters::style::FontStyle;

/// Registers DejaVu Sans as plotters' "sans-serif".
pub(crate) fn register_font() -> Result<(), String> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the built-in font could not be loaded".to_string())
}

/// A w × h RGB8 buffer as PNG bytes.
pub(crate) fn png(buf: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(buf, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(png)
}
