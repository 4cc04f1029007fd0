//! Photometric files written from known distributions, for the tests and the fuzz corpus: an
//! intensity function of (plane angle, in-plane angle) in degrees sampled on given angles.

/// The known distributions and the flux each integrates to, for a peak intensity `i0` (cd).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// I = I0 everywhere: Φ = 4π I0.
    Isotropic,
    /// I = I0 cos γ below the horizon, 0 above: Φ = π I0.
    Lambertian,
    /// I = I0 cosⁿ γ below the horizon, 0 above: Φ = 2π I0 / (n + 1).
    CosPower(u32),
}

impl Distribution {
    /// I at γ degrees from the axis, for peak `i0`.
    pub fn at(self, gamma: f64, i0: f64) -> f64 {
        let c = gamma.to_radians().cos();
        match self {
            Distribution::Isotropic => i0,
            Distribution::Lambertian => i0 * c.max(0.0),
            Distribution::CosPower(n) => i0 * c.max(0.0).powi(n as i32),
        }
    }

    /// The exact flux in lumens, for peak `i0`.
    pub fn flux(self, i0: f64) -> f64 {
        let pi = std::f64::consts::PI;
        match self {
            Distribution::Isotropic => 4.0 * pi * i0,
            Distribution::Lambertian => pi * i0,
            Distribution::CosPower(n) => 2.0 * pi * i0 / (n as f64 + 1.0),
        }
    }
}

/// `first, first + step, …, last`.
pub fn angles(first: f64, last: f64, step: f64) -> Vec<f64> {
    let n = ((last - first) / step).round() as usize;
    (0..=n).map(|k| first + step * k as f64).collect()
}

/// An IES LM-63 file (`header`: its first line, say `IESNA:LM-63-2002`; empty for none) with
/// `lumens` per lamp (one lamp; −1: absolute), photometric type `kind` (1 = C, 2 = B), the
/// candela of `f(horizontal, vertical)` divided by `multiplier` (which the file then states).
pub fn ies_text(
    header: &str,
    kind: u32,
    lumens: f64,
    multiplier: f64,
    vertical: &[f64],
    horizontal: &[f64],
    f: impl Fn(f64, f64) -> f64,
) -> String {
    let mut s = String::new();
    if !header.is_empty() {
        s.push_str(header);
        s.push('\n');
    }
    s.push_str("[TEST] written from a known distribution\n[MANUFAC] radiosity tests\nTILT=NONE\n");
    s.push_str(&format!(
        "1 {lumens} {multiplier} {} {} {kind} 2 0 0 0\n1.0 1.0 100\n",
        vertical.len(),
        horizontal.len()
    ));
    let line = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(" ") + "\n";
    s.push_str(&line(vertical));
    s.push_str(&line(horizontal));
    for h in horizontal {
        let row: Vec<f64> = vertical.iter().map(|v| f(*h, *v) / multiplier).collect();
        s.push_str(&line(&row));
    }
    s
}

/// A EULUMDAT file of symmetry `isym` with `mc` C planes (evenly spaced), γ angles `gammas`,
/// one lamp set of `lamp_flux` lm, light output ratio `lorl` %, and the intensities
/// `f(c, γ)` in cd per 1000 lm.
pub fn ldt_text(
    isym: u32,
    mc: usize,
    gammas: &[f64],
    lamp_flux: f64,
    lorl: f64,
    f: impl Fn(f64, f64) -> f64,
) -> String {
    let dc = 360.0 / mc as f64;
    let c: Vec<f64> = (0..mc).map(|k| dc * k as f64).collect();
    let mut lines: Vec<String> = vec![
        "radiosity tests".into(),
        "1".into(),
        isym.to_string(),
        mc.to_string(),
        format!("{dc}"),
        gammas.len().to_string(),
        format!("{}", gammas.get(1).map_or(0.0, |g| g - gammas[0])),
        "report".into(),
        "known distribution".into(),
        "0".into(),
        "test.ldt".into(),
        "2026".into(),
    ];
    lines.extend(
        ["100", "100", "50", "80", "80", "0", "0", "0", "0", "100"]
            .iter()
            .map(|s| s.to_string()),
    );
    lines.extend([format!("{lorl}"), "1".into(), "0".into(), "1".into()]);
    lines.extend([
        "1".into(),
        "LED".into(),
        format!("{lamp_flux}"),
        "3000".into(),
        "80".into(),
        "10".into(),
    ]);
    lines.extend((0..10).map(|_| "0.5".to_string()));
    lines.extend(c.iter().map(|x| format!("{x}")));
    lines.extend(gammas.iter().map(|x| format!("{x}")));
    let planes: Vec<usize> = match isym {
        0 => (0..mc).collect(),
        1 => vec![0],
        2 => (0..=mc / 2).collect(),
        3 => (0..=mc / 2).map(|k| (3 * mc / 4 + k) % mc).collect(),
        _ => (0..=mc / 4).collect(),
    };
    for p in planes {
        lines.extend(gammas.iter().map(|g| format!("{}", f(c[p], *g))));
    }
    lines.join("\n") + "\n"
}
