//! `radiosity viewfactors`: view-factor matrices for engineers, whole or in shards of rows
//! (`--rows`), and `radiosity viewfactors-merge`, which assembles the shards.

use crate::report::Bars;
use crate::{MergeArgs, ViewFactorArgs};
use radiosity::io::matrix::{write_matrix, MatrixFormat};
use radiosity::io::view3d::output::View3dFormat;
use radiosity::io::view3d::Vs3;
use radiosity::scene::FormFactorMethod;
use radiosity::viewfactor::{Facets, Finished, Shard, Summary};
use radiosity::Error;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub fn run(a: &ViewFactorArgs) -> Result<(), Error> {
    // Step: check arguments before any work
    let rows = a.rows.as_deref().map(parse_rows).transpose()?;
    let format = View3dFormat::choose(&a.output, a.format);
    if rows.is_some() {
        check_shard_args(a)?;
    } else if format.is_none() {
        MatrixFormat::from_path(&a.output)?;
    }
    check_threshold(a.matrix.threshold)?;
    let mut options = a.factors.options(a.matrix.enforce.clone())?;
    crate::check_threads(a.threads)?;
    if let Some(t) = a.threads {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(t).build_global();
    }

    // Step: facets from a mesh or a scene
    let inputs: Vec<&Path> = std::iter::once(&a.input)
        .chain(&a.matrix.labels)
        .map(|p| p.as_path())
        .collect();
    radiosity::io::inputs::check_outputs(&[&a.output], &inputs)?;
    let is_scene = a
        .input
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let vs3 = has_extension(&a.input, "vs3")
        .then(|| radiosity::io::view3d::read_vs3(&a.input))
        .transpose()?;
    let (facets, settings) = if let Some(v) = &vs3 {
        for w in v.warnings() {
            eprintln!("warning: {w}");
        }
        if a.matrix.enforce.is_empty() {
            options.corrections = radiosity::viewfactor::Correction::of_vs3(v);
        }
        (Facets::from_vs3(v), Default::default())
    } else if is_scene {
        let scene = radiosity::scene::load_with(&a.input, a.files.files())?;
        radiosity::io::inputs::check_scene_outputs(&[&a.output], None, &scene)?;
        (
            Facets::from_surfaces(&radiosity::pipeline::surfaces(&scene)?),
            scene.form_factors.clone(),
        )
    } else {
        let mesh = radiosity::io::mesh::read_mesh_with(&a.input, a.files.files())?;
        let named: Vec<&Path> = mesh.files.iter().map(PathBuf::as_path).collect();
        radiosity::io::inputs::check_outputs(&[&a.output], &named)?;
        (Facets::from_mesh(&mesh), Default::default())
    };
    let labels = match &a.matrix.labels {
        None => None,
        Some(p) => Some(read_labels(p, facets.rows())?),
    };
    for w in &facets.warnings {
        eprintln!("warning: {w}");
    }

    // Step: the facet matrix (or one shard of its rows)
    let bars = Arc::new(Bars::new(a.quiet));
    let stop = {
        let b = bars.clone();
        crate::interrupt::stop_with(move || b.cancel())
    };
    let started = std::time::Instant::now();
    if let Some((start, end)) = rows {
        let end = end.unwrap_or(facets.rows());
        if start > end || end > facets.rows() {
            return Err(Error::Invalid {
                message: format!("--rows {start}:{end} is not within the {} facets", facets.rows()),
                hint: format!("give --rows START:END with 0 <= START <= END <= {}", facets.rows()),
            });
        }
        let shard = options.compute_shard(&facets, settings, start..end, bars.as_ref())?;
        drop(stop);
        shard.write(&a.output)?;
        if !a.quiet {
            eprintln!(
                "  rows {start}:{end} of {} × {} view factors ({:?}) in {:.3}s: {} stored, {} facet pairs, {} rays",
                facets.rows(),
                facets.rows(),
                options.method,
                started.elapsed().as_secs_f64(),
                shard.data.len(),
                shard.meta.pairs,
                shard.meta.rays
            );
            eprintln!(
                "  wrote the shard {} (merge with `radiosity viewfactors-merge`)",
                a.output.display()
            );
        }
        return Ok(());
    }
    let (vf, stats) = options.compute(&facets, settings, bars.as_ref())?;
    let combine = vs3.as_ref().is_some_and(Vs3::combines);
    let grouping = grouping(&labels, a.matrix.groups || combine, &facets.group, &facets.groups);
    let done = radiosity::viewfactor::finish(vf, grouping, &options.corrections, !a.quiet);
    drop(stop);
    let what = format!(
        "({:?}{}) in {:.3}s: {} facet pairs, {} rays",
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
    let target = Target {
        path: &a.output,
        format,
        vs3: vs3.as_ref(),
        zone: a.zone.clone().unwrap_or_else(|| {
            a.input
                .file_stem()
                .map_or_else(|| "zone".into(), |s| s.to_string_lossy().into_owned())
        }),
    };
    write_finished(&done, &target, a.matrix.threshold, a.quiet, &what)
}

/// Where and how a finished matrix is written.
struct Target<'a> {
    path: &'a Path,
    /// View3D's or EnergyPlus' format; `None`: the matrix format of the extension.
    format: Option<View3dFormat>,
    vs3: Option<&'a Vs3>,
    zone: String,
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Writes a finished matrix (a signal now removes the unfinished file) and its summary.
fn write_finished(done: &Finished, target: &Target, threshold: f64, quiet: bool, what: &str) -> Result<(), Error> {
    let vf = &done.vf;
    let output = target.path;
    match target.format {
        Some(f) => radiosity::pipeline::write_view3d_output(output, f, vf, target.vs3, &target.zone)?,
        None => write_matrix(output, &vf.names, threshold, &|i, buf| vf.sparse_row(i, buf))?,
    }
    if !quiet {
        eprintln!("  {} × {} view factors {what}", vf.len(), vf.len());
        if let Some(b) = &done.before {
            print_summary("as computed", b);
        }
        if let (Some(c), Some(after)) = (done.change, &done.after) {
            print_summary("after --enforce", after);
            eprintln!("  largest change of a factor: {c:.3e}");
        }
        eprintln!("  wrote {}", output.display());
    }
    Ok(())
}

/// `radiosity viewfactors-merge`: shards into the whole matrix, then groups and corrections.
pub fn merge(a: &MergeArgs) -> Result<(), Error> {
    // Step: check arguments before any work
    MatrixFormat::from_path(&a.output)?;
    check_threshold(a.matrix.threshold)?;
    let inputs: Vec<&Path> = a.shards.iter().chain(&a.matrix.labels).map(|p| p.as_path()).collect();
    radiosity::io::inputs::check_outputs(&[&a.output], &inputs)?;
    // Step: read and check every shard, then merge
    let started = std::time::Instant::now();
    let mut shards = Vec::with_capacity(a.shards.len());
    for p in &a.shards {
        shards.push((p.display().to_string(), Shard::read(p)?));
    }
    let merged = radiosity::viewfactor::merge(shards)?;
    let labels = match &a.matrix.labels {
        None => None,
        Some(p) => Some(read_labels(p, merged.vf.len())?),
    };
    let grouping = grouping(&labels, a.matrix.groups, &merged.group, &merged.groups);
    let done = radiosity::viewfactor::finish(merged.vf, grouping, &a.matrix.enforce, !a.quiet);
    let what = format!(
        "merged from {} shard(s) in {:.3}s (computing them took {:.3}s: {} facet pairs, {} rays)",
        a.shards.len(),
        started.elapsed().as_secs_f64(),
        merged.stats.seconds,
        merged.stats.pairs,
        merged.stats.rays
    );
    let target = Target {
        path: &a.output,
        format: None,
        vs3: None,
        zone: String::new(),
    };
    write_finished(&done, &target, a.matrix.threshold, a.quiet, &what)
}

/// The groups to sum into: the labels' when given, else the facets' own with --groups.
fn grouping<'a>(
    labels: &'a Option<(Vec<u32>, Vec<String>)>,
    groups: bool,
    group: &'a [u32],
    names: &'a [String],
) -> Option<(&'a [u32], &'a [String])> {
    match labels {
        Some((group, groups)) => Some((&group[..], &groups[..])),
        None => groups.then_some((group, names)),
    }
}

fn check_threshold(threshold: f64) -> Result<(), Error> {
    if !(threshold >= 0.0 && threshold.is_finite()) {
        return Err(Error::Invalid {
            message: format!("--threshold {threshold} is not a non-negative number"),
            hint: "e.g. --threshold 1e-6".into(),
        });
    }
    Ok(())
}

/// `--rows START:END` (END may be left out: to the last facet).
fn parse_rows(text: &str) -> Result<(usize, Option<usize>), Error> {
    let bad = || Error::Invalid {
        message: format!("--rows {text} is not a row range"),
        hint: "give --rows START:END, e.g. --rows 0:1000 (rows START to END - 1, from 0); END may be left out".into(),
    };
    let (s, e) = text.split_once(':').ok_or_else(bad)?;
    let start = s.trim().parse::<usize>().map_err(|_| bad())?;
    let end = match e.trim() {
        "" => None,
        e => Some(e.parse::<usize>().map_err(|_| bad())?),
    };
    Ok((start, end))
}

/// With `--rows`: a shard is written (.npz); grouping, corrections and the threshold belong to
/// the merge.
fn check_shard_args(a: &ViewFactorArgs) -> Result<(), Error> {
    let is_npz = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"));
    if !is_npz {
        return Err(Error::Invalid {
            message: format!("--rows writes a shard (.npz), not '{}'", a.output.display()),
            hint: "name the output e.g. -o rows-0.npz, then merge the shards with `radiosity viewfactors-merge`".into(),
        });
    }
    let later = [
        ("--format", a.format.is_some()),
        ("--groups", a.matrix.groups),
        ("--labels", a.matrix.labels.is_some()),
        ("--enforce", !a.matrix.enforce.is_empty()),
        ("--threshold", a.matrix.threshold != 0.0),
    ];
    if let Some((flag, _)) = later.iter().find(|(_, given)| *given) {
        return Err(Error::Invalid {
            message: format!("{flag} does not apply to --rows: a shard holds its rows as computed"),
            hint: format!("give {flag} to `radiosity viewfactors-merge`, which runs it after the merge"),
        });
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
fn read_labels(path: &Path, faces: usize) -> Result<(Vec<u32>, Vec<String>), Error> {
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
