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

/// The object of element `i`.
fn object_of(i: usize, el: &Elements, surfaces: &Surfaces) -> String {
    surfaces
        .surfaces
        .get(el.surface[i] as usize)
        .and_then(|s| surfaces.objects.get(s.object))
        .map_or_else(|| "?".to_string(), Clone::clone)
}

/// The first input of the elements that no stage can compute with, as the error to give
/// instead of the stage's: an element whose area, centroid or normal is not finite (coordinates
/// too large, or degenerate geometry), or whose emitted power E·A overflows.
pub fn input_cause(el: &Elements, surfaces: &Surfaces) -> Option<Error> {
    let bands = el.bands.max(1);
    (0..el.len()).find_map(|i| {
        let power = (0..bands)
            .map(|b| el.emission.get(i * bands + b).copied().unwrap_or(0.0) * el.area[i])
            .fold(0.0, f64::max);
        let what = if !(el.area[i].is_finite() && el.centroid[i].is_finite() && el.normal[i].is_finite()) {
            format!(
                "its element {i} has area {:e} and centroid {:?}: its geometry is too large or degenerate to \
                 compute with",
                el.area[i],
                el.centroid[i].to_array()
            )
        } else if !power.is_finite() || power > f64::MAX / (el.len() as f64 + 1.0) {
            format!("its element {i} emits {power:e} (emission × area), a power too large to sum without overflow")
        } else {
            return None;
        };
        Some(Error::Object {
            object: object_of(i, el, surfaces),
            message: what,
            hint: "rescale the scene's units (coordinates, transform scale) or lower the material's emission \
                   so that emission × area stays far below 1e300"
                .into(),
        })
    })
}

/// `e` with its element named by object, when it is an [`Error::NonFinite`] that knows only
/// the element; any other error as it is. A non-finite value whose cause is an input (see
/// [`input_cause`]) is reported as that input instead, whatever the stage or method.
pub fn name_element(e: Error, el: &Elements, surfaces: &Surfaces) -> Error {
    if matches!(e, Error::NonFinite { .. }) {
        if let Some(cause) = input_cause(el, surfaces) {
            return cause;
        }
    }
    match e {
        Error::NonFinite {
            stage,
            place,
            value,
            hint,
            element: Some(i),
        } if i < el.len() => {
            let object = object_of(i, el, surfaces);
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
