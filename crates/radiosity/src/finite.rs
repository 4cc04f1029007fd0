//! Guards between stages: a value that is not a finite number (a NaN or an infinity) is caught
//! where it first appears, reported with the stage and the object it belongs to, and ends the
//! run before any image or table of it is written. Finite inputs keep every value finite; what
//! gets past that is either an input too large to compute with or a defect, and the hint says
//! both.

use crate::error::{Error, Result};
use crate::mesh::Elements;
use crate::modeling::Surfaces;
use crate::render::Image;

/// The hint of every [`Error::NonFinite`].
pub const HINT: &str = "the scene's numbers may be too large to compute with (emission, scale or \
coordinates near 1e300); otherwise this is a defect: please report it with the scene file. \
Another solver.method may get past it meanwhile";

/// The error for `value` at `place`, made in `stage`.
pub fn error(stage: &str, place: String, value: f64, element: Option<usize>) -> Error {
    Error::NonFinite {
        stage: stage.into(),
        place,
        value,
        hint: HINT.into(),
        element,
    }
}

/// The first value of `values` (`bands` per element) that is not finite, as an error naming
/// the element's object.
pub fn check_solution(stage: &str, values: &[f64], el: &Elements, surfaces: &Surfaces) -> Result<()> {
    let bands = el.bands.max(1);
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => {
            let e = error(
                stage,
                format!("the radiosity in band {}", k % bands),
                values[k],
                Some(k / bands),
            );
            Err(name_element(e, el, surfaces))
        }
    }
}

/// The first pixel of `image` that is not finite, as an error naming the pixel.
pub fn check_image(stage: &str, image: &Image) -> Result<()> {
    match image.rgb.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => {
            let p = k / 3;
            let (x, y) = (p % image.width as usize, p / image.width as usize);
            Err(error(stage, format!("pixel ({x}, {y})"), image.rgb[k] as f64, None))
        }
    }
}

/// `e` with its element named by object, when it is an [`Error::NonFinite`] that knows only
/// the element; any other error as it is.
pub fn name_element(e: Error, el: &Elements, surfaces: &Surfaces) -> Error {
    match e {
        Error::NonFinite {
            stage,
            place,
            value,
            hint,
            element: Some(i),
        } if i < el.len() => {
            let object = surfaces
                .surfaces
                .get(el.surface[i] as usize)
                .and_then(|s| surfaces.objects.get(s.object))
                .map_or_else(|| "?".to_string(), Clone::clone);
            Error::NonFinite {
                stage,
                place: format!("{place} of object '{object}' (element {i})"),
                value,
                hint,
                element: Some(i),
            }
        }
        e => e,
    }
}
