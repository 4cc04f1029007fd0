//! The thermal stage for front ends (`radiosity thermal`, Python's `thermal`): a scene's or a
//! View3D file's thermal problem (surfaces, emissivities, boundaries, view factors), and the
//! View3D and EnergyPlus outputs of a finished matrix. The heat exchange itself is
//! `crate::thermal`; this file only gathers its inputs from the scene and checks them first.

use super::{note_warnings, surfaces};
use crate::error::Result;
use crate::formfactor;
use crate::progress::Progress;
use crate::scene::Scene;

/// The thermal problem of a scene (`radiosity thermal`, Python's `thermal`): every object's
/// facets (`viewfactor::Facets::from_surfaces`) with their material's emissivity and the
/// object's boundary condition, the view factors between them by `options` over the scene's
/// form-factor settings (facets cut into elements of `options.element_size`, else of the
/// scene's `meshing.element_size` if it gives one), and the scene's ambient; grouped by object. Objects without a boundary
/// condition, materials without an emissivity and a scene with no fixed temperature and no
/// ambient are refused before the factors are computed.
pub fn thermal_problem(
    scene: &Scene,
    options: &crate::viewfactor::ViewFactorOptions,
    progress: &dyn Progress,
) -> Result<(crate::thermal::ThermalProblem, formfactor::FormFactorStats)> {
    use crate::error::Error;
    use crate::thermal::ThermalProblem;
    // Step: the model is complete, before any work
    let t = &scene.thermal;
    let boundary = |i: usize| t.boundary.get(i).copied().flatten();
    let missing: Vec<String> = (0..scene.objects.len())
        .filter(|&i| boundary(i).is_none())
        .map(|i| format!("`{}` (objects[{i}])", scene.objects[i].name))
        .collect();
    if !missing.is_empty() {
        let more = missing.len().saturating_sub(4);
        return Err(Error::Invalid {
            message: format!(
                "{} {} no thermal boundary condition{}",
                missing[..missing.len().min(4)].join(", "),
                if missing.len() == 1 { "has" } else { "have" },
                if more > 0 { format!(" (and {more} more objects)") } else { String::new() }
            ),
            hint: "give every object one: `temperature` (K), `temperature_c` (°C), `heat_flux` (W/m²) or `adiabatic = true`"
                .into(),
        });
    }
    if t.ambient.is_none() && !(0..scene.objects.len()).any(|i| boundary(i).and_then(|b| b.temperature()).is_some()) {
        return Err(Error::Invalid {
            message: "no object has a fixed temperature and the scene has no ambient: the temperatures are not determined".into(),
            hint: "fix the temperature of at least one object (`temperature`, `temperature_c`), or set `thermal.ambient_temperature` for an open enclosure".into(),
        });
    }
    let surfaces = surfaces(scene)?;
    note_warnings(&surfaces, progress);
    let mut emissivity = Vec::with_capacity(surfaces.surfaces.len());
    for s in &surfaces.surfaces {
        let Some(e) = t.emissivity.get(s.material).cloned().flatten() else {
            let m = &scene.materials[s.material].name;
            return Err(Error::Invalid {
                message: format!(
                    "material `{m}` of object `{}` has no emissivity",
                    scene.objects[s.object].name
                ),
                hint: format!(
                    "add e.g. `emissivity = 0.9` to `materials.{m}` (a model file's own materials have none: use `materials = \"scene\"` on the object)"
                ),
            });
        };
        emissivity.push(e);
    }
    // Step: the facets' view factors, then the problem grouped by object
    let facets = crate::viewfactor::Facets::from_surfaces(&surfaces);
    let options = crate::viewfactor::ViewFactorOptions {
        element_size: options.element_size.or(scene.element_size),
        ..options.clone()
    };
    let (vf, stats) = options.compute(&facets, scene.form_factors.clone(), progress)?;
    let boundaries: Vec<crate::scene::Boundary> = surfaces
        .surfaces
        .iter()
        .map(|s| boundary(s.object).unwrap_or(crate::scene::Boundary::Adiabatic))
        .collect();
    // grey: each surface's one value; with bands, a grey material's value in every band
    let grey: Vec<f64> = emissivity.iter().map(|e| e[0]).collect();
    let problem = ThermalProblem::from_view_factors(&vf, &grey, &boundaries, t.ambient)?;
    let problem = if t.bands.is_empty() {
        problem
    } else {
        let per_band = emissivity
            .iter()
            .map(|e| {
                if e.len() == 1 {
                    vec![e[0]; t.bands.len() + 1]
                } else {
                    e.clone()
                }
            })
            .collect();
        problem.with_bands(&t.bands, per_band)?
    };
    let problem = problem.grouped(&facets.group, &facets.groups)?;
    Ok((problem, stats))
}

/// The thermal problem of a View3D file (`radiosity thermal FILE.vs3`): its radiating surfaces
/// with their emissivities, the view factors between them by `options` (obstructions block
/// them), grouped into the output surfaces the file combines; each output surface gets its
/// boundary condition by name from `boundaries` (one each: a name missing, unknown or given
/// twice is refused before the factors are computed), and `ambient` (K) opens the enclosure.
pub fn thermal_problem_vs3(
    vs3: &crate::io::view3d::Vs3,
    boundaries: &[(String, crate::scene::Boundary)],
    ambient: Option<f64>,
    options: &crate::viewfactor::ViewFactorOptions,
    progress: &dyn Progress,
) -> Result<(crate::thermal::ThermalProblem, formfactor::FormFactorStats)> {
    use crate::error::Error;
    let invalid = |message: String, hint: String| Error::Invalid { message, hint };
    // Step: one boundary condition per output surface, before any work
    let (group, names) = vs3.groups();
    let listed = || {
        let more = names.len().saturating_sub(8);
        let shown: Vec<&str> = names.iter().take(8).map(String::as_str).collect();
        format!(
            "the surfaces are {}{}",
            shown.join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        )
    };
    let mut given: Vec<Option<crate::scene::Boundary>> = vec![None; names.len()];
    for (name, b) in boundaries {
        let what = format!("surface `{name}`");
        if let Some((message, hint)) = b.problem(&what) {
            return Err(invalid(message, hint));
        }
        let mut found = false;
        for g in (0..names.len()).filter(|&g| &names[g] == name) {
            if given[g].is_some() {
                return Err(invalid(
                    format!("{what} has two boundary conditions"),
                    "give each surface one: --temperature, --heat-flux or --adiabatic".into(),
                ));
            }
            given[g] = Some(*b);
            found = true;
        }
        if !found {
            return Err(invalid(format!("no surface of the file is named `{name}`"), listed()));
        }
    }
    let missing: Vec<&str> = (0..names.len())
        .filter(|&g| given[g].is_none())
        .map(|g| names[g].as_str())
        .collect();
    if !missing.is_empty() {
        let more = missing.len().saturating_sub(4);
        return Err(invalid(
            format!(
                "surface(s) {}{} have no boundary condition",
                missing[..missing.len().min(4)].join(", "),
                if more > 0 {
                    format!(" (and {more} more)")
                } else {
                    String::new()
                }
            ),
            "give every surface one: --temperature NAME=K, --heat-flux NAME=W/m² or --adiabatic NAME".into(),
        ));
    }
    if ambient.is_none() && !given.iter().flatten().any(|b| b.temperature().is_some()) {
        return Err(invalid(
            "no surface has a fixed temperature and there is no ambient: the temperatures are not determined".into(),
            "fix the temperature of at least one surface (--temperature NAME=K), or give --ambient K for an open enclosure".into(),
        ));
    }
    // Step: the factors, then the problem grouped as the file combines
    let facets = crate::viewfactor::Facets::from_vs3(vs3);
    let (vf, stats) = options.compute(&facets, Default::default(), progress)?;
    let boundary: Vec<crate::scene::Boundary> = group
        .iter()
        .map(|&g| given[g as usize].unwrap_or(crate::scene::Boundary::Adiabatic))
        .collect();
    let problem = crate::thermal::ThermalProblem::from_view_factors(&vf, &vs3.emissivities(), &boundary, ambient)?
        .grouped(&group, &names)?;
    Ok((problem, stats))
}

/// Writes a finished view-factor matrix in one of View3D's users' formats (`format`): the
/// emissivities and controls from `vs3` when the matrix is its (grouped as it combines; 1
/// otherwise), script-F in place of F when the file asks for it (`emit = 1`), and the zone
/// name of an EnergyPlus object.
pub fn write_view3d_output(
    path: &std::path::Path,
    format: crate::io::view3d::output::View3dFormat,
    vf: &crate::viewfactor::ViewFactors,
    vs3: Option<&crate::io::view3d::Vs3>,
    zone: &str,
) -> Result<()> {
    use crate::io::view3d::output::{write_energyplus, write_view3d, SquareMatrix, View3dFormat};
    let geometric = |i: usize, out: &mut Vec<f64>| vf.row(i, out);
    let f = SquareMatrix {
        names: &vf.names,
        area: &vf.area,
        row: &geometric,
    };
    if format == View3dFormat::EnergyPlus {
        return write_energyplus(path, &f, zone);
    }
    let emissivity = match vs3 {
        Some(v) if v.groups().1.len() == vf.len() => v.group_emissivities(),
        Some(v) if v.radiating() == vf.len() => v.emissivities(),
        _ => vec![1.0; vf.len()],
    };
    let (encl, emit) = vs3.map_or((false, false), |v| (v.control.enclosure(), v.control.script_f()));
    if !emit {
        return write_view3d(path, &f, &emissivity, encl, false);
    }
    let x = crate::thermal::script_f_of(vf, &emissivity, encl)?;
    let exchange = |i: usize, out: &mut Vec<f64>| {
        out.clear();
        out.extend((0..x.len()).map(|j| x.get(i, j)));
    };
    let m = SquareMatrix {
        names: &x.names,
        area: &x.area,
        row: &exchange,
    };
    write_view3d(path, &m, &emissivity, encl, true)
}
