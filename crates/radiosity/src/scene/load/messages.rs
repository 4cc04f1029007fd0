//! Messages: TOML syntax errors, serde's errors turned into located ones with hints (the key
//! path of a span, "did you mean", an example value), and the formatting of numbers and points.

use super::{generators, place, Cx, Seg, DOCS};
use crate::error::SceneError;
use glam::DVec3;
use std::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The hint for `objects` given as something other than a list of tables.
const OBJECTS_HINT: &str = "write each object under its own `[[objects]]` header (double brackets), or as \
                            `objects = [{ type = \"polygon\", … }, …]`";

impl Cx<'_> {
    /// The key path of the key or value whose span is exactly `target`, deepest first, and
    /// whether it is the key.
    fn find_span(&self, target: &Range<usize>) -> Option<(Vec<Seg>, bool)> {
        fn in_table(t: &DeTable<'_>, target: &Range<usize>, path: &mut Vec<Seg>) -> Option<(Vec<Seg>, bool)> {
            for (k, v) in t.iter() {
                path.push(Seg::Key(k.get_ref().to_string()));
                if k.span() == *target {
                    return Some((path.clone(), true));
                }
                if let Some(found) = in_value(v, target, path) {
                    return Some(found);
                }
                path.pop();
            }
            None
        }
        fn in_value(v: &Spanned<DeValue<'_>>, target: &Range<usize>, path: &mut Vec<Seg>) -> Option<(Vec<Seg>, bool)> {
            match v.get_ref() {
                DeValue::Table(t) => {
                    if let Some(found) = in_table(t, target, path) {
                        return Some(found);
                    }
                }
                DeValue::Array(a) => {
                    for (i, item) in a.iter().enumerate() {
                        path.push(Seg::Index(i));
                        if let Some(found) = in_value(item, target, path) {
                            return Some(found);
                        }
                        path.pop();
                    }
                }
                _ => {}
            }
            if v.span() == *target {
                Some((path.clone(), false))
            } else {
                None
            }
        }
        in_table(self.doc.get_ref(), target, &mut Vec::new())
    }

    pub(super) fn serde_error(&self, e: &toml::de::Error) -> SceneError {
        let msg = e.message();
        let (path, _is_key) = e.span().and_then(|s| self.find_span(&s)).unwrap_or_default();
        let span = e.span().unwrap_or_else(|| self.root_span());
        let names = backticked(msg);
        let last_key = path.iter().rev().find_map(|s| match s {
            Seg::Key(k) => Some(k.as_str()),
            Seg::Index(_) => None,
        });
        let example_hint = |key: Option<&str>| match key.and_then(example) {
            Some(ex) => format!("for example `{} = {ex}`; see {DOCS}", key.unwrap_or_default()),
            None => format!("see {DOCS} for the type of every key"),
        };
        let table_hint = || {
            if path.first() == Some(&Seg::from("materials")) && path.len() == 2 {
                "each entry of `[materials]` is a material, e.g. `white = { reflectance = 0.7 }`; \
                 keys written after a `[table]` header belong to that table"
                    .to_string()
            } else {
                format!(
                    "this must be a table; keys written after a `[table]` header belong to that \
                     table, so put top-level keys before the first header; see {DOCS}"
                )
            }
        };

        if msg.starts_with("unknown field `") && !names.is_empty() {
            return self.unknown_key(span, &path, &names);
        }
        if msg.starts_with("unknown variant `") && !names.is_empty() {
            return self.unknown_value(span, &path, &names);
        }
        if msg.starts_with("missing field `") && !names.is_empty() {
            return self.missing_key(span, &path, names[0]);
        }
        if let Some(rest) = msg.strip_prefix("invalid type: ") {
            let (found, expected) = split_expected(rest);
            let expected = friendly_expected(expected);
            let hint = if expected == "a table" {
                table_hint()
            } else if path == [Seg::from("objects")] {
                OBJECTS_HINT.to_string()
            } else {
                example_hint(last_key)
            };
            return self.error(
                span,
                format!(
                    "wrong type for {}: found {}, expected {expected}",
                    place(&path),
                    friendly_found(found),
                ),
                hint,
            );
        }
        if msg == "wanted string or table" {
            // toml's message for an enum given something other than a name
            return self.error(
                span,
                format!("wrong type for {}: expected a name in quotes", place(&path)),
                example_hint(last_key),
            );
        }
        if let Some(rest) = msg.strip_prefix("invalid value: ") {
            let (found, expected) = split_expected(rest);
            return self.error(
                span,
                format!(
                    "invalid value for {}: found {}, expected {}",
                    place(&path),
                    friendly_found(found),
                    friendly_expected(expected)
                ),
                example_hint(last_key),
            );
        }
        if let Some(rest) = msg.strip_prefix("invalid length ") {
            let (found, expected) = split_expected(rest);
            return self.error(
                span,
                format!(
                    "wrong number of values in {}: found {found}, expected {}",
                    place(&path),
                    friendly_expected(expected)
                ),
                example_hint(last_key),
            );
        }
        let message = if path.is_empty() {
            msg.to_string()
        } else {
            format!("{}: {msg}", place(&path))
        };
        self.error(span, message, example_hint(last_key))
    }

    /// serde's "unknown variant" error, `names` the backticked words of its message (the value,
    /// then the values allowed): the values allowed and "did you mean".
    fn unknown_value(&self, span: Range<usize>, path: &[Seg], names: &[&str]) -> SceneError {
        let unknown = names[0];
        let allowed = &names[1..];
        let list = allowed.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        let hint = match closest(unknown, allowed.iter().copied()) {
            Some(c) => format!("did you mean `{c}`? The possible values are {list}"),
            None => format!("the possible values are {list}"),
        };
        self.error(span, format!("unknown value \"{unknown}\" for {}", place(path)), hint)
    }

    /// serde's "missing field" error for `key` in the table at `path`, with an example value.
    fn missing_key(&self, span: Range<usize>, path: &[Seg], key: &str) -> SceneError {
        let hint = if path.is_empty() && key == "camera" {
            "add a `[camera]` table with `eye`, `look_at`, `fov` and `resolution`".to_string()
        } else {
            match example(key) {
                Some(ex) => format!("add `{key} = {ex}` to {}; see {DOCS}", place(path)),
                None => format!("add `{key}` to {}; see {DOCS}", place(path)),
            }
        };
        let message = if path.is_empty() && key == "camera" {
            "missing required table `[camera]`".to_string()
        } else {
            format!("missing required key `{key}` in {}", place(path))
        };
        self.error(span, message, hint)
    }

    /// serde's "unknown field" error, `names` the backticked words of its message (the key, then
    /// the keys allowed): the table it is in, the keys allowed there, and "did you mean".
    fn unknown_key(&self, span: Range<usize>, path: &[Seg], names: &[&str]) -> SceneError {
        let unknown = names[0];
        let table = if path.is_empty() { path } else { &path[..path.len() - 1] };
        let allowed = &names[1..];
        let list = allowed.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
        let what = if table.is_empty() { "top-level key" } else { "key" };
        const TOP_LEVEL: [&str; 9] = [
            "version",
            "camera",
            "materials",
            "objects",
            "meshing",
            "form_factors",
            "solver",
            "hierarchical",
            "render",
        ];
        let hint = match closest(unknown, allowed.iter().copied()) {
            None if !table.is_empty() && TOP_LEVEL.contains(&unknown) => format!(
                "`{unknown}` is a top-level key, but keys written after a `[table]` header \
                 belong to that table: move it before the first header (or write \
                 `[{unknown}]` / `[[{unknown}]]` as a header of its own)"
            ),
            Some(c) => format!("did you mean `{c}`? The keys allowed in {} are {list}", place(table)),
            None if allowed.is_empty() => format!("{} takes no keys", place(table)),
            None => format!("the keys allowed in {} are {list}", place(table)),
        };
        self.error(span, format!("unknown {what} `{unknown}` in {}", place(table)), hint)
    }
}

pub(super) fn syntax_error(text: &str, file: &str, e: &toml::de::Error) -> SceneError {
    let msg = e.message();
    let hint = if msg.contains("duplicate key") {
        "each key may appear only once in a table (and each [table] header only once); remove \
         or rename one of them"
    } else {
        "check the TOML syntax here: strings need quotes, lists need [ ], a key and its value \
         are written `key = value`, and each table starts with a [name] header"
    };
    match e.span() {
        Some(span) => SceneError::at_span(
            file,
            text,
            span,
            format!("TOML syntax error: {msg}"),
            Some(hint.to_string()),
        ),
        None => SceneError {
            source_text: Some(text.to_string()),
            ..SceneError::file_level(file, format!("TOML syntax error: {msg}"), Some(hint.to_string()))
        },
    }
}

/// The words between pairs of backticks.
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Splits "X, expected Y" at the last ", expected ".
fn split_expected(rest: &str) -> (&str, &str) {
    match rest.rfind(", expected ") {
        Some(i) => (&rest[..i], &rest[i + ", expected ".len()..]),
        None => (rest, "another type"),
    }
}

fn friendly_found(found: &str) -> String {
    match found {
        "map" => "a table".to_string(),
        "sequence" => "a list".to_string(),
        f => f.to_string(),
    }
}

fn friendly_expected(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".to_string(),
        "u32" => "a whole number from 0 to 4294967295".to_string(),
        "u64" => "a whole number, 0 or more".to_string(),
        "a boolean" => "true or false".to_string(),
        "a sequence" => "a list [ … ]".to_string(),
        "a map" => "a table".to_string(),
        e if e.starts_with("struct ") => "a table".to_string(),
        e if e.starts_with("enum ") => "one of the names listed in the documentation (a string)".to_string(),
        e => match e.strip_prefix("an array of length ") {
            Some(n) => format!("a list of {n} values"),
            None => e.to_string(),
        },
    }
}

/// An example value for a key, for hints.
pub(super) fn example(key: &str) -> Option<&'static str> {
    Some(match key {
        "version" => "1",
        "eye" => "[0, 1, 5]",
        "look_at" => "[0, 1, 0]",
        "up" => "[0, 1, 0]",
        "fov" => "45",
        "resolution" => "[512, 512]",
        "reflectance" => "[0.7, 0.7, 0.7]",
        "emission" => "[10, 10, 10]",
        "radiance" => "[3, 3, 3]",
        "two_sided" => "true",
        "name" => "\"floor\"",
        "type" => "\"polygon\"",
        "material" => "\"white\"",
        "vertices" => "[[0, 0, 0], [1, 0, 0], [1, 0, -1], [0, 0, -1]]",
        "min" => "[0, 0, 0]",
        "max" => "[1, 1, 1]",
        "inward" => "true",
        "file" => "\"model.obj\"",
        "element_size" => "0.1",
        "transform" => "{ translate = [0, 1, 0] }",
        "scale" => "2",
        "rotate" => "{ axis = [0, 1, 0], degrees = 90 }",
        "axis" => "[0, 1, 0]",
        "degrees" => "90",
        "translate" => "[0, 1, 0]",
        "visibility_rays" => "16",
        "obstruction" => "false",
        "hemicube_resolution" => "128",
        "hemicube_rotate" => "true",
        "hemisphere_rays" => "1024",
        "monte_carlo_samples" => "64",
        "seed" => "0",
        "tolerance" => "1e-6",
        "max_iterations" => "10000",
        "memory_budget_mib" => "2048",
        "relaxation" => "1.2",
        "mode" => "\"direct\"",
        "samples_per_pixel" => "4",
        "exposure" => "0.0",
        "tone_mapping" => "\"clamp\"",
        "gather_rays" => "16",
        "edge_samples" => "16",
        "crease_angle" => "60",
        "shape" => "\"sphere\"",
        "f" => "\"x^2 + y^2 + z^2 - 1\"",
        "center" => "[0, 0, 0]",
        "parts" => "[{ shape = \"sphere\", radius = 0.5 }, { shape = \"sphere\", center = [0.8, 0, 0], radius = 0.4 }]",
        "blend_radius" => "0.2",
        "bounds" => "[[-1, -1, -1], [1, 1, 1]]",
        "operation" => "\"difference\"",
        "objects" => "[{ type = \"box\", min = [0, 0, 0], max = [1, 1, 1] }, { type = \"implicit\", shape = \"sphere\", center = [1, 1, 1], radius = 0.5 }]",
        _ => return generators::example(key),
    })
}

/// The candidate most like `word`, ignoring case, if it is close: at most one edit (insertion,
/// deletion, substitution or swap of neighbours) per three letters, or a Jaro–Winkler similarity
/// of 0.8 or more.
pub(super) fn closest<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>) -> Option<&'c str> {
    let w = word.to_lowercase();
    candidates
        .into_iter()
        .filter_map(|c| {
            let lc = c.to_lowercase();
            let edits = strsim::damerau_levenshtein(&w, &lc);
            let similarity = strsim::jaro_winkler(&w, &lc);
            let close = edits <= (lc.chars().count() / 3).max(1) || similarity >= 0.8;
            close.then_some((edits, similarity, c))
        })
        .min_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|(_, _, c)| c)
}

pub(super) fn show_vec(v: DVec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// `x` with about 4 significant digits.
pub(super) fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        let decimals = (3.0 - mag).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn did_you_mean() {
        assert_eq!(closest("eyee", ["eye", "look_at", "fov"]), Some("eye"));
        assert_eq!(closest("Fov", ["eye", "look_at", "fov"]), Some("fov"));
        assert_eq!(closest("fvo", ["eye", "look_at", "fov"]), Some("fov"));
        assert_eq!(closest("zzzz", ["eye", "look_at", "fov"]), None);
        assert_eq!(
            closest("gauss_seidel", ["direct", "jacobi", "gauss-seidel"]),
            Some("gauss-seidel")
        );
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.30000001), "0.3");
        assert_eq!(sig(12.3456), "12.35");
        assert_eq!(sig(1.5e-9), "1.500e-9");
    }
}
