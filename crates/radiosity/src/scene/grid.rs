//! A validated calculation grid (`[[grids]]`): where the illuminance is reported, and where in
//! the scene file it was written (for the faults found once the geometry is built: a work
//! plane outside the scene).

use crate::error::SceneError;
use glam::DVec3;

/// What a grid lies on.
#[derive(Debug, Clone, PartialEq)]
pub enum GridKind {
    /// A horizontal rectangle at `height` (y), from `min` to `max` in (x, z).
    WorkPlane { height: f64, min: [f64; 2], max: [f64; 2] },
    /// The front surfaces of objects (indices into the scene's objects: the named object, or
    /// the parts of a named mesh).
    Surface { objects: Vec<usize> },
}

/// A calculation grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub name: String,
    pub kind: GridKind,
    /// Distance between points in scene units; `None`: EN 12464-1's default.
    pub spacing: Option<f64>,
    /// The unit horizontal direction the vertical illuminance faces.
    pub facing: DVec3,
    /// The grid's place in the scene file (its `extent`, or its table), with an empty message:
    /// a fault found later is reported there ([`Grid::error`]).
    pub place: Option<Box<SceneError>>,
    /// The place of a work plane's `height`, likewise.
    pub height_place: Option<Box<SceneError>>,
}

impl Grid {
    /// An error at the grid's place in its scene file (without one: at its name); at its
    /// `height` when `height` is true and the file gives one.
    pub fn error(&self, height: bool, message: String, hint: String) -> crate::error::Error {
        let place = if height && self.height_place.is_some() {
            &self.height_place
        } else {
            &self.place
        };
        match place {
            Some(p) => SceneError {
                message,
                hint: Some(hint),
                ..(**p).clone()
            }
            .into(),
            None => crate::error::Error::Invalid {
                message: format!("grid `{}`: {message}", self.name),
                hint,
            },
        }
    }
}
