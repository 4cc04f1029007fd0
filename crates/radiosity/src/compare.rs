//! Image error metrics between a test image and a reference: RMSE and mean relative error per
//! channel and overall, over the pixels a mask keeps. The metrics of
//! docs/validation-mitsuba.md: MRE = mean |a − r| / (|r| + ε) over pixels and channels.

use crate::error::{Error, Result};
use crate::render::Image;
use std::path::Path;

/// Errors of one channel (or of all channels together).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelError {
    /// Root mean square of a − r.
    pub rmse: f64,
    /// Mean of |a − r| / (|r| + ε).
    pub mre: f64,
    /// Mean of a over mean of r (1: the same mean level).
    pub mean_ratio: f64,
}

/// Metrics of an image against a reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Red, green, blue.
    pub channels: [ChannelError; 3],
    pub all: ChannelError,
    /// Pixels compared (kept by the mask).
    pub pixels: usize,
    pub epsilon: f64,
}

/// Compares `a` against the reference `r`; `mask` (same size) keeps pixels whose value is not 0
/// in any channel.
pub fn compare(a: &Image, r: &Image, mask: Option<&Image>, epsilon: f64) -> Result<Metrics> {
    if (a.width, a.height) != (r.width, r.height) {
        return Err(Error::Invalid {
            message: format!(
                "the images differ in size: {}×{} against {}×{}",
                a.width, a.height, r.width, r.height
            ),
            hint: "render both at the same resolution (radiosity render --resolution WxH)".into(),
        });
    }
    if let Some(m) = mask {
        if (m.width, m.height) != (a.width, a.height) {
            return Err(Error::Invalid {
                message: format!(
                    "the mask is {}×{} but the images are {}×{}",
                    m.width, m.height, a.width, a.height
                ),
                hint: "give a mask of the images' size (non-black pixels are compared)".into(),
            });
        }
    }
    for (image, what) in [(a, "the image"), (r, "the reference")] {
        if let Some(pixel) = non_finite_pixel(image) {
            return Err(Error::Invalid {
                message: format!("{what} has {pixel}: its metrics would be NaN"),
                hint: "compare finite images (re-render or re-export the one with NaN or infinite pixels)".into(),
            });
        }
    }
    if !(epsilon >= 0.0 && epsilon.is_finite()) {
        return Err(Error::Invalid {
            message: format!("epsilon {epsilon} is not a non-negative number"),
            hint: "the default is 0.01 (radiance units)".into(),
        });
    }
    let n = a.width as usize * a.height as usize;
    let mut sq = [0.0f64; 3];
    let mut rel = [0.0f64; 3];
    let mut sa = [0.0f64; 3];
    let mut sr = [0.0f64; 3];
    let mut pixels = 0usize;
    for p in 0..n {
        if let Some(m) = mask {
            if m.rgb[p * 3..p * 3 + 3].iter().all(|&v| v == 0.0) {
                continue;
            }
        }
        pixels += 1;
        for c in 0..3 {
            let (x, y) = (a.rgb[p * 3 + c] as f64, r.rgb[p * 3 + c] as f64);
            let d = x - y;
            sq[c] += d * d;
            rel[c] += d.abs() / (y.abs() + epsilon);
            sa[c] += x;
            sr[c] += y;
        }
    }
    if pixels == 0 {
        return Err(Error::Invalid {
            message: "the mask keeps no pixel".into(),
            hint: "non-black mask pixels are compared".into(),
        });
    }
    let k = pixels as f64;
    let ratio = |a: f64, r: f64| if r != 0.0 { a / r } else { f64::NAN };
    let channels = [0, 1, 2].map(|c| ChannelError {
        rmse: (sq[c] / k).sqrt(),
        mre: rel[c] / k,
        mean_ratio: ratio(sa[c], sr[c]),
    });
    let all = ChannelError {
        rmse: (sq.iter().sum::<f64>() / (3.0 * k)).sqrt(),
        mre: rel.iter().sum::<f64>() / (3.0 * k),
        mean_ratio: ratio(sa.iter().sum(), sr.iter().sum()),
    };
    Ok(Metrics {
        channels,
        all,
        pixels,
        epsilon,
    })
}

/// The first pixel with a value that is not finite, described (`pixel (3, 0) (x, y from the top
/// left), green NaN`), or `None`.
pub fn non_finite_pixel(image: &Image) -> Option<String> {
    let k = image.rgb.iter().position(|v| !v.is_finite())?;
    let p = k / 3;
    let w = image.width.max(1) as usize;
    let channel = ["red", "green", "blue"][k % 3];
    Some(format!(
        "a value that is not finite at pixel ({}, {}) (x, y from the top left): {channel} {}",
        p % w,
        p / w,
        image.rgb[k]
    ))
}

/// Reads an image as linear RGB: PFM and EXR as they are, PNG (and other 8/16-bit images)
/// decoded from sRGB. An image with a NaN or infinite value is an error naming its pixel.
pub fn read_image(path: &Path) -> Result<Image> {
    let image = read_any_image(path)?;
    match non_finite_pixel(&image) {
        None => Ok(image),
        Some(pixel) => Err(Error::Io {
            path: path.to_path_buf(),
            message: format!("{pixel}; the error metrics need finite values"),
            source: None,
        }),
    }
}

fn read_any_image(path: &Path) -> Result<Image> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let bad = |m: String| Error::Io {
        path: path.to_path_buf(),
        message: m,
        source: None,
    };
    match ext.as_deref() {
        Some("pfm") => crate::io::read_pfm(path),
        Some("exr") => {
            use exr::prelude::{read_first_rgba_layer_from_file, Vec2};
            let img = read_first_rgba_layer_from_file(
                path,
                |res, _| (res.width(), res.height(), vec![0f32; res.width() * res.height() * 3]),
                |(w, _h, buf): &mut (usize, usize, Vec<f32>), p: Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                    let i = (p.1 * *w + p.0) * 3;
                    buf[i] = r;
                    buf[i + 1] = g;
                    buf[i + 2] = b;
                },
            )
            .map_err(|e| bad(format!("cannot read OpenEXR: {e}")))?;
            let (w, h, rgb) = img.layer_data.channel_data.pixels;
            Ok(crate::render::Image {
                width: w as u32,
                height: h as u32,
                rgb,
            })
        }
        Some("png") => {
            let bytes = std::fs::read(path).map_err(|e| Error::Io {
                path: path.to_path_buf(),
                message: format!("cannot read: {e}"),
                source: Some(e),
            })?;
            let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
                .map_err(|e| bad(format!("cannot read PNG: {e}")))?
                .to_rgb32f();
            let (w, h) = img.dimensions();
            let rgb = img
                .into_raw()
                .into_iter()
                .map(|v| crate::io::model::srgb_decode(v as f64) as f32)
                .collect();
            Ok(Image {
                width: w,
                height: h,
                rgb,
            })
        }
        _ => Err(Error::Invalid {
            message: format!("cannot tell the image format of '{}'", path.display()),
            hint: "compare .pfm, .exr (linear) or .png (sRGB) images".into(),
        }),
    }
}
