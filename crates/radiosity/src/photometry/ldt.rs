//! EULUMDAT photometric files (`.ldt`): one field a line, type C photometry.
//!
//! Lines 1–26 are the header (company; type indicator Ityp; symmetry indicator Isym; the count
//! Mc of C planes and their spacing Dc; the count Ng of γ angles and their spacing Dg; five
//! lines of text; the luminaire's and the luminous area's dimensions in mm, lines 13–21; the
//! downward flux fraction; the light output ratio LORL in %; the conversion factor of the
//! intensities; the tilt during measurement; the number n of lamp sets). Then six blocks of n
//! lines each (number of lamps, lamp type, total lamp flux in lm, colour temperature, colour
//! rendering, wattage), ten direct ratios, the Mc C angles, the Ng γ angles, and the
//! intensities in cd per 1000 lm of lamp flux, Ng a plane for the planes the symmetry asks for:
//!
//! | Isym | meaning | planes given |
//! | ---- | ------- | ------------ |
//! | 0 | no symmetry | all Mc |
//! | 1 | about the vertical axis | 1 |
//! | 2 | about the C0–C180 plane | C0 … C180: Mc/2 + 1 |
//! | 3 | about the C90–C270 plane | C270 … C360/C0 … C90: Mc/2 + 1 |
//! | 4 | about both planes | C0 … C90: Mc/4 + 1 |
//!
//! The intensity in cd is the value × the conversion factor × the first lamp set's flux / 1000;
//! the stated luminous flux is LORL/100 × that lamp flux. Numbers after line 26 may share lines
//! (some writers put several on one line); a decimal comma is read as a point.

use super::{expand_planes, Mirrors, Photometry, PhotometryError, System};

/// Reads a EULUMDAT file's text.
pub fn parse(text: &str) -> Result<Photometry, PhotometryError> {
    let lines: Vec<&str> = text.lines().collect();
    let field = |k: usize, what: &str| -> Result<&str, PhotometryError> {
        lines.get(k - 1).map(|l| l.trim()).ok_or_else(|| {
            PhotometryError::at(
                lines.len(),
                format!(
                    "the file ends at line {} before line {k} ({what}): it is truncated",
                    lines.len()
                ),
                "a EULUMDAT file has at least 26 header lines; get the whole file again from its source",
            )
        })
    };
    let number = |k: usize, what: &str| -> Result<f64, PhotometryError> {
        let s = field(k, what)?;
        parse_number(s).ok_or_else(|| {
            PhotometryError::at(
                k,
                format!("`{s}` is not a number (line {k} is {what})"),
                "check the file's header: EULUMDAT has one field a line",
            )
        })
    };
    let whole = |k: usize, what: &str, lo: f64, hi: f64| -> Result<usize, PhotometryError> {
        let v = number(k, what)?;
        if v.fract() != 0.0 || v < lo || v > hi {
            return Err(PhotometryError::at(
                k,
                format!("{what} is {v}, not a whole number from {lo} to {hi}"),
                "check the file's header: EULUMDAT has one field a line",
            ));
        }
        Ok(v as usize)
    };
    let _ityp = whole(2, "the type indicator Ityp", 0.0, 3.0)?;
    let isym = whole(3, "the symmetry indicator Isym", 0.0, 4.0)?;
    let mc = whole(4, "the number of C planes Mc", 1.0, 1e6)?;
    let ng = whole(6, "the number of γ angles Ng", 2.0, 1e6)?;
    let width = number(17, "the width of the luminous area")? / 1000.0;
    let length = number(16, "the length or diameter of the luminous area")? / 1000.0;
    number(18, "the height of the luminous area")?;
    let opening = super::opening::Opening::from_ldt(length, width);
    let lorl = number(23, "the light output ratio LORL")?;
    let conversion = number(24, "the conversion factor of the intensities")?;
    let sets = whole(26, "the number of lamp sets", 1.0, 1e4)?;
    if !(0.0..=100.0).contains(&lorl) || conversion <= 0.0 {
        let k = if conversion <= 0.0 { 24 } else { 23 };
        return Err(PhotometryError::at(
            k,
            format!("light output ratio {lorl}% (0–100) or conversion factor {conversion} (above 0) out of range"),
            "check lines 23 and 24",
        ));
    }
    let flux_line = 27 + 2 * sets;
    let lamp_flux = number(flux_line, "the first lamp set's total flux in lm")?;
    if lamp_flux <= 0.0 {
        return Err(PhotometryError::at(
            flux_line,
            format!("lamp flux {lamp_flux} lm: the intensities are per 1000 lm of it, so it must be positive"),
            "give the lamps' total luminous flux",
        ));
    }
    // the numbers after the lamp sets: 10 direct ratios, angles, intensities
    let first = 27 + 6 * sets;
    if lines.len() < first {
        field(first, "the direct ratios")?;
    }
    let mut tokens: Vec<(&str, usize)> = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(first - 1) {
        tokens.extend(l.split_whitespace().map(|t| (t, i + 1)));
    }
    let (mc1, count) = given_planes(isym, mc)?;
    let needed = 10 + mc + ng + count * ng;
    if tokens.len() != needed {
        let line = tokens.get(needed.min(tokens.len())).map_or(lines.len(), |t| t.1);
        return Err(PhotometryError::at(
            line,
            format!(
                "the counts disagree with the data: 10 direct ratios, Mc = {mc} C angles, Ng = {ng} γ angles and \
                 {count} × {ng} intensities (Isym = {isym}) make {needed} numbers after line {}, but {} follow",
                first - 1,
                tokens.len()
            ),
            if tokens.len() < needed {
                "the file is truncated, or Mc or Ng (lines 4 and 6) is too large"
            } else {
                "Mc or Ng (lines 4 and 6) is too small, or numbers are left over"
            },
        ));
    }
    let mut k = 10;
    let mut take = |what: &str| -> Result<(f64, usize), PhotometryError> {
        let (t, line) = tokens[k];
        k += 1;
        parse_number(t).map(|v| (v, line)).ok_or_else(|| {
            PhotometryError::at(
                line,
                format!("`{t}` is not a number (expected {what})"),
                "the file is damaged",
            )
        })
    };
    let c_angles: Vec<f64> = (0..mc)
        .map(|_| take("a C angle").map(|v| v.0))
        .collect::<Result<_, _>>()?;
    let mut gammas = Vec::with_capacity(ng);
    let mut gline = 0;
    for _ in 0..ng {
        let (g, l) = take("a γ angle")?;
        if gammas.last().is_some_and(|&p| g <= p) || !(0.0..=180.0).contains(&g) {
            return Err(PhotometryError::at(
                l,
                format!("γ angle {g}° does not ascend within 0°–180°"),
                "the γ angles ascend from 0° (or 90°) to at most 180°",
            ));
        }
        gline = l;
        gammas.push(g);
    }
    let cd = conversion * lamp_flux / 1000.0;
    let mut given = Vec::with_capacity(count);
    for p in 0..count {
        let c = c_angles[(mc1 + p) % mc];
        let mut run = Vec::with_capacity(ng);
        for g in &gammas {
            let (v, l) = take("an intensity")?;
            if v < 0.0 {
                return Err(PhotometryError::at(
                    l,
                    format!("negative intensity {v} cd/klm (C {c}°, γ {g}°)"),
                    "intensities are at least 0; the file is damaged",
                ));
            }
            run.push(v * cd);
        }
        given.push((c, run));
    }
    let (planes, runs) = all_planes(isym, given, &c_angles, first, gline)?;
    let stated = Some(lorl / 100.0 * lamp_flux);
    Photometry::new(System::C, planes, gammas, runs.concat(), stated, opening)
        .map_err(|e| PhotometryError { line: gline, ..e })
}

/// Which of the Mc C planes a file of symmetry `isym` gives: the first one's index and how many.
fn given_planes(isym: usize, mc: usize) -> Result<(usize, usize), PhotometryError> {
    let (mc1, count) = match isym {
        0 => (0, mc),
        1 => (0, 1),
        2 => (0, mc / 2 + 1),
        3 => (3 * mc / 4, mc / 2 + 1),
        _ => (0, mc / 4 + 1),
    };
    let divides = match isym {
        2 | 3 => mc.is_multiple_of(2),
        4 => mc.is_multiple_of(4),
        _ => true,
    };
    if !divides {
        return Err(PhotometryError::at(
            4,
            format!("Mc = {mc} C planes cannot be split as symmetry Isym = {isym} asks"),
            "Isym 2 and 3 need an even Mc, Isym 4 a multiple of 4",
        ));
    }
    Ok((mc1, count))
}

/// The C planes of the whole luminaire from those given (C angle and intensities), completed by
/// the symmetry `isym` (1: one plane for all); the C angles must ascend within 0°–360°
/// (`first`: the line they start after).
fn all_planes(
    isym: usize,
    mut given: Vec<(f64, Vec<f64>)>,
    c_angles: &[f64],
    first: usize,
    gline: usize,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), PhotometryError> {
    let mirrors = match isym {
        2 => Mirrors::C0C180,
        3 => Mirrors::C90C270,
        4 => Mirrors::Both,
        _ => Mirrors::None,
    };
    if isym == 1 {
        Ok((vec![0.0], vec![given.remove(0).1]))
    } else {
        if c_angles.iter().any(|c| !(0.0..360.0).contains(c)) || c_angles.windows(2).any(|w| w[1] <= w[0]) {
            return Err(PhotometryError::at(
                first,
                "the C angles must ascend within 0°–360°",
                "check the C angles after the direct ratios",
            ));
        }
        expand_planes(given, mirrors, gline)
    }
}

/// A number, with a decimal comma read as a point.
fn parse_number(s: &str) -> Option<f64> {
    let v: f64 = s.replace(',', ".").parse().ok()?;
    v.is_finite().then_some(v)
}
