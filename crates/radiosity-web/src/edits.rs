//! The viewer's JSON edits (docs/viewer.md), parsed and checked before the session sees them:
//! a material's reflectance or emission by the scene loader's own rules, and a profile's points
//! by the profile editor's. Apart from the HTTP handlers (api.rs) so that the fuzz target
//! `web_edit` (fuzz/) and the tests run the same code on raw bodies. An error is a message and a
//! hint, as the page shows them.

use crate::profile::{self, Kind, ProfileSpec};
use radiosity::scene::format::Bands;
use radiosity::scene::{self, MaterialProperty};
use serde::Deserialize;

/// A checked material edit: the material's name and its new values (at least one).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialChange {
    pub name: String,
    pub reflectance: Option<Vec<f64>>,
    pub emission: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialEdit {
    name: String,
    reflectance: Option<Bands>,
    emission: Option<Bands>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileEdit {
    kind: Kind,
    points: Vec<[f64; 2]>,
}

fn parse<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, (String, String)> {
    serde_json::from_slice(body).map_err(|e| {
        (
            format!("malformed JSON at line {}, column {}: {e}", e.line(), e.column()),
            "see docs/viewer.md for the request bodies".to_string(),
        )
    })
}

/// The material edit in `body` for a scene of `materials` with `bands` colour bands.
pub fn material(body: &[u8], materials: &[String], bands: usize) -> Result<MaterialChange, (String, String)> {
    let edit: MaterialEdit = parse(body)?;
    if !materials.contains(&edit.name) {
        return Err((
            format!("no material '{}'", edit.name),
            format!("the scene's materials: {}", materials.join(", ")),
        ));
    }
    // the scene loader's rules for each value
    let check = |property: MaterialProperty, value: Option<Bands>| {
        value
            .map(|v| scene::check_material(&edit.name, property, &v, bands))
            .transpose()
            .map_err(|e| (e.message, e.hint))
    };
    let reflectance = check(MaterialProperty::Reflectance, edit.reflectance)?;
    let emission = check(MaterialProperty::Emission, edit.emission)?;
    if reflectance.is_none() && emission.is_none() {
        return Err(("nothing to change".into(), "send reflectance and/or emission".into()));
    }
    Ok(MaterialChange {
        name: edit.name,
        reflectance,
        emission,
    })
}

/// The profile edit in `body`: its kind and points, checked (not yet fitted).
pub fn profile(body: &[u8]) -> Result<ProfileSpec, (String, String)> {
    let edit: ProfileEdit = parse(body)?;
    profile::check(edit.kind, &edit.points)
}

/// The fuzz target `web_edit` (fuzz/fuzz_targets/web_edit.rs): the first byte chooses a
/// material edit (even; a scene of three materials in three bands, or one band when its second
/// bit is set) or a profile edit (odd, fitted when it passes its check); the rest is the body.
#[doc(hidden)]
pub fn fuzz_edit(data: &[u8]) {
    let Some((&first, body)) = data.split_first() else {
        return;
    };
    if first & 1 == 0 {
        let materials = ["white".to_string(), "red".to_string(), "light".to_string()];
        let _ = material(body, &materials, if first & 2 == 0 { 3 } else { 1 });
    } else if let Ok(spec) = profile(body) {
        let _ = profile::fit(&spec);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MATERIALS: [&str; 2] = ["white", "light"];

    fn materials() -> Vec<String> {
        MATERIALS.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_material_edit_is_checked_by_the_loaders_rules() {
        let ok = material(br#"{"name": "white", "reflectance": [0.5, 0.6, 0.7]}"#, &materials(), 3).unwrap();
        assert_eq!(ok.reflectance, Some(vec![0.5, 0.6, 0.7]));
        assert_eq!(ok.emission, None);
        let err = |body: &[u8]| material(body, &materials(), 3).unwrap_err();
        assert!(err(br#"{"name": "blue", "reflectance": 0.5}"#)
            .0
            .contains("no material 'blue'"));
        assert!(err(br#"{"name": "white"}"#).0.contains("nothing to change"));
        assert!(err(br#"{"name": "white", "reflectance": 1.5}"#)
            .0
            .contains("reflectance"));
        assert!(err(br#"{"name": "white", "emission": 1e38}"#).1.contains("1e30"));
        assert!(err(br#"{"name": "white", "colour": 1}"#)
            .0
            .contains("malformed JSON at line 1"));
        assert!(err(b"{\"name\": ").0.contains("malformed JSON"));
    }

    #[test]
    fn a_profile_edit_needs_enough_points_inside_the_panel() {
        let points: Vec<String> = (0..8).map(|k| format!("[0.3, {}]", k as f64 / 8.0)).collect();
        let body = format!(r#"{{"kind": "revolution", "points": [{}]}}"#, points.join(", "));
        assert!(profile(body.as_bytes()).is_ok());
        assert!(profile(br#"{"kind": "revolution", "points": [[0.1, 0.1]]}"#).is_err());
        assert!(profile(br#"{"kind": "spiral", "points": []}"#)
            .unwrap_err()
            .0
            .contains("malformed JSON"));
    }

    /// Every file of the fuzz corpus and of the target's regressions, through the target.
    #[test]
    fn the_fuzz_corpus_runs_through_the_target() {
        let fuzz = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
        let mut n = 0;
        for folder in ["corpus", "regressions"] {
            let Ok(dir) = std::fs::read_dir(fuzz.join(folder).join("web_edit")) else {
                continue;
            };
            for f in dir {
                let path = f.unwrap().path();
                let data = std::fs::read(&path).unwrap();
                assert!(
                    std::panic::catch_unwind(|| fuzz_edit(&data)).is_ok(),
                    "{}",
                    path.display()
                );
                n += 1;
            }
        }
        assert!(n > 0, "no corpus for the fuzz target web_edit");
    }
    /// The seeded mutation smoke run of the target, as the core's targets get
    /// (`radiosity::testing::mutate`; key 13, after the core's 13 targets).
    #[test]
    fn a_seeded_mutation_smoke_run_of_the_target_never_panics() {
        let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/web_edit");
        let n = radiosity::testing::mutate::SMOKE_INPUTS;
        assert_eq!(
            radiosity::testing::mutate::smoke_run("web_edit", 13, &corpus, n, &fuzz_edit),
            Ok(n)
        );
    }
}
