//! A luminaire's luminous opening: a point, a rectangle or a disk in the plane of the
//! luminaire's frame through its photometric centre (perpendicular to the aim), and the points
//! and weights over it by which an area luminaire's light is integrated.
//!
//! The model of an area luminaire: the opening emits the file's intensity distribution
//! I(C, γ) spread uniformly over its area, so each area element dA of the opening is a point
//! source of intensity I · dA / A. The illuminance at p is then
//! E = (1/A) ∫ I(q → p) cos θ_p / |p − q|² dA_q, each q seen from p or not; far from the
//! opening it tends to the point luminaire's I cos θ / d², near it the opening's size counts.
//! A Lambertian distribution I = I₀ cos γ on a rectangle is exactly a uniform Lambertian
//! rectangle of luminance I₀ / A.
//!
//! The points ([`Opening::points`]) are a tensor Gauss–Legendre rule: over a rectangle, n × n
//! points; over a disk, n points in r² (so by area) times 2n + 2 equally spaced angles (exact
//! for the periodic angle); n = ⌈8 s / d⌉ from 2 to 16, s the opening's largest size and d the
//! distance from its centre to the lit point, and a single point (the centre) where s / d is
//! at most 0.02. The rule is fixed by the geometry alone, so the
//! light is deterministic whatever the thread count.

use glam::DVec3;

/// The largest size of an opening, in metres, that a scene or a file may state.
pub const MAX_OPENING_METRES: f64 = 100.0;

/// The size over the distance up to which one point, the centre, stands for the opening: the
/// midpoint rule's relative error there is about p(p + 1)(s/d)²/24 for light falling as r⁻ᵖ
/// across the opening (p = 4 at grazing incidence, k + 3 below a cosᵏ distribution): about
/// 0.05% for p = 5.
const FAR_RATIO: f64 = 0.02;

/// The most points of the rule along one direction.
const MAX_ORDER: usize = 16;

/// A luminous opening, its sizes in the unit of whoever holds it (metres in a [`super::Photometry`],
/// scene units in a placed luminaire).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Opening {
    /// The light leaves the photometric centre.
    Point,
    /// A rectangle centred on the photometric centre: `length` along the C0–C180 axis (the
    /// frame's x), `width` along C90–C270 (its y).
    Rectangle { length: f64, width: f64 },
    /// A disk centred on the photometric centre.
    Disk { diameter: f64 },
}

impl Opening {
    /// The opening an IES file states by its width, length and height (metres; negative sizes
    /// are round): all zero, a point; width and length both negative, a disk (of the same area
    /// when they differ: an ellipse); otherwise the rectangle |length| × |width|. The height
    /// (luminous sides) is not modelled: the opening is the luminaire's face.
    pub fn from_ies(width: f64, length: f64, _height: f64) -> Opening {
        if width == 0.0 && length == 0.0 {
            Opening::Point
        } else if width < 0.0 && length < 0.0 {
            Opening::Disk {
                diameter: (width * length).sqrt(),
            }
        } else {
            Opening::Rectangle {
                length: length.abs(),
                width: width.abs(),
            }
        }
    }

    /// The opening a EULUMDAT file states by its luminous area's length (or diameter) and width
    /// (metres): both zero, a point; width zero, a disk of diameter `length`; otherwise the
    /// rectangle.
    pub fn from_ldt(length: f64, width: f64) -> Opening {
        match (length, width) {
            (l, w) if l == 0.0 && w == 0.0 => Opening::Point,
            (l, 0.0) => Opening::Disk { diameter: l.abs() },
            (l, w) => Opening::Rectangle {
                length: l.abs(),
                width: w.abs(),
            },
        }
    }

    /// The same opening with every size multiplied by `k`.
    pub fn scaled(self, k: f64) -> Opening {
        match self {
            Opening::Point => Opening::Point,
            Opening::Rectangle { length, width } => Opening::Rectangle {
                length: length * k,
                width: width * k,
            },
            Opening::Disk { diameter } => Opening::Disk { diameter: diameter * k },
        }
    }

    /// Its largest size (0 for a point).
    pub fn size(self) -> f64 {
        match self {
            Opening::Point => 0.0,
            Opening::Rectangle { length, width } => length.max(width),
            Opening::Disk { diameter } => diameter,
        }
    }

    /// Its area (0 for a point).
    pub fn area(self) -> f64 {
        match self {
            Opening::Point => 0.0,
            Opening::Rectangle { length, width } => length * width,
            Opening::Disk { diameter } => std::f64::consts::PI * diameter * diameter / 4.0,
        }
    }

    /// Its name in messages and reports: `point`, `rectangle` or `disk`.
    pub fn shape(self) -> &'static str {
        match self {
            Opening::Point => "point",
            Opening::Rectangle { .. } => "rectangle",
            Opening::Disk { .. } => "disk",
        }
    }

    /// Points of the opening and their weights (summing to 1), for light reaching a point at
    /// `distance` from its centre: `f(offset, weight)` for each, the offset (x, y) in the
    /// opening's plane along the frame's x (C0) and y (C90) axes. A point: one, at the centre.
    pub fn points(self, distance: f64, mut f: impl FnMut(f64, f64, f64)) {
        let s = self.size();
        if s <= 0.0 {
            f(0.0, 0.0, 1.0);
            return;
        }
        let ratio = s / distance.max(1e-300);
        let n = if ratio <= FAR_RATIO {
            1
        } else {
            ((8.0 * ratio).ceil() as usize).clamp(2, MAX_ORDER)
        };
        let rule = crate::geometry::sampling::gauss_legendre_unit(n);
        match self {
            Opening::Point => unreachable!("a point has size 0"),
            Opening::Rectangle { length, width } => {
                for &(u, wu) in rule {
                    for &(v, wv) in rule {
                        f((u - 0.5) * length, (v - 0.5) * width, wu * wv);
                    }
                }
            }
            Opening::Disk { diameter } => {
                let r = diameter / 2.0;
                let m = 2 * n + 2;
                for &(u, wu) in rule {
                    let rho = r * u.sqrt();
                    for k in 0..m {
                        let phi = std::f64::consts::TAU * (k as f64 + 0.5) / m as f64;
                        f(rho * phi.cos(), rho * phi.sin(), wu / m as f64);
                    }
                }
            }
        }
    }

    /// The opening's points in the scene: `centre` plus each offset along the frame's `x` and
    /// `y` axes, with their weights ([`Opening::points`]).
    pub fn scene_points(self, centre: DVec3, x: DVec3, y: DVec3, distance: f64, mut f: impl FnMut(DVec3, f64)) {
        self.points(distance, |a, b, w| f(centre + x * a + y * b, w));
    }
}
