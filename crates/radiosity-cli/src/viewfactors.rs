//! `radiosity viewfactors`: view-factor matrices for engineers.

use crate::report::Bars;
use crate::ViewFactorArgs;
use radiosity::io::matrix::{write_matrix, MatrixFormat};
use radiosity::scene::FormFactorMethod;
use radiosity::viewfactor::{Facets, Summary};
use radiosity::Error;
use std::sync::Arc;

pub fn run(a: &ViewFactorArgs) -> Result<(), Error> {
    // Step: check arguments before any work
    MatrixFormat::from_path(&a.output)?;
    let invalid = |message: String, hint: &str| Error::Invalid {
        message,
        hint: hint.into(),
    };
    if !(a.threshold >= 0.0 && a.threshold.is_finite()) {
        return Err(invalid(
            format!("--threshold {} is not a non-negative number", a.threshold),
            "e.g. --threshold 1e-6",
        ));
    }
    let options = a.factors.options(a.enforce.clone())?;
    crate::check_threads(a.threads)?;
    if let Some(t) = a.threads {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }

    // Step: facets from a mesh or a scene
    let inputs: Vec<&std::path::Path> = std::iter::once(&a.input)
        .chain(&a.labels)
        .map(|p| p.as_path())
        .collect();
    radiosity::io::inputs::check_outputs(&[&a.output], &inputs)?;
    let is_scene = a
        .input
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let (facets, settings) = if is_scene {
        let scene = radiosity::scene::load_with(&a.input, a.files.files())?;
        crate::formats::check_outputs(&[&a.output], None, &scene)?;
        (
            Facets::from_surfaces(&radiosity::pipeline::surfaces(&scene)?),
            scene.form_factors.clone(),
        )
    } else {
        let mesh = radiosity::io::mesh::read_mesh_with(&a.input, a.files.files())?;
        (Facets::from_mesh(&mesh), Default::default())
    };
    let labels = match &a.labels {
        None => None,
        Some(p) => Some(read_labels(p, facets.len())?),
    };
    for w in &facets.warnings {
        eprintln!("warning: {w}");
    }

    // Step: the facet matrix, then groups and corrections
    let bars = Arc::new(Bars::new(a.quiet));
    let stop = {
        let b = bars.clone();
        crate::interrupt::stop_with(move || b.cancel())
    };
    let started = std::time::Instant::now();
    let (mut vf, stats) = options.compute(&facets, settings, bars.as_ref())?;
    if let Some((group, groups)) = &labels {
        vf = vf.grouped(group, groups);
    } else if a.groups {
        vf = vf.grouped(&facets.group, &facets.groups);
    }
    let before = if a.quiet && a.enforce.is_empty() {
        None
    } else {
        Some(vf.summary())
    };
    let change = options.correct(&mut vf);
    let after = if change.is_some() && !a.quiet {
        Some(vf.summary())
    } else {
        None
    };

    // Step: stream the rows to the output (a signal now removes the unfinished file)
    drop(stop);
    let m = &vf;
    write_matrix(&a.output, &vf.names, a.threshold, &|i, buf| m.row(i, buf))?;
    if !a.quiet {
        eprintln!(
            "  {} × {} view factors ({:?}{}) in {:.3}s: {} facet pairs, {} rays",
            vf.len(),
            vf.len(),
            options.method,
            if a.factors.no_obstruction {
                String::from(", no obstruction")
            } else if matches!(options.method, FormFactorMethod::Analytic | FormFactorMethod::Exact) {
                format!(", visibility {}", options.effective_visibility().as_str())
            } else {
                String::new()
            },
            started.elapsed().as_secs_f64(),
            stats.pairs,
            stats.rays
        );
        if let Some(b) = &before {
            print_summary("as computed", b);
        }
        if let (Some(c), Some(after)) = (change, &after) {
            print_summary("after --enforce", after);
            eprintln!("  largest change of a factor: {c:.3e}");
        }
        eprintln!("  wrote {}", a.output.display());
    }
    Ok(())
}

fn print_summary(label: &str, s: &Summary) {
    eprintln!(
        "  {label:<16} row sums min {:.6} mean {:.6} max {:.6}; reciprocity error {:.2e}",
        s.row_sum_min, s.row_sum_mean, s.row_sum_max, s.reciprocity_error
    );
}

/// A label per face, one per line; faces with the same label form one group.
fn read_labels(path: &std::path::Path, faces: usize) -> Result<(Vec<u32>, Vec<String>), Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: format!("cannot read the label file: {e}"),
        source: Some(e),
    })?;
    let lines: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    if lines.len() != faces {
        return Err(Error::Io {
            path: path.to_path_buf(),
            message: format!("{} labels for {faces} faces", lines.len()),
            source: None,
        });
    }
    let mut groups: Vec<String> = Vec::new();
    let group = lines
        .iter()
        .map(|l| match groups.iter().position(|g| g == l) {
            Some(k) => k as u32,
            None => {
                groups.push(l.to_string());
                groups.len() as u32 - 1
            }
        })
        .collect();
    Ok((group, groups))
}
