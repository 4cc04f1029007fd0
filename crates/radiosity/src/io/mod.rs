//! Files in and out: images (PNG, EXR and PFM written here, PFM read back), polygon meshes read
//! for view factors ([`mesh`]), models imported as named meshes with materials ([`model`]),
//! baked meshes and element tables ([`export`]), view-factor matrices ([`matrix`]) and Mitsuba
//! scenes ([`mitsuba`]). [`inputs`] refuses an output that is one of the inputs. Every file is written to a temporary name in the target directory and
//! renamed into place, so an interrupted or failed run never leaves a half-written file where a
//! good one was.

pub mod csv;
pub mod export;
pub mod grids;
pub mod inputs;
pub mod matrix;
pub mod mesh;
pub mod mitsuba;
pub mod model;
pub mod temporary;
pub mod thermal;
pub mod view3d;

use crate::error::{Error, Result};
use crate::render::Image;
use crate::scene::ToneMapping;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Image file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit sRGB PNG, after exposure and tone mapping.
    Png,
    /// Linear 32-bit float RGB OpenEXR (radiance, no tone mapping).
    Exr,
    /// Linear 32-bit float RGB Portable Float Map (radiance, no tone mapping).
    Pfm,
}

impl ImageFormat {
    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            Some("pfm") => Ok(ImageFormat::Pfm),
            other => Err(Error::Invalid {
                message: format!(
                    "cannot tell the image format of '{}' (extension {})",
                    path.display(),
                    other.map_or("missing".to_string(), |e| format!("'.{e}'"))
                ),
                hint: "name the output .png (tone-mapped sRGB), .exr or .pfm (linear radiance)".into(),
            }),
        }
    }
}

/// Writes `bytes` produced by `write` to `path` atomically (temporary file, then rename). The
/// temporary file is named and registered as [`temporary`] describes; after
/// [`temporary::abandon_writes`] every write fails with [`Error::Cancelled`].
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let io_err = |e: std::io::Error, what: &str| Error::Io {
        path: path.to_path_buf(),
        message: format!("{what}: {e}"),
        source: Some(e),
    };
    let mut tmp = temporary::create(&dir)
        .ok_or(Error::Cancelled)?
        .map_err(|e| io_err(e, "cannot create a file in that directory"))?;
    {
        let mut buf = std::io::BufWriter::new(tmp.file());
        write(&mut buf).map_err(|e| io_err(e, "cannot write"))?;
        buf.flush().map_err(|e| io_err(e, "cannot write"))?;
    }
    // temporary files are created private (0600); a finished output is an ordinary file
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = tmp.file().set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    temporary::test_pause();
    tmp.persist(path)
        .map_err(|e| io_err(e.error, "cannot move the finished file into place"))?;
    Ok(())
}

/// Writes an image in the format of the path's extension.
pub fn write_image(path: &Path, image: &Image, exposure: f64, tone: ToneMapping) -> Result<()> {
    match ImageFormat::from_path(path)? {
        ImageFormat::Png => write_atomic(path, |w| write_png(w, image, exposure, tone)),
        ImageFormat::Pfm => write_atomic(path, |w| write_pfm(w, image)),
        ImageFormat::Exr => {
            let bytes = exr_bytes(image)?;
            write_atomic(path, |w| w.write_all(&bytes))
        }
    }
}

/// Encodes an image as an 8-bit sRGB PNG after exposure (stops) and tone mapping.
pub fn write_png(w: &mut dyn Write, image: &Image, exposure: f64, tone: ToneMapping) -> std::io::Result<()> {
    use image::ImageEncoder;
    let pixels = image.to_srgb8(exposure, tone);
    image::codecs::png::PngEncoder::new(w)
        .write_image(&pixels, image.width, image.height, image::ExtendedColorType::Rgb8)
        .map_err(std::io::Error::other)
}

/// Portable Float Map: "PF", size, negative scale for little-endian, rows bottom to top.
fn write_pfm(w: &mut dyn Write, image: &Image) -> std::io::Result<()> {
    write!(w, "PF\n{} {}\n-1.0\n", image.width, image.height)?;
    let row = image.width as usize * 3;
    for y in (0..image.height as usize).rev() {
        for v in &image.rgb[y * row..(y + 1) * row] {
            w.write_all(&v.to_le_bytes())?;
        }
    }
    Ok(())
}

fn exr_bytes(image: &Image) -> Result<Vec<u8>> {
    use exr::prelude::*;
    let (w, h) = (image.width as usize, image.height as usize);
    let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let i = (p.1 * w + p.0) * 3;
        (image.rgb[i], image.rgb[i + 1], image.rgb[i + 2])
    });
    let img = exr::image::Image::from_channels((w, h), channels);
    let mut out = std::io::Cursor::new(Vec::new());
    img.write()
        .to_buffered(&mut out)
        .map_err(|e| crate::error::Error::Invalid {
            message: format!("cannot encode OpenEXR: {e}"),
            hint: "write .pfm instead".into(),
        })?;
    Ok(out.into_inner())
}

/// Reads a PFM written by [`write_image`] (or any 3-channel PFM) back into an image.
pub fn read_pfm(path: &Path) -> Result<Image> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
        source: Some(e),
    })?;
    let bad = |m: &str| Error::Io {
        path: path.to_path_buf(),
        message: format!("not a colour PFM file: {m}"),
        source: None,
    };
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 && pos < bytes.len() {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).to_string());
    }
    pos += 1;
    if fields.len() < 4 || fields[0] != "PF" {
        return Err(bad("header"));
    }
    let w: u32 = fields[1].parse().map_err(|_| bad("width"))?;
    let h: u32 = fields[2].parse().map_err(|_| bad("height"))?;
    let scale: f32 = fields[3].parse().map_err(|_| bad("scale"))?;
    let n = w as usize * h as usize * 3;
    if bytes.len() < pos + n * 4 {
        return Err(bad("truncated"));
    }
    let mut rgb = vec![0f32; n];
    let row = w as usize * 3;
    for y in 0..h as usize {
        for k in 0..row {
            let o = pos + (y * row + k) * 4;
            let b = [bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]];
            let v = if scale < 0.0 {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            };
            rgb[(h as usize - 1 - y) * row + k] = v;
        }
    }
    Ok(Image {
        width: w,
        height: h,
        rgb,
    })
}
