//! Validation of the scene-wide settings: `meshing` (element size, adaptive subdivision),
//! `form_factors`, `solver`, `hierarchical` and `render`. Every default, and every hint that
//! names one, comes from the settings type's `Default`.

use super::{place, Cx, Seg};
use crate::error::SceneError;
use crate::scene::format::{FormFactorsFile, HierarchicalFile, MeshingFile, RenderFile, SolverFile};
use crate::scene::{count_problem, HierarchicalSettings};
use crate::scene::{AdaptiveSettings, FormFactorSettings, RenderSettings, SolverSettings};

impl Cx<'_> {
    /// The `[form_factors]` table, with the defaults of [`FormFactorSettings`].
    pub(super) fn form_factors(&self, ff: &FormFactorsFile) -> Result<FormFactorSettings, SceneError> {
        let defaults = FormFactorSettings::default();
        Ok(FormFactorSettings {
            method: ff.method.unwrap_or(defaults.method),
            visibility_rays: self
                .count(
                    &path!["form_factors", "visibility_rays"],
                    FormFactorSettings::MAX_VISIBILITY_RAYS,
                    ff.visibility_rays.map(u64::from),
                    &format!(
                        "the number of shadow rays per element pair; {} if omitted",
                        defaults.visibility_rays
                    ),
                )?
                .map_or(defaults.visibility_rays, |v| v as u32),
            visibility: ff.visibility.unwrap_or(defaults.visibility),
            obstruction: ff.obstruction.unwrap_or(defaults.obstruction),
            hemicube_resolution: match ff.hemicube_resolution {
                Some(r) if !FormFactorSettings::valid_hemicube_resolution(r) => {
                    return Err(self.at(
                        &path!["form_factors", "hemicube_resolution"],
                        format!(
                            "`form_factors.hemicube_resolution` = {r} must be an even number from 2 to {}",
                            FormFactorSettings::MAX_HEMICUBE_RESOLUTION
                        ),
                        format!(
                            "pixels along the hemicube's top face (the side faces are half as tall); {} if omitted",
                            defaults.hemicube_resolution
                        ),
                    ))
                }
                Some(r) => r,
                None => defaults.hemicube_resolution,
            },
            hemicube_rotate: ff.hemicube_rotate.unwrap_or(defaults.hemicube_rotate),
            hemisphere_rays: self
                .count(
                    &path!["form_factors", "hemisphere_rays"],
                    FormFactorSettings::MAX_HEMISPHERE_RAYS,
                    ff.hemisphere_rays.map(u64::from),
                    &format!(
                        "rays per element for the hemisphere method; {} if omitted",
                        defaults.hemisphere_rays
                    ),
                )?
                .map_or(defaults.hemisphere_rays, |v| v as u32),
            monte_carlo_samples: self
                .count(
                    &path!["form_factors", "monte_carlo_samples"],
                    FormFactorSettings::MAX_VISIBILITY_RAYS,
                    ff.monte_carlo_samples.map(u64::from),
                    &format!(
                        "point pairs per element pair for the monte-carlo method; {} if omitted",
                        defaults.monte_carlo_samples
                    ),
                )?
                .map_or(defaults.monte_carlo_samples, |v| v as u32),
            quadrature: defaults.quadrature,
            seed: ff.seed.unwrap_or(defaults.seed),
        })
    }

    /// The `[solver]` table, with the defaults of [`SolverSettings`].
    pub(super) fn solver(&self, s: &SolverFile) -> Result<SolverSettings, SceneError> {
        let defaults = SolverSettings::default();
        if let Some(t) = s.tolerance {
            if t.is_nan() || t <= 0.0 {
                return Err(self.at(
                    &path!["solver", "tolerance"],
                    format!("solver `tolerance` must be positive, not {t}"),
                    format!(
                        "the iteration stops when the residual falls below `tolerance`; e.g. {:e} \
                         (the default)",
                        defaults.tolerance
                    ),
                ));
            }
        }
        let max_iterations = self.at_least_one(
            &path!["solver", "max_iterations"],
            s.max_iterations,
            "the iteration cap; leave it out for the method's own default",
        )?;
        let memory_budget_mib = self.at_least_one(
            &path!["solver", "memory_budget_mib"],
            s.memory_budget_mib,
            &format!(
                "the memory a solve may use for its form factors, in MiB; {} if omitted",
                defaults.memory_budget_mib
            ),
        )?;
        if let Some(w) = s.relaxation {
            if !(w > 0.0 && w < 2.0) {
                return Err(self.at(
                    &path!["solver", "relaxation"],
                    format!("solver `relaxation` = {w} is outside (0, 2)"),
                    "over-relaxation converges only for 0 < ω < 2; 1 is the plain method, 1.1–1.3 is often faster",
                ));
            }
        }
        Ok(SolverSettings {
            relaxation: s.relaxation.unwrap_or(defaults.relaxation),
            method: s.method.unwrap_or(defaults.method),
            tolerance: s.tolerance.unwrap_or(defaults.tolerance),
            max_iterations: max_iterations.or(defaults.max_iterations),
            memory_budget_mib: memory_budget_mib.unwrap_or(defaults.memory_budget_mib),
        })
    }

    /// The `[hierarchical]` table, with the defaults of [`HierarchicalSettings`].
    pub(super) fn hierarchical(&self, h: &HierarchicalFile) -> Result<HierarchicalSettings, SceneError> {
        let defaults = HierarchicalSettings::default();
        for (key, v) in [("tolerance", h.tolerance), ("root_size", h.root_size)] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(self.at(
                        &path!["hierarchical", key],
                        format!("hierarchical `{key}` must be a positive number, not {v}"),
                        if key == "tolerance" {
                            format!(
                                "the largest error one link may bring to its receiver, relative to its radiosity; \
                                 e.g. {} (the default)",
                                defaults.tolerance
                            )
                        } else {
                            "the largest edge of a root patch, in scene units; leave it out for 8 × the element size"
                                .to_string()
                        },
                    ));
                }
            }
        }
        Ok(HierarchicalSettings {
            tolerance: h.tolerance.unwrap_or(defaults.tolerance),
            root_size: h.root_size.or(defaults.root_size),
            visibility_rays: self
                .count(
                    &path!["hierarchical", "visibility_rays"],
                    HierarchicalSettings::MAX_VISIBILITY_RAYS,
                    h.visibility_rays.map(u64::from),
                    &format!("visibility rays per link; {} if omitted", defaults.visibility_rays),
                )?
                .map_or(defaults.visibility_rays, |v| v as u32),
            refinements: self
                .count(
                    &path!["hierarchical", "refinements"],
                    HierarchicalSettings::MAX_REFINEMENTS,
                    h.refinements.map(u64::from),
                    &format!("refinement passes; {} if omitted", defaults.refinements),
                )?
                .map_or(defaults.refinements, |v| v as u32),
            clusters: h.clusters.or(defaults.clusters),
        })
    }

    /// Adaptive subdivision (`meshing.adaptive_levels`, `meshing.adaptive_threshold`), with the
    /// defaults of [`AdaptiveSettings`].
    pub(super) fn adaptive(&self, meshing: &MeshingFile) -> Result<AdaptiveSettings, SceneError> {
        let defaults = AdaptiveSettings::default();
        Ok(AdaptiveSettings {
            levels: match meshing.adaptive_levels {
                Some(l) if l > 6 => {
                    return Err(self.at(
                        &path!["meshing", "adaptive_levels"],
                        format!("`meshing.adaptive_levels` = {l} is more than 6"),
                        "each level can quadruple the marked elements; 1–3 is usual",
                    ))
                }
                Some(l) => l,
                None => defaults.levels,
            },
            threshold: match meshing.adaptive_threshold {
                Some(t) if !(t > 0.0 && t.is_finite()) => {
                    return Err(self.at(
                        &path!["meshing", "adaptive_threshold"],
                        format!("`meshing.adaptive_threshold` must be a positive number, not {t}"),
                        format!(
                            "the relative change across an element that gets it cut, e.g. {} (the default)",
                            defaults.threshold
                        ),
                    ))
                }
                Some(t) => t,
                None => defaults.threshold,
            },
        })
    }

    /// The `[render]` table, with the defaults of [`RenderSettings`].
    pub(super) fn render(&self, r: &RenderFile) -> Result<RenderSettings, SceneError> {
        let defaults = RenderSettings::default();
        Ok(RenderSettings {
            mode: r.mode.unwrap_or(defaults.mode),
            samples_per_pixel: self
                .count(
                    &path!["render", "samples_per_pixel"],
                    RenderSettings::MAX_SAMPLES,
                    r.samples_per_pixel.map(u64::from),
                    &format!("camera rays per pixel; {} if omitted", defaults.samples_per_pixel),
                )?
                .map_or(defaults.samples_per_pixel, |v| v as u32),
            exposure: r.exposure.unwrap_or(defaults.exposure),
            tone_mapping: r.tone_mapping.unwrap_or(defaults.tone_mapping),
            gather_rays: self
                .count(
                    &path!["render", "gather_rays"],
                    RenderSettings::MAX_SAMPLES,
                    r.gather_rays.map(u64::from),
                    &format!(
                        "hemisphere rays per camera sample in gather mode; {} if omitted",
                        defaults.gather_rays
                    ),
                )?
                .map_or(defaults.gather_rays, |v| v as u32),
            edge_samples: match r.edge_samples {
                Some(0) => 0,
                e => self
                    .count(
                        &path!["render", "edge_samples"],
                        RenderSettings::MAX_SAMPLES,
                        e.map(u64::from),
                        &format!(
                            "extra camera rays for a pixel an edge crosses, 0 for none; {} if omitted",
                            defaults.edge_samples
                        ),
                    )?
                    .map_or(defaults.edge_samples, |v| v as u32),
            },
            crease_angle: match r.crease_angle {
                Some(a) if RenderSettings::crease_angle_error(a).is_some() => {
                    return Err(self.at(
                        &path!["render", "crease_angle"],
                        format!("render `crease_angle` = {a} is outside [0, 180]"),
                        format!(
                            "the angle in degrees below which facets of one object are shaded smooth; 0 shades them flat; {} if omitted",
                            defaults.crease_angle
                        ),
                    ))
                }
                a => a.unwrap_or(defaults.crease_angle),
            },
            // `mode = "direct"` asked for keeps it for any number of luminaires
            direct_any_objects: r.mode == Some(crate::scene::RenderMode::Direct),
        })
    }

    /// A count that must be from 1 to `max` when given ([`count_problem`]); the hint says what
    /// it means and, over the bound, that the work grows with it.
    fn count(&self, path: &[Seg], max: u32, value: Option<u64>, meaning: &str) -> Result<Option<u64>, SceneError> {
        match value.and_then(|v| count_problem(&place(path), v, max as u64).map(|m| (v, m))) {
            Some((v, message)) => {
                let hint = if v == 0 {
                    meaning.to_string()
                } else {
                    format!("{meaning}; the work grows with it, so it takes at most {max}")
                };
                Err(self.at(path, message, hint))
            }
            None => Ok(value),
        }
    }

    /// A count that must be at least 1 when given.
    fn at_least_one(&self, path: &[Seg], value: Option<u64>, meaning: &str) -> Result<Option<u64>, SceneError> {
        match value {
            Some(0) => Err(self.at(path, format!("{} must be at least 1", place(path)), meaning.to_string())),
            v => Ok(v),
        }
    }

    pub(super) fn element_size(&self, path: &[Seg], size: f64) -> Result<f64, SceneError> {
        if size > 0.0 && size.is_finite() {
            Ok(size)
        } else {
            Err(self.at(
                path,
                format!("{} must be a positive length, not {size}", place(path)),
                "`element_size` is the largest element edge in scene units (e.g. 0.1 for a \
                 room measured in metres); leave it out for 1/20 of the scene's size",
            ))
        }
    }
}
