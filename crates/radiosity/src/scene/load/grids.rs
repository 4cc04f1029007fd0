//! The `[[grids]]`: a work plane (`height`, `extent`) or a named object's surfaces, a spacing
//! above 0 (or EN 12464-1's default), the direction of the vertical illuminance. A work plane
//! outside the scene is found once the geometry is built; each grid keeps its place in the
//! file for that message.

use super::messages::closest;
use super::{join, Cx, Seg};
use crate::error::SceneError;
use crate::scene::format::{GridFile, SceneFile};
use crate::scene::{Grid, GridKind, Object};
use glam::DVec3;

const ONE_KIND: &str = "a grid is a work plane (`height` and `extent = [[x0, z0], [x1, z1]]`) or the \
                        surfaces of an object (`surface = \"desk\"`)";

impl Cx<'_> {
    pub(super) fn grids(&self, f: &SceneFile, objects: &[Object]) -> Result<Vec<Grid>, SceneError> {
        let mut grids: Vec<Grid> = Vec::with_capacity(f.grids.len());
        for (i, g) in f.grids.iter().enumerate() {
            let grid = self.grid(&path!["grids", i], i, g, objects)?;
            if grids.iter().any(|o| o.name == grid.name) {
                return Err(self.at_key(
                    &path!["grids", i, "name"],
                    format!("two grids are named `{}`", grid.name),
                    "give each grid its own name: the reports name their files after it",
                ));
            }
            grids.push(grid);
        }
        Ok(grids)
    }

    fn grid(&self, base: &[Seg], i: usize, g: &GridFile, objects: &[Object]) -> Result<Grid, SceneError> {
        let name = g.name.clone().unwrap_or_else(|| format!("grid{i}"));
        let template = |key: &str| Some(Box::new(self.at_key(&join(base, path![key]), "", "")));
        // Step: the kind
        let (kind, place, height_place) = match (&g.surface, g.height, g.extent) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                return Err(self.at_key(
                    &join(base, path!["surface"]),
                    format!("grid `{name}` gives both a surface and a work plane"),
                    ONE_KIND,
                ))
            }
            (Some(s), None, None) => (
                GridKind::Surface {
                    objects: self.grid_objects(base, &name, s, objects)?,
                },
                template("surface"),
                None,
            ),
            (None, Some(height), Some([a, b])) => {
                let (min, max) = ([a[0].min(b[0]), a[1].min(b[1])], [a[0].max(b[0]), a[1].max(b[1])]);
                if !(max[0] > min[0] && max[1] > min[1]) {
                    return Err(self.at_key(
                        &join(base, path!["extent"]),
                        format!(
                            "the work plane of grid `{name}` has no area: its corners [{}, {}] and [{}, {}] share an x or a z",
                            a[0], a[1], b[0], b[1]
                        ),
                        "`extent` gives two opposite corners [[x0, z0], [x1, z1]] of the rectangle, with x0 ≠ x1 and z0 ≠ z1",
                    ));
                }
                (
                    GridKind::WorkPlane { height, min, max },
                    template("extent"),
                    template("height"),
                )
            }
            (None, None, Some(_)) => {
                return Err(self.at_key(
                    &join(base, path!["extent"]),
                    format!("the work plane of grid `{name}` has an `extent` but no `height`"),
                    "give the work plane's height (its y coordinate), e.g. `height = 0.8`",
                ))
            }
            (None, Some(_), None) => {
                return Err(self.at_key(
                    &join(base, path!["height"]),
                    format!("the work plane of grid `{name}` has a `height` but no `extent`"),
                    "give two opposite corners of the rectangle: `extent = [[x0, z0], [x1, z1]]`",
                ))
            }
            (None, None, None) => {
                return Err(self.at(
                    base,
                    format!("grid `{name}` names neither a surface nor a work plane"),
                    ONE_KIND,
                ))
            }
        };
        // Step: the spacing and the vertical illuminance's direction
        if let Some(p) = g.spacing {
            if p <= 0.0 {
                return Err(self.at_key(
                    &join(base, path!["spacing"]),
                    format!("grid `{name}` has a spacing of {p}"),
                    "`spacing` is the distance between points in scene units, above 0; leave it out for EN 12464-1's \
                     p = 0.2 · 5^log10(d)",
                ));
            }
        }
        let facing = DVec3::new(g.facing[0], 0.0, g.facing[2]);
        let Some(facing) = facing.try_normalize() else {
            return Err(self.at_key(
                &join(base, path!["facing"]),
                format!("grid `{name}` faces {:?}, which has no horizontal part", g.facing),
                "`facing` is the horizontal direction the vertical illuminance faces, e.g. [0, 0, 1]",
            ));
        };
        Ok(Grid {
            name,
            kind,
            spacing: g.spacing,
            facing,
            place,
            height_place,
        })
    }

    /// The objects a surface grid names: the object of that name, or the parts of a mesh
    /// object of that name (`<name>/<part>`).
    fn grid_objects(
        &self,
        base: &[Seg],
        name: &str,
        wanted: &str,
        objects: &[Object],
    ) -> Result<Vec<usize>, SceneError> {
        let exact: Vec<usize> = (0..objects.len()).filter(|&k| objects[k].name == wanted).collect();
        if !exact.is_empty() {
            return Ok(exact);
        }
        let prefix = format!("{wanted}/");
        let parts: Vec<usize> = (0..objects.len())
            .filter(|&k| objects[k].name.starts_with(&prefix))
            .collect();
        if !parts.is_empty() {
            return Ok(parts);
        }
        let names = objects.iter().map(|o| o.name.as_str());
        let hint = match closest(wanted, names) {
            Some(c) => format!("did you mean `{c}`? `surface` names an object of the scene"),
            None if objects.is_empty() => "the scene has no objects".to_string(),
            None => format!(
                "`surface` names an object of the scene: {}",
                objects
                    .iter()
                    .take(12)
                    .map(|o| format!("`{}`", o.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        Err(self.at_key(
            &join(base, path!["surface"]),
            format!("grid `{name}` names the surface `{wanted}`, but no object has that name"),
            hint,
        ))
    }
}
