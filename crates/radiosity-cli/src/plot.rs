//! What the charts share (`converge`'s residuals, `illuminance`'s iso-lux plots): the font the
//! plotters bitmap backend draws text with (DejaVu Sans, built in: no system fonts), and the
//! RGB buffer encoded as PNG; the bands of a false-colour scale (round levels, a colour ramp).

use plotters::coord::Shift;
use plotters::prelude::*;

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

/// Levels from `lo` to `hi`: a round step (1, 2 or 5 × 10^k) giving 5 to 12 bands.
pub(crate) fn levels(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(hi.abs() * 1e-6).max(1e-9);
    let mut step = 10f64.powf((span / 8.0).log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if span / (step * m) <= 10.0 {
            step *= m;
            break;
        }
    }
    // a value on a level, up to rounding (a fixed flux of -5000 computed as -5000.0000001),
    // starts that level's band
    let first = (lo / step + 1e-6).floor() * step;
    let mut out = vec![first];
    while *out.last().unwrap() < hi {
        out.push(first + out.len() as f64 * step);
    }
    if out.len() < 2 {
        out.push(first + step);
    }
    out
}

/// The colour of band k of n (a perceptually ordered ramp, dark blue to yellow).
pub(crate) fn band_colour(k: usize, n: usize) -> RGBColor {
    const RAMP: [(f64, f64, f64); 5] = [
        (0.27, 0.00, 0.33),
        (0.23, 0.32, 0.55),
        (0.13, 0.57, 0.55),
        (0.37, 0.79, 0.38),
        (0.99, 0.91, 0.14),
    ];
    let t = if n > 1 { k as f64 / (n - 1) as f64 } else { 0.5 } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let mix = |a: f64, b: f64| ((a + (b - a) * f) * 255.0).round() as u8;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The legend of a banded scale in `area`: the unit, then one swatch per band with its range,
/// the highest band "≥ its floor" when `open_top` (values above the scale fall in it).
pub(crate) fn legend_bands<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    unit: &str,
    lv: &[f64],
    open_top: bool,
) -> Result<(), String> {
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let style = ("sans-serif", 16).into_font();
    area.draw(&Text::new(unit.to_string(), (20, 40), style.clone()))
        .map_err(fail)?;
    let bands = lv.len() - 1;
    for k in 0..bands {
        let y = 70 + (bands - 1 - k) as i32 * 28;
        area.draw(&Rectangle::new([(20, y), (44, y + 22)], band_colour(k, bands).filled()))
            .map_err(fail)?;
        let label = if open_top && k + 1 == bands {
            format!("≥ {}", show(lv[k]))
        } else {
            format!("{} – {}", show(lv[k]), show(lv[k + 1]))
        };
        area.draw(&Text::new(label, (52, y + 3), style.clone())).map_err(fail)?;
    }
    Ok(())
}

/// A level without needless decimals.
pub(crate) fn show(v: f64) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r == r.trunc() {
        format!("{r:.0}")
    } else {
        format!("{r}")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn levels_are_round_and_cover_the_range() {
        let l = super::levels(212.0, 687.0);
        assert_eq!(
            l,
            vec![200.0, 250.0, 300.0, 350.0, 400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0]
        );
        assert_eq!(super::levels(5.0, 5.0).len(), 2);
    }
}
