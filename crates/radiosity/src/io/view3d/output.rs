//! The outputs that stand in for View3D's: its text view-factor file (`out = 0`) and EnergyPlus'
//! `ZoneProperty:UserViewFactors:BySurfaceName` objects, which EnergyPlus reads in place of its
//! own approximate factors.
//!
//! View3D's text file, as its `SaveF0` writes it:
//! ```text
//! View3D 4.0.0 0 1 0 6            header: program, format version, out, encl, emit, N (30 columns)
//! 1 1 1 1 1 1                     the N areas (C's %g)
//! 0.000000 0.200044 …             N rows of N factors F_ij, from row i to column j (%.6f)
//! 0.500 0.500 …                   the N emissivities (%.3f)
//! ```
//! With `emit = 1` the rows hold Hottel's total exchange factors (script-F) instead of F.

use crate::error::{Error, Result};
use std::path::Path;

/// The View3D version whose output format is written (its header's second word).
pub const VIEW3D_FORMAT_VERSION: &str = "4.0.0";

/// A square matrix to write: names, areas, and row i as n dense values.
pub struct SquareMatrix<'a> {
    pub names: &'a [String],
    pub area: &'a [f64],
    pub row: &'a (dyn Fn(usize, &mut Vec<f64>) + Sync),
}

/// The output formats of a view-factor matrix that View3D's users read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View3dFormat {
    /// View3D's text view-factor file.
    View3d,
    /// EnergyPlus `ZoneProperty:UserViewFactors:BySurfaceName` (an IDF snippet).
    EnergyPlus,
}

named!(View3dFormat {
    View3d => "view3d",
    EnergyPlus => "energyplus",
});

impl View3dFormat {
    /// The format of an output: `given`, else EnergyPlus for a `.idf` path; `None`: one of the
    /// matrix formats by extension (`io::matrix::MatrixFormat`).
    pub fn choose(path: &Path, given: Option<View3dFormat>) -> Option<View3dFormat> {
        given.or_else(|| {
            path.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("idf"))
                .then_some(View3dFormat::EnergyPlus)
        })
    }
}

/// C's `%g`: six significant digits, trailing zeros dropped, an exponent below 1e-4 or from 1e6.
pub fn c_g(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".into() } else { format!("{x}") };
    }
    let e = format!("{x:.5e}");
    let (mantissa, exp) = e.split_once('e').expect("an exponent");
    let exp: i32 = exp.parse().expect("an integer exponent");
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if !(-4..6).contains(&exp) {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa.to_string()), exp.abs())
    } else {
        trim(format!("{x:.*}", (5 - exp) as usize))
    }
}

/// Writes `m` as View3D's text output: the header with `encl` and `emit` (whether the rows are
/// script-F), the areas, the rows, the emissivities.
pub fn write_view3d(path: &Path, m: &SquareMatrix, emissivity: &[f64], encl: bool, emit: bool) -> Result<()> {
    let n = m.names.len();
    check_lengths(m, emissivity.len())?;
    super::super::write_atomic(path, |w| {
        let header = format!(
            "View3D {VIEW3D_FORMAT_VERSION} 0 {} {} {n}",
            u8::from(encl),
            u8::from(emit)
        );
        writeln!(w, "{header:<30}")?;
        let areas: Vec<String> = m.area.iter().map(|&a| c_g(a)).collect();
        writeln!(w, "{}", areas.join(" "))?;
        let mut row = Vec::with_capacity(n);
        let mut line = String::new();
        for i in 0..n {
            (m.row)(i, &mut row);
            line.clear();
            for (j, v) in row.iter().enumerate() {
                if j > 0 {
                    line.push(' ');
                }
                line.push_str(&format!("{v:.6}"));
            }
            writeln!(w, "{line}")?;
        }
        let e: Vec<String> = emissivity.iter().map(|e| format!("{e:.3}")).collect();
        writeln!(w, "{}", e.join(" "))
    })
}

/// Writes `m` as one EnergyPlus `ZoneProperty:UserViewFactors:BySurfaceName` object for zone
/// `zone`: every ordered pair (from, to, F), N² of them, the surfaces by their names.
pub fn write_energyplus(path: &Path, m: &SquareMatrix, zone: &str) -> Result<()> {
    let n = m.names.len();
    check_lengths(m, n)?;
    check_idf_name(zone, "the zone name")?;
    for name in m.names {
        check_idf_name(name, &format!("surface `{name}`"))?;
    }
    if let Some((a, b)) = first_duplicate(m.names) {
        return Err(Error::Invalid {
            message: format!(
                "surfaces {} and {} are both named `{}`: EnergyPlus finds surfaces by name",
                a + 1,
                b + 1,
                m.names[a]
            ),
            hint: "give every surface its own name (as in the EnergyPlus model)".into(),
        });
    }
    super::super::write_atomic(path, |w| {
        writeln!(w, "ZoneProperty:UserViewFactors:BySurfaceName,")?;
        writeln!(w, "  {:<28}!- Zone or ZoneList Name", format!("{zone},"))?;
        let mut row = Vec::with_capacity(n);
        for i in 0..n {
            (m.row)(i, &mut row);
            for (j, f) in row.iter().enumerate() {
                let k = i * n + j + 1;
                let end = if i + 1 == n && j + 1 == n { ';' } else { ',' };
                writeln!(w, "  {:<28}!- From Surface {k}", format!("{},", m.names[i]))?;
                writeln!(w, "  {:<28}!- To Surface {k}", format!("{},", m.names[j]))?;
                writeln!(w, "  {:<28}!- View Factor {k}", format!("{f:.6}{end}"))?;
            }
        }
        Ok(())
    })
}

fn check_lengths(m: &SquareMatrix, emissivities: usize) -> Result<()> {
    let n = m.names.len();
    if m.area.len() != n || emissivities != n || n == 0 {
        return Err(Error::Invalid {
            message: format!(
                "{n} names, {} areas and {emissivities} emissivities for one matrix",
                m.area.len()
            ),
            hint: "give one of each per row (and at least one row)".into(),
        });
    }
    Ok(())
}

fn check_idf_name(name: &str, what: &str) -> Result<()> {
    if name.trim().is_empty() || name.contains([',', ';', '!', '\n', '\r']) {
        return Err(Error::Invalid {
            message: format!("{what} `{name}` cannot be written into an IDF object (empty, or with , ; or !)"),
            hint: "name it as the EnergyPlus model does (no commas, semicolons or !)".into(),
        });
    }
    Ok(())
}

fn first_duplicate(names: &[String]) -> Option<(usize, usize)> {
    let mut seen = std::collections::HashMap::new();
    for (i, n) in names.iter().enumerate() {
        if let Some(&a) = seen.get(n.as_str()) {
            return Some((a, i));
        }
        seen.insert(n.as_str(), i);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::c_g;

    #[test]
    fn percent_g_is_cs() {
        for (x, s) in [
            (1.0, "1"),
            (0.5, "0.5"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (2.25, "2.25"),
            (0.0, "0"),
            (99999.95, "99999.9"),
            (999999.5, "1e+06"),
        ] {
            assert_eq!(c_g(x), s, "{x}");
        }
    }
}
