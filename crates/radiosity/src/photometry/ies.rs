//! IES LM-63 photometric files (LM-63-1986, -1991, -1995, -2002 and -2019; ANSI/IESNA LM-63).
//!
//! Layout: an optional first line naming the version (`IESNA:LM-63-2002`, `IES:LM-63-2019`),
//! keyword lines (`[MANUFAC] …`), the `TILT=` line, then numbers separated by blanks, commas or
//! line ends: lamps, lumens per lamp (−1: absolute photometry), candela multiplier, the counts
//! of vertical and horizontal angles, the photometric type (1 = C, 2 = B, 3 = A), the units of
//! the opening (1 = feet, 2 = metres), its width, length and height; the ballast factor, a
//! field of future use (LM-63-1995 and before: the ballast–lamp photometric factor) and the
//! input watts; the vertical angles, the horizontal angles, and the candela values, one run of
//! vertical angles per horizontal angle.
//!
//! Symmetry, type C (from the horizontal angles): one angle (0°): the same in every plane;
//! 0°–90°: symmetric in each quadrant; 0°–180°: about the 0°–180° plane; 90°–270°: about the
//! 90°–270° plane; 0° up to 360° (above 180°): no symmetry. Type B: horizontal angles 0°–90°
//! are mirrored to −90°–0° (lateral symmetry); −90°–90°: all given. The candela values are
//! multiplied by the multiplier and the ballast factor (and, before LM-63-2002, by the
//! ballast–lamp factor).
//!
//! Refused with a message naming the line: `TILT=INCLUDE` and `TILT=<file>` (tilt tables are
//! not supported), type A photometry, unknown units, a count that disagrees with the numbers
//! that follow, a negative candela value, angles that do not ascend or leave their range.

use super::{expand_planes, Mirrors, Photometry, PhotometryError, System};

/// Numbers as they come, each with its line (1-based).
struct Numbers<'a> {
    tokens: Vec<(&'a str, usize)>,
    next: usize,
    last_line: usize,
}

impl<'a> Numbers<'a> {
    fn new(lines: &[&'a str], first: usize) -> Numbers<'a> {
        let tokens = lines
            .iter()
            .enumerate()
            .skip(first)
            .flat_map(|(i, l)| {
                l.split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|t| !t.is_empty())
                    .map(move |t| (t, i + 1))
            })
            .collect();
        Numbers {
            tokens,
            next: 0,
            last_line: lines.len(),
        }
    }

    fn left(&self) -> usize {
        self.tokens.len() - self.next
    }

    /// The next number, named `what` in messages.
    fn number(&mut self, what: &str) -> Result<(f64, usize), PhotometryError> {
        let Some(&(t, line)) = self.tokens.get(self.next) else {
            return Err(PhotometryError::at(
                self.last_line,
                format!("the file ends before {what}: it is truncated"),
                "the file is incomplete; get the whole file again from its source",
            ));
        };
        self.next += 1;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((v, line)),
            _ => Err(PhotometryError::at(
                line,
                format!("`{t}` is not a number (expected {what})"),
                "after the TILT line an IES file holds only numbers, separated by blanks or commas",
            )),
        }
    }

    fn count(&mut self, what: &str, min: usize) -> Result<(usize, usize), PhotometryError> {
        let (v, line) = self.number(what)?;
        if v.fract() != 0.0 || v < min as f64 || v > 1e7 {
            return Err(PhotometryError::at(
                line,
                format!("{what} is {v}, not a whole number of at least {min}"),
                "the counts of angles are whole numbers",
            ));
        }
        Ok((v as usize, line))
    }
}

/// Reads an IES LM-63 file's text.
pub fn parse(text: &str) -> Result<Photometry, PhotometryError> {
    let lines: Vec<&str> = text.lines().collect();
    let first = lines.first().map(|l| l.trim()).unwrap_or("");
    let version_line = first.starts_with("IESNA") || first.starts_with("IES:");
    let old_factor = !version_line || first.contains("1995") || first.contains("1991") || first.contains("IESNA91");
    let tilt = tilt_line(&lines)?;
    let mut n = Numbers::new(&lines, tilt + 1);
    let (lamps, _) = n.number("the number of lamps")?;
    let (lumens, _) = n.number("the lumens per lamp")?;
    let (multiplier, mline) = n.number("the candela multiplier")?;
    let (nv, _) = n.count("the number of vertical angles", 2)?;
    let (nh, _) = n.count("the number of horizontal angles", 1)?;
    let (kind, kline) = n.number("the photometric type")?;
    let (units, uline) = n.number("the units type")?;
    let mut opening = [0.0; 3];
    for (k, what) in ["the width", "the length", "the height"].iter().enumerate() {
        opening[k] = n.number(&format!("{what} of the luminous opening"))?.0;
    }
    let (ballast, bline) = n.number("the ballast factor")?;
    let (lamp_factor, _) = n.number("the ballast-lamp factor (future use since LM-63-2002)")?;
    let _watts = n.number("the input watts")?;
    let system = match kind {
        1.0 => System::C,
        2.0 => System::B,
        3.0 => {
            return Err(PhotometryError::at(
                kline,
                "type A photometry (automotive) is not supported",
                "use a type C (or type B) file of the luminaire",
            ))
        }
        k => {
            return Err(PhotometryError::at(
                kline,
                format!("unknown photometric type {k}"),
                "the photometric type is 1 (type C), 2 (type B) or 3 (type A)",
            ))
        }
    };
    let metres = match units {
        1.0 => 0.3048,
        2.0 => 1.0,
        u => {
            return Err(PhotometryError::at(
                uline,
                format!("unknown units type {u}"),
                "the units type is 1 (feet) or 2 (metres)",
            ))
        }
    };
    let opening = super::opening::Opening::from_ies(opening[0] * metres, opening[1] * metres, opening[2] * metres);
    if multiplier <= 0.0 || ballast <= 0.0 {
        let line = if multiplier <= 0.0 { mline } else { bline };
        return Err(PhotometryError::at(
            line,
            format!("the candela multiplier ({multiplier}) and the ballast factor ({ballast}) must be positive"),
            "write 1 where the file has no factor",
        ));
    }
    let needed = nv + nh + nv * nh;
    if n.left() != needed {
        let line = n.tokens.get(n.next).map_or(n.last_line, |t| t.1);
        let why = if n.left() < needed {
            "the file is truncated, or a count is too large"
        } else {
            "a count is too small, or numbers are left over"
        };
        return Err(PhotometryError::at(
            line,
            format!(
                "the counts disagree with the data: {nv} vertical and {nh} horizontal angles need {needed} numbers \
                 ({nv} + {nh} angles and {nv} × {nh} candela values), but {} follow",
                n.left()
            ),
            format!("{why}; check the two counts on the line after TILT"),
        ));
    }
    let mut angles = |count: usize, what: &str| -> Result<(Vec<f64>, usize), PhotometryError> {
        let mut v = Vec::with_capacity(count);
        let mut line = 0;
        for _ in 0..count {
            let (a, l) = n.number(what)?;
            if let Some(&prev) = v.last() {
                if a <= prev {
                    return Err(PhotometryError::at(
                        l,
                        format!("{what}: {a}° after {prev}° does not ascend"),
                        "angles are listed in ascending order",
                    ));
                }
            }
            line = l;
            v.push(a);
        }
        Ok((v, line))
    };
    let (vertical, vline) = angles(nv, "the vertical angles")?;
    let (horizontal, hline) = angles(nh, "the horizontal angles")?;
    let factor = multiplier
        * ballast
        * if old_factor && lamp_factor > 0.0 {
            lamp_factor
        } else {
            1.0
        };
    let mut table = Vec::with_capacity(nh);
    for h in &horizontal {
        let mut run = Vec::with_capacity(nv);
        for v in &vertical {
            let (c, l) = n.number("a candela value")?;
            if c < 0.0 {
                return Err(PhotometryError::at(
                    l,
                    format!("negative candela value {c} (horizontal angle {h}°, vertical angle {v}°)"),
                    "intensities are at least 0; the file is damaged",
                ));
            }
            run.push(c * factor);
        }
        table.push(run);
    }
    let stated = (lumens > 0.0 && lamps > 0.0).then_some(lamps * lumens);
    arrange(system, (vertical, vline), (horizontal, hline), table, stated, opening)
}

/// The index of the `TILT=` line, which must say NONE.
fn tilt_line(lines: &[&str]) -> Result<usize, PhotometryError> {
    let Some(tilt) = lines.iter().position(|l| l.trim_start().starts_with("TILT")) else {
        return Err(PhotometryError::at(
            lines.len(),
            "no `TILT=` line: this is not an IES LM-63 file, or its header is cut",
            "an IES file has a `TILT=NONE` line after its keyword lines ([MANUFAC] …), before the numbers",
        ));
    };
    let value = lines[tilt]
        .trim()
        .trim_start_matches("TILT")
        .trim_start()
        .trim_start_matches('=')
        .trim();
    if !value.eq_ignore_ascii_case("NONE") {
        return Err(PhotometryError::at(
            tilt + 1,
            format!("`TILT={value}`: tilt tables (TILT=INCLUDE or a tilt file) are not supported"),
            "export the luminaire with TILT=NONE (lamp output independent of the tilt)",
        ));
    }
    Ok(tilt)
}

/// The photometry of the angles and the candela table (one run of vertical angles per
/// horizontal angle) as the file's photometric type lays them out: type C planes completed by
/// their symmetry, type B mirrored about H = 0 where only one half is given; angles outside the
/// type's range are refused at their line.
fn arrange(
    system: System,
    (vertical, vline): (Vec<f64>, usize),
    (horizontal, hline): (Vec<f64>, usize),
    table: Vec<Vec<f64>>,
    stated: Option<f64>,
    opening: super::opening::Opening,
) -> Result<Photometry, PhotometryError> {
    let (nv, nh) = (vertical.len(), horizontal.len());
    let range_error = |line: usize, what: &str| {
        Err(PhotometryError::at(line, format!("the {what} are outside the range of their photometric type"), "type C: vertical angles within 0°–180°, horizontal angles starting at 0° (or 90° for 90°–270°) and ending at 0°, 90°, 180°, 270° or 360°; type B: both within −90°–90°, horizontal angles starting at −90° or 0°"))
    };
    match system {
        System::C => {
            if vertical[0] < 0.0 || vertical[nv - 1] > 180.0 {
                return range_error(vline, "vertical angles");
            }
            let (h0, h1) = (horizontal[0], horizontal[nh - 1]);
            let mirrors = match (h0, h1) {
                (a, b) if a == 0.0 && b == 0.0 => Mirrors::None,
                (a, b) if a == 0.0 && b == 90.0 => Mirrors::Both,
                (a, b) if a == 0.0 && b == 180.0 => Mirrors::C0C180,
                (a, b) if a == 90.0 && b == 270.0 => Mirrors::C90C270,
                (a, b) if a == 0.0 && b > 180.0 && b <= 360.0 => Mirrors::None,
                _ => return range_error(hline, "horizontal angles"),
            };
            let given: Vec<(f64, Vec<f64>)> = horizontal.into_iter().zip(table).collect();
            let (planes, runs) = expand_planes(given, mirrors, hline)?;
            Photometry::new(System::C, planes, vertical, runs.concat(), stated, opening)
                .map_err(|e| PhotometryError { line: hline, ..e })
        }
        System::B => {
            let (h0, h1) = (horizontal[0], horizontal[nh - 1]);
            if vertical[0] < -90.0 || vertical[nv - 1] > 90.0 || !(h0 == -90.0 || h0 == 0.0) || h1 > 90.0 {
                return range_error(hline, "angles");
            }
            // planes are the vertical angles V; in each, the horizontal angles H
            let (mut hs, mut cols) = (horizontal.clone(), table.clone());
            if h0 == 0.0 {
                let mirrored: Vec<(f64, Vec<f64>)> = horizontal
                    .iter()
                    .zip(&table)
                    .skip(1)
                    .rev()
                    .map(|(h, r)| (-h, r.clone()))
                    .collect();
                hs = mirrored.iter().map(|m| m.0).chain(horizontal.iter().copied()).collect();
                cols = mirrored.into_iter().map(|m| m.1).chain(table).collect();
            }
            let candela: Vec<f64> = (0..nv).flat_map(|v| cols.iter().map(move |c| c[v])).collect();
            Photometry::new(System::B, vertical, hs, candela, stated, opening)
                .map_err(|e| PhotometryError { line: hline, ..e })
        }
    }
}
