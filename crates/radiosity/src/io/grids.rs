//! Calculation grids written out: one CSV of every point per grid, one JSON of every grid (its
//! points, values and statistics), and the summary table (EN 12464-1's Em, Emin, Emax, U0,
//! Emin/Emax, each for the horizontal and the vertical illuminance).
//!
//! CSV columns: `x, y, z` (scene units), `u, v` (in the grid's plane: x and z on a work plane),
//! `eh, eh_direct, eh_indirect` (on the grid's plane: horizontal on a work plane), `ev,
//! ev_direct, ev_indirect` (on a vertical plane facing the grid's `facing`), in lx.

use crate::error::Result;
use crate::grids::{GridValues, Statistics};
use serde_json::{json, Value};
use std::path::Path;

/// A file stem for each grid's name: letters, digits, `-`, `_` and `.` kept, anything else
/// `_`; a stem that two grids would share gets the grid's index appended.
pub fn file_stems(grids: &[GridValues]) -> Vec<String> {
    let slug = |s: &str| -> String {
        let t: String = s
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if t.trim_matches('.').is_empty() {
            "grid".into()
        } else {
            t
        }
    };
    let stems: Vec<String> = grids.iter().map(|g| slug(&g.name)).collect();
    stems
        .iter()
        .enumerate()
        .map(|(i, s)| {
            if stems.iter().filter(|t| *t == s).count() > 1 {
                format!("{s}-{i}")
            } else {
                s.clone()
            }
        })
        .collect()
}

/// The CSV of one grid's points.
pub fn write_csv(path: &Path, g: &GridValues) -> Result<()> {
    let (eh, ev) = (g.horizontal.total(), g.vertical.total());
    super::write_atomic(path, |w| {
        writeln!(w, "x,y,z,u,v,eh,eh_direct,eh_indirect,ev,ev_direct,ev_indirect")?;
        for (k, p) in g.layout.points.iter().enumerate() {
            let [u, v] = g.layout.uv[k];
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{}",
                p.x,
                p.y,
                p.z,
                u,
                v,
                eh[k],
                g.horizontal.direct[k],
                g.horizontal.indirect[k],
                ev[k],
                g.vertical.direct[k],
                g.vertical.indirect[k]
            )?;
        }
        Ok(())
    })
}

/// Every grid as one JSON document: per grid its name, kind, shape (a work plane's points per
/// side), spacing, facing, statistics and every point's values (as columns).
pub fn to_json(grids: &[GridValues], unit: Option<&str>) -> Value {
    let stats = |s: Statistics| serde_json::to_value(s).expect("statistics serialize");
    let list: Vec<Value> = grids
        .iter()
        .map(|g| {
            let (h, v) = g.statistics();
            let l = &g.layout;
            json!({
                "name": g.name,
                "kind": g.kind,
                "shape": l.shape,
                "spacing": l.spacing,
                "facing": g.facing.to_array(),
                "statistics": { "horizontal": stats(h), "vertical": stats(v) },
                "points": {
                    "x": l.points.iter().map(|p| p.x).collect::<Vec<_>>(),
                    "y": l.points.iter().map(|p| p.y).collect::<Vec<_>>(),
                    "z": l.points.iter().map(|p| p.z).collect::<Vec<_>>(),
                    "u": l.uv.iter().map(|p| p[0]).collect::<Vec<_>>(),
                    "v": l.uv.iter().map(|p| p[1]).collect::<Vec<_>>(),
                    "eh": g.horizontal.total(),
                    "eh_direct": g.horizontal.direct,
                    "eh_indirect": g.horizontal.indirect,
                    "ev": g.vertical.total(),
                    "ev_direct": g.vertical.direct,
                    "ev_indirect": g.vertical.indirect,
                },
            })
        })
        .collect();
    json!({ "unit": unit, "illuminance": "lx", "grids": list })
}

/// Writes [`to_json`] to `path`.
pub fn write_json(path: &Path, grids: &[GridValues], unit: Option<&str>) -> Result<()> {
    let doc = to_json(grids, unit);
    super::write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, &doc).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// The summary table: a row per grid and orientation (Eh, Ev), in lx.
pub fn summary(grids: &[GridValues]) -> String {
    let name_width = grids.iter().map(|g| g.name.chars().count()).max().unwrap_or(4).max(4);
    let mut s = format!(
        "{:<name_width$}  {:<10}  {:>7}  {:>2}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>6}  {:>9}\n",
        "grid", "kind", "points", "E", "Em [lx]", "direct", "indirect", "Emin [lx]", "Emax [lx]", "U0", "Emin/Emax"
    );
    for g in grids {
        let (h, v) = g.statistics();
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
        for (label, st, split) in [("h", h, &g.horizontal), ("v", v, &g.vertical)] {
            s += &format!(
                "{:<name_width$}  {:<10}  {:>7}  {:>2}  {:>10.1}  {:>10.1}  {:>10.1}  {:>10.1}  {:>10.1}  {:>6.3}  {:>9.3}\n",
                g.name,
                g.kind,
                g.layout.points.len(),
                label,
                st.mean,
                mean(&split.direct),
                mean(&split.indirect),
                st.min,
                st.max,
                st.u0,
                st.min_over_max
            );
        }
    }
    s
}

/// Writes [`summary`] to `path`.
pub fn write_summary(path: &Path, grids: &[GridValues]) -> Result<()> {
    let text = summary(grids);
    super::write_atomic(path, |w| w.write_all(text.as_bytes()))
}
