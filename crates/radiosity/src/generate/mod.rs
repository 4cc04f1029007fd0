//! Generated scenes for benchmarks and demos, written as scene-file text or, for the city of
//! the view-factor benchmarks ([`city`]), an OBJ mesh: what is benchmarked is exactly what a
//! user can load, edit and render.

mod city;

pub use city::{city, MAX_FACETS as CITY_MAX_FACETS, MIN_FACETS as CITY_MIN_FACETS};

use crate::error::{Error, Result};
use crate::geometry::sampling::Rng;
use std::fmt::Write;

/// Room size (x, y up, z) in metres.
const ROOM: [f64; 3] = [4.0, 3.0, 5.0];
/// Gap between the walls of neighbouring rooms.
const WALL: f64 = 0.1;
/// Door width and height.
const DOOR: [f64; 2] = [0.9, 2.1];

/// An office floor of `rooms` rooms (4 × 5 m, 3 m high) on a grid, each with two desks, a
/// shelf and two ceiling lights, and a door to its neighbour along x. `element_size` is the
/// scene's element size (0.1 m gives about 11,000 elements per room); `seed` moves the desks.
pub fn office(rooms: u32, element_size: f64, seed: u64) -> Result<String> {
    if rooms == 0 || rooms > 100_000 {
        return Err(Error::Invalid {
            message: format!("an office of {rooms} rooms"),
            hint: "give --rooms from 1 to 100000".into(),
        });
    }
    if !(element_size > 0.0 && element_size.is_finite()) {
        return Err(Error::Invalid {
            message: format!("element size {element_size} is not a positive length"),
            hint: "give a length in metres, e.g. --element-size 0.1".into(),
        });
    }
    let cols = (rooms as f64).sqrt().ceil() as u32;
    let mut s = header(rooms, element_size);
    let mut rng = Rng::keyed(&[seed, 0x0FF1CE]);
    for r in 0..rooms {
        let room = Room::new(r, rooms, cols);
        room.shell(&mut s);
        room.furnish(&mut s, &mut rng);
    }
    Ok(s)
}

/// The office's settings and materials.
fn header(rooms: u32, element_size: f64) -> String {
    let mut s = String::new();
    let [w, _, d] = ROOM;
    let _ = writeln!(
        s,
        "# An office floor of {rooms} rooms, made by `radiosity generate office --rooms {rooms}`.\n\
         version = 1\n\n\
         [camera]\n\
         eye = [0.4, 1.7, 0.4]\n\
         look_at = [{:.3}, 0.9, {:.3}]\n\
         fov = 70\n\
         resolution = [640, 480]\n\n\
         [materials.wall]\nreflectance = [0.72, 0.70, 0.66]\n\n\
         [materials.floor]\nreflectance = [0.35, 0.30, 0.25]\n\n\
         [materials.ceiling]\nreflectance = 0.8\n\n\
         [materials.desk]\nreflectance = [0.55, 0.38, 0.22]\n\n\
         [materials.shelf]\nreflectance = [0.45, 0.50, 0.60]\n\n\
         [materials.lamp]\nreflectance = 0.8\nemission = [12.0, 11.5, 10.5]\n\n\
         [meshing]\nelement_size = {element_size}\n\n\
         [solver]\nmethod = \"auto\"\n",
        w * 0.7,
        d * 0.8
    );
    s
}

/// A point as scene-file text.
fn p(x: f64, y: f64, z: f64) -> String {
    format!("[{x:.4}, {y:.4}, {z:.4}]")
}

/// Room `r` of an office of `rooms` on a grid of `cols` columns: its corners on the floor and
/// whether it has neighbours (doors) along x.
struct Room {
    name: String,
    x0: f64,
    z0: f64,
    x1: f64,
    z1: f64,
    has_left: bool,
    has_right: bool,
}

impl Room {
    fn new(r: u32, rooms: u32, cols: u32) -> Room {
        let [w, _, d] = ROOM;
        let (cx, cz) = (r % cols, r / cols);
        let x0 = cx as f64 * (w + WALL);
        let z0 = cz as f64 * (d + WALL);
        Room {
            name: format!("room{r}"),
            x0,
            z0,
            x1: x0 + w,
            z1: z0 + d,
            has_left: cx > 0,
            has_right: cx + 1 < cols && r + 1 < rooms,
        }
    }

    /// A polygon object `label` of material `mat`.
    fn poly(&self, s: &mut String, label: &str, mat: &str, v: &[String]) {
        let name = &self.name;
        let _ = writeln!(
            s,
            "\n[[objects]]\nname = \"{name}-{label}\"\ntype = \"polygon\"\nmaterial = \"{mat}\"\nvertices = [{}]",
            v.join(", ")
        );
    }

    /// Floor, ceiling and walls facing into the room, with a door (and its reveal) to the
    /// neighbours along x.
    fn shell(&self, s: &mut String) {
        let [_, h, d] = ROOM;
        let (x0, z0, x1, z1) = (self.x0, self.z0, self.x1, self.z1);
        let (has_left, has_right) = (self.has_left, self.has_right);
        // Step: floor (up), ceiling (down)
        self.poly(
            s,
            "floor",
            "floor",
            &[p(x0, 0.0, z0), p(x0, 0.0, z1), p(x1, 0.0, z1), p(x1, 0.0, z0)],
        );
        self.poly(
            s,
            "ceiling",
            "ceiling",
            &[p(x0, h, z0), p(x1, h, z0), p(x1, h, z1), p(x0, h, z1)],
        );
        // Step: walls facing into the room; the walls along x have a door to the neighbours
        let dz0 = z0 + 0.5 * (d - DOOR[0]);
        let dz1 = dz0 + DOOR[0];
        let door_wall = |x: f64, inward_x: f64| -> Vec<String> {
            // a U around the door, counter-clockwise seen from inside the room
            let pts = [
                (z0, 0.0),
                (dz0, 0.0),
                (dz0, DOOR[1]),
                (dz1, DOOR[1]),
                (dz1, 0.0),
                (z1, 0.0),
                (z1, h),
                (z0, h),
            ];
            let mut v: Vec<String> = pts.iter().map(|&(z, y)| p(x, y, z)).collect();
            if inward_x < 0.0 {
                v.reverse();
            }
            v
        };
        let plain_wall_x = |x: f64, inward_x: f64| -> Vec<String> {
            let mut v = vec![p(x, 0.0, z0), p(x, 0.0, z1), p(x, h, z1), p(x, h, z0)];
            if inward_x < 0.0 {
                v.reverse();
            }
            v
        };
        // the wall at x0 faces +x: seen from +x, (z, y) must run clockwise in z-y → reverse
        let left = if has_left {
            door_wall(x0, -1.0)
        } else {
            plain_wall_x(x0, -1.0)
        };
        self.poly(s, "wall-west", "wall", &left);
        let right = if has_right {
            door_wall(x1, 1.0)
        } else {
            plain_wall_x(x1, 1.0)
        };
        self.poly(s, "wall-east", "wall", &right);
        if has_right {
            // the door's reveal through the gap to the next room: jambs, lintel and threshold
            let xe = x1 + WALL;
            let t = DOOR[1];
            self.poly(
                s,
                "door-jamb-south",
                "wall",
                &[p(xe, 0.0, dz0), p(xe, t, dz0), p(x1, t, dz0), p(x1, 0.0, dz0)],
            );
            self.poly(
                s,
                "door-jamb-north",
                "wall",
                &[p(x1, t, dz1), p(xe, t, dz1), p(xe, 0.0, dz1), p(x1, 0.0, dz1)],
            );
            self.poly(
                s,
                "door-lintel",
                "wall",
                &[p(xe, t, dz0), p(xe, t, dz1), p(x1, t, dz1), p(x1, t, dz0)],
            );
            self.poly(
                s,
                "door-threshold",
                "floor",
                &[p(x1, 0.0, dz1), p(xe, 0.0, dz1), p(xe, 0.0, dz0), p(x1, 0.0, dz0)],
            );
        }
        self.poly(
            s,
            "wall-south",
            "wall",
            &[p(x0, 0.0, z0), p(x1, 0.0, z0), p(x1, h, z0), p(x0, h, z0)],
        );
        self.poly(
            s,
            "wall-north",
            "wall",
            &[p(x0, 0.0, z1), p(x0, h, z1), p(x1, h, z1), p(x1, 0.0, z1)],
        );
    }

    /// Two ceiling lights, two desks (moved by `rng`) and a shelf against the north wall.
    fn furnish(&self, s: &mut String, rng: &mut Rng) {
        let [w, h, d] = ROOM;
        let (x0, z0, z1) = (self.x0, self.z0, self.z1);
        let name = &self.name;
        // Step: two ceiling lights
        for (k, fz) in [0.3, 0.7].iter().enumerate() {
            let (lx, lz) = (x0 + 0.5 * w, z0 + fz * d);
            self.poly(
                s,
                &format!("lamp{k}"),
                "lamp",
                &[
                    p(lx - 0.6, h - 0.01, lz - 0.3),
                    p(lx + 0.6, h - 0.01, lz - 0.3),
                    p(lx + 0.6, h - 0.01, lz + 0.3),
                    p(lx - 0.6, h - 0.01, lz + 0.3),
                ],
            );
        }
        // Step: desks (boxes on the floor) and a shelf against the north wall
        for k in 0..2 {
            let jitter = 0.3 * (rng.next_f64() - 0.5);
            let dx = x0 + 0.6 + jitter + k as f64 * 1.9;
            let dzz = z0 + 1.2 + 0.4 * rng.next_f64();
            let _ = writeln!(
                s,
                "\n[[objects]]\nname = \"{name}-desk{k}\"\ntype = \"box\"\nmaterial = \"desk\"\nmin = {}\nmax = {}",
                p(dx, 0.0, dzz),
                p(dx + 1.4, 0.75, dzz + 0.8)
            );
        }
        let _ = writeln!(
            s,
            "\n[[objects]]\nname = \"{name}-shelf\"\ntype = \"box\"\nmaterial = \"shelf\"\nmin = {}\nmax = {}",
            p(x0 + 1.2, 0.0, z1 - 0.45),
            p(x0 + 2.8, 2.0, z1 - 0.05)
        );
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bad_sizes_are_refused() {
        assert!(super::office(0, 0.1, 0).is_err());
        assert!(super::office(2, -1.0, 0).is_err());
    }
}
