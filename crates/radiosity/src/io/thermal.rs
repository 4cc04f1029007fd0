//! The results of a thermal solve as a CSV table: one row per object (or facet) with its area,
//! emissivity, temperature, net flux and heat, radiosity and irradiation, in SI units.

use super::matrix::csv_field;
use crate::error::{Error, Result};
use crate::thermal::GroupResult;
use std::path::Path;

/// The header of [`write_results`].
pub const RESULT_COLUMNS: [&str; 8] = [
    "name",
    "area",
    "emissivity",
    "temperature_K",
    "heat_flux_W_m2",
    "heat_W",
    "radiosity_W_m2",
    "irradiation_W_m2",
];

/// Checks that `path` names a CSV file (before any work).
pub fn check_results_path(path: &Path) -> Result<()> {
    let csv = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if csv {
        Ok(())
    } else {
        Err(Error::Invalid {
            message: format!(
                "'{}' is not a .csv file: the thermal results are a CSV table",
                path.display()
            ),
            hint: "name the output with .csv, e.g. -o results.csv".into(),
        })
    }
}

/// Writes the rows atomically, numbers in the shortest form that reads back to the same f64.
pub fn write_results(path: &Path, rows: &[GroupResult]) -> Result<()> {
    check_results_path(path)?;
    super::write_atomic(path, |w| {
        writeln!(w, "{}", RESULT_COLUMNS.join(","))?;
        for r in rows {
            writeln!(
                w,
                "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                csv_field(&r.name),
                r.area,
                r.emissivity,
                r.temperature,
                r.flux,
                r.heat,
                r.radiosity,
                r.irradiation
            )?;
        }
        Ok(())
    })
}
