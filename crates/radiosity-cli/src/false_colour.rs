//! False-colour images, banded on round levels, with a legend: `render --false-colour` (the
//! luminance, cd/m², or the illuminance, lx, of what each pixel sees) and `thermal --image`
//! (the temperature, K, or the net heat flux, W/m², of the surface each pixel sees).

use crate::plot::{band_colour, legend_bands, levels};
use plotters::prelude::*;
use radiosity::pipeline::{PixelQuantity, Solved};
use radiosity::progress::Progress;
use radiosity::scene::Scene;
use radiosity::Error;
use std::path::Path;

/// What `--false-colour` shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FalseColour {
    /// The luminance of the surface each pixel sees, cd/m².
    Luminance,
    /// The illuminance on the surface each pixel sees, lx.
    Illuminance,
}

/// Writes the false-colour PNG of `scene`'s solved image to `path`.
pub(crate) fn write(
    path: &Path,
    scene: &Scene,
    solved: &Solved,
    which: FalseColour,
    progress: &dyn Progress,
) -> Result<(), Error> {
    let (quantity, unit) = match which {
        FalseColour::Luminance => (PixelQuantity::Luminance, "cd/m²"),
        FalseColour::Illuminance => (PixelQuantity::Illuminance, "lx"),
    };
    let (w, h, values) = radiosity::pipeline::pixel_values(scene, solved, quantity, progress)?;
    write_values(path, w, h, &values, unit, Some(0.0))
}

/// Writes `values` (w × h, row by row from the top; NaN: nothing seen, drawn grey) as a
/// false-colour PNG with a legend in `unit`; the scale starts at `floor` at the least.
pub(crate) fn write_values(
    path: &Path,
    w: u32,
    h: u32,
    values: &[f64],
    unit: &str,
    floor: Option<f64>,
) -> Result<(), Error> {
    let png = draw(w, h, values, unit, floor).map_err(|e| Error::Invalid {
        message: format!("cannot draw the false-colour image: {e}"),
        hint: "this is a defect: please report it with the scene file".into(),
    })?;
    radiosity::io::write_atomic(path, |o| o.write_all(&png))
}

/// The grey of pixels that see nothing.
const BACKGROUND: [u8; 3] = [200, 200, 200];

/// The pixels coloured by band (the scale from the least value, or `floor`, to the 99th
/// percentile, brighter pixels in the top band) beside a legend.
fn draw(w: u32, h: u32, values: &[f64], unit: &str, floor: Option<f64>) -> Result<Vec<u8>, String> {
    crate::plot::register_font()?;
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    if sorted.is_empty() {
        sorted.push(floor.unwrap_or(0.0));
    }
    let lo = sorted[0].max(floor.unwrap_or(f64::NEG_INFINITY));
    let hi = sorted[((sorted.len() as f64 * 0.99) as usize).min(sorted.len() - 1)];
    let lv = levels(lo, hi.max(lo));
    let bands = lv.len() - 1;
    let tol = 1e-6 * (lv[1] - lv[0]);
    let legend_width = 200u32;
    let (bw, bh) = (w + legend_width, h.max(90 + 28 * bands as u32));
    let mut buf = vec![255u8; (bw * bh * 3) as usize];
    for y in 0..h as usize {
        for x in 0..w as usize {
            let v = values[y * w as usize + x];
            let i = 3 * (y * bw as usize + x);
            if !v.is_finite() {
                buf[i..i + 3].copy_from_slice(&BACKGROUND);
                continue;
            }
            // a value on a level up to rounding is in the band it starts (as `levels` takes it)
            let k = lv.partition_point(|&l| l <= v + tol).saturating_sub(1).min(bands - 1);
            let c = band_colour(k, bands);
            buf[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (bw, bh)).into_drawing_area();
        let (_, legend) = root.split_horizontally(w);
        legend_bands(&legend, unit, &lv, true)?;
        root.present().map_err(|e| e.to_string())?;
    }
    crate::plot::png(&buf, bw, bh)
}
