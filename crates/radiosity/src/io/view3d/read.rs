//! Reading `.vs3` files: every record checked, every error at its file:line:column with a hint.
//!
//! A line's first word names its record by its first letter, in any case, as View3D reads it:
//! `T` title (the rest of the line), `C` control (`name=value`, separated by blanks, `=` or
//! `,`), `F` geometry (only `3`), `V` vertex, `S` surface, `O` obstruction, `E` or `*` the end
//! (nothing after it is read), `!` or `/` a comment; a word beginning with `!` or `/` after a
//! record's fields starts a comment too. Vertices and surfaces are numbered 1, 2, … in order;
//! surfaces may name vertices given later in the file.

use super::{SurfaceKind, Vs3, Vs3Surface};
use crate::error::{Error, Result, SceneError};
use std::ops::Range;
use std::path::Path;

/// Reads a `.vs3` file (at most 2 GiB, UTF-8 or ASCII).
pub fn read_vs3(path: &Path) -> Result<Vs3> {
    let bytes = crate::io::model::read_bytes(path)?;
    let file = path.display().to_string();
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        Error::Scene(Box::new(SceneError::file_level(
            file.clone(),
            format!("is not text: byte {} is not UTF-8", e.valid_up_to()),
            Some("a .vs3 file is plain text (ASCII)".into()),
        )))
    })?;
    parse_vs3(text, &file)
}

/// A word of a line and its byte range in the whole text.
type Word<'a> = (Range<usize>, &'a str);

struct Reader<'a> {
    text: &'a str,
    file: &'a str,
    vs3: Vs3,
    /// Where each surface's vertex numbers are, for the check once every vertex is known.
    vertex_spans: Vec<Vec<Range<usize>>>,
    /// Where each control value is, for row and col.
    control_spans: Vec<(&'static str, Range<usize>)>,
}

/// Parses `.vs3` text; `file` names it in errors.
pub fn parse_vs3(text: &str, file: &str) -> Result<Vs3> {
    let mut r = Reader {
        text,
        file,
        vs3: Vs3::default(),
        vertex_spans: Vec::new(),
        control_spans: Vec::new(),
    };
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let body = line.trim_end_matches(['\n', '\r']);
        let words = split(body, start, |c: char| c.is_whitespace());
        let Some((span, first)) = words.first().cloned() else {
            continue;
        };
        let letter = first.chars().next().expect("a word is not empty").to_ascii_uppercase();
        match letter {
            '!' | '/' => {}
            'T' => r.vs3.title = body[span.end - start..].trim().to_string(),
            'C' => r.control(&body[span.end - start..], span.end)?,
            'F' => r.geometry(&words)?,
            'V' => r.vertex(&words)?,
            'S' => r.surface(&words, SurfaceKind::Radiating)?,
            'O' => r.surface(&words, SurfaceKind::Obstruction)?,
            'E' | '*' => break,
            'M' | 'N' => {
                return Err(r.error(
                    span,
                    format!("`{first}`: masking and null surfaces are not read"),
                    "describe the uncovered part of the base surface with its own S surfaces",
                ))
            }
            'X' => {
                return Err(r.error(
                    span,
                    "`X`: coordinate transformations are not read".into(),
                    "give the vertices in their final coordinates",
                ))
            }
            _ => {
                return Err(r.error(
                    span,
                    format!("unknown record `{first}`"),
                    "a line begins with T (title), C (control), F (geometry), V (vertex), S (surface), O (obstruction), E (end) or ! (comment)",
                ))
            }
        }
    }
    r.finish()
}

/// The words of `body` (which starts at byte `start` of the text), split where `delimiter`
/// says, up to the first word that begins a comment (`!`, or `/` after the first word).
fn split(body: &str, start: usize, delimiter: impl Fn(char) -> bool) -> Vec<Word<'_>> {
    let mut out: Vec<Word> = Vec::new();
    let mut word: Option<usize> = None;
    for (i, c) in body.char_indices().chain(std::iter::once((body.len(), ' '))) {
        match (word, delimiter(c) || i == body.len()) {
            (None, false) => word = Some(i),
            (Some(w), true) => {
                let s = &body[w..i];
                if s.starts_with('!') || (s.starts_with('/') && !out.is_empty()) {
                    return out;
                }
                out.push((start + w..start + i, s));
                word = None;
            }
            _ => {}
        }
    }
    out
}

impl<'a> Reader<'a> {
    fn error(&self, span: Range<usize>, message: String, hint: &str) -> Error {
        Error::Scene(Box::new(SceneError::at_span(
            self.file,
            self.text,
            span,
            message,
            Some(hint.into()),
        )))
    }

    /// Where a record with too few fields ends: just after its last word.
    fn missing(&self, words: &[Word], what: &str, fields: &str) -> Error {
        let end = words.last().map_or(0, |w| w.0.end);
        self.error(
            end..end,
            format!("{what} has {} of its fields ({fields})", words.len() - 1),
            &format!("write it as `{fields}`"),
        )
    }

    fn number(&self, w: &Word, what: &str) -> Result<f64> {
        match w.1.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(
                w.0.clone(),
                format!("{what} `{}` is not a finite number", w.1),
                "write a decimal number, e.g. 0.5, 1. or 2.5e-3",
            )),
        }
    }

    fn integer(&self, w: &Word, what: &str) -> Result<i64> {
        w.1.parse::<i64>().map_err(|_| {
            self.error(
                w.0.clone(),
                format!("{what} `{}` is not a whole number", w.1),
                "write a whole number, e.g. 0 or 12",
            )
        })
    }

    fn index(&self, w: &Word, what: &str) -> Result<u32> {
        w.1.parse::<u32>().map_err(|_| {
            self.error(
                w.0.clone(),
                format!("{what} `{}` is not a number from 0 up", w.1),
                "surfaces and vertices are numbered 1, 2, …; 0 means none",
            )
        })
    }

    fn geometry(&mut self, words: &[Word]) -> Result<()> {
        let Some(w) = words.get(1) else {
            return Err(self.missing(words, "the geometry record", "F 3"));
        };
        if w.1.eq_ignore_ascii_case("3a") {
            return Err(self.error(
                w.0.clone(),
                "`F 3a` (BLAST-style surfaces by origin, azimuth and tilt) is not read".into(),
                "give vertices (V) and surfaces by vertex number (S) with `F 3`",
            ));
        }
        if w.1 != "3" {
            return Err(self.error(
                w.0.clone(),
                format!("geometry `F {}` is not read", w.1),
                "a 3-D vertex-and-surface file has `F 3`",
            ));
        }
        self.extra(words, 2)
    }

    /// Refuses words after a record's `fields` words.
    fn extra(&self, words: &[Word], fields: usize) -> Result<()> {
        match words.get(fields) {
            None => Ok(()),
            Some(w) => Err(self.error(
                w.0.clone(),
                format!("unexpected `{}` after the record's {} fields", w.1, fields - 1),
                "a comment after the fields begins with !",
            )),
        }
    }

    fn vertex(&mut self, words: &[Word]) -> Result<()> {
        if words.len() < 5 {
            return Err(self.missing(words, "the vertex record", "V n x y z"));
        }
        self.extra(words, 5)?;
        let expected = self.vs3.vertices.len() + 1;
        let n = self.index(&words[1], "the vertex number")?;
        if n as usize != expected {
            return Err(self.error(
                words[1].0.clone(),
                format!("vertex {n} is out of sequence: the next vertex is {expected}"),
                "number the vertices 1, 2, 3, … in the order they are given",
            ));
        }
        let mut p = [0.0; 3];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            p[k] = self.number(&words[2 + k], &format!("vertex {n}'s {axis}"))?;
        }
        self.vs3.vertices.push(p);
        Ok(())
    }

    fn surface(&mut self, words: &[Word], kind: SurfaceKind) -> Result<()> {
        let record = match kind {
            SurfaceKind::Radiating => "the surface record",
            SurfaceKind::Obstruction => "the obstruction record",
        };
        // an obstruction may carry base, cmb, emit and name too (View3D ignores them)
        let full = kind == SurfaceKind::Radiating || words.len() > 6;
        if words.len() < 6 || (full && words.len() < 10) {
            let fields = match (kind, full) {
                (SurfaceKind::Radiating, _) => "S n v1 v2 v3 v4 base cmb emit name",
                (_, true) => "O n v1 v2 v3 v4 base cmb emit name",
                (_, false) => "O n v1 v2 v3 v4",
            };
            return Err(self.missing(words, record, fields));
        }
        self.extra(words, if full { 10 } else { 6 })?;
        let expected = self.vs3.surfaces.len() + 1;
        let n = self.index(&words[1], "the surface number")?;
        if n as usize != expected {
            return Err(self.error(
                words[1].0.clone(),
                format!("surface {n} is out of sequence: the next surface is {expected}"),
                "number the surfaces 1, 2, 3, … in the order they are given (obstructions too)",
            ));
        }
        if kind == SurfaceKind::Radiating && self.vs3.surfaces.iter().any(|s| s.kind == SurfaceKind::Obstruction) {
            return Err(self.error(
                words[0].0.clone(),
                format!("radiating surface {n} comes after an obstruction"),
                "give every S surface before the first O surface, as View3D requires",
            ));
        }
        // Step: the vertex numbers (checked against the count at the end)
        let mut vertices = Vec::with_capacity(4);
        let mut spans = Vec::with_capacity(4);
        for k in 0..4 {
            let v = self.index(&words[2 + k], &format!("surface {n}'s vertex {}", k + 1))?;
            if v == 0 && k < 3 {
                return Err(self.error(
                    words[2 + k].0.clone(),
                    format!("surface {n}'s vertex {} is 0", k + 1),
                    "a surface has three or four vertices; only the fourth may be 0 (a triangle)",
                ));
            }
            if v != 0 {
                vertices.push(v);
                spans.push(words[2 + k].0.clone());
            }
        }
        let mut s = Vs3Surface {
            kind,
            vertices,
            base: 0,
            combine: 0,
            emissivity: None,
            name: String::new(),
        };
        if full {
            self.surface_data(&mut s, n, &words[6..10])?;
        }
        self.vertex_spans.push(spans);
        self.vs3.surfaces.push(s);
        Ok(())
    }

    /// `base cmb emit name` of surface `n`.
    fn surface_data(&self, s: &mut Vs3Surface, n: u32, words: &[Word]) -> Result<()> {
        s.base = self.index(&words[0], &format!("surface {n}'s base"))?;
        if s.base != 0 && s.kind == SurfaceKind::Radiating {
            return Err(self.error(
                words[0].0.clone(),
                format!("surface {n} is a subsurface of surface {}: subsurfaces are not read", s.base),
                "cut the base surface around the subsurface into S surfaces of their own and combine them (cmb) into one",
            ));
        }
        s.combine = self.index(&words[1], &format!("surface {n}'s cmb"))?;
        if s.combine != 0 {
            let target = self.vs3.surfaces.get(s.combine as usize - 1);
            let why = if s.kind == SurfaceKind::Obstruction {
                Some("an obstruction has no row to combine".to_string())
            } else if s.combine >= n {
                Some(format!("surface {} is not before surface {n}", s.combine))
            } else if target.is_some_and(|t| t.combine != 0) {
                Some(format!(
                    "surface {} is itself combined with surface {}",
                    s.combine,
                    target.map_or(0, |t| t.combine)
                ))
            } else {
                None
            };
            if let Some(why) = why {
                return Err(self.error(
                    words[1].0.clone(),
                    format!("surface {n} cannot be combined with surface {}: {why}", s.combine),
                    "combine each surface with an earlier one that is not itself combined (do not chain)",
                ));
            }
        }
        let e = self.number(&words[2], &format!("surface {n}'s emissivity"))?;
        if let Some((message, hint)) = crate::scene::emissivity_problem(e, &format!("surface {n}")) {
            if s.kind == SurfaceKind::Radiating {
                return Err(self.error(words[2].0.clone(), message, &hint));
            }
        }
        s.emissivity = Some(e);
        s.name = words[3].1.to_string();
        Ok(())
    }

    fn control(&mut self, rest: &str, start: usize) -> Result<()> {
        let words = split(rest, start, |c: char| c.is_whitespace() || c == '=' || c == ',');
        let mut k = 0;
        while k < words.len() {
            let (span, name) = words[k].clone();
            let Some(value) = words.get(k + 1) else {
                return Err(self.error(
                    span,
                    format!("control `{name}` has no value"),
                    "write it as name=value, e.g. encl=1",
                ));
            };
            if name.eq_ignore_ascii_case("eps") {
                let v = self.number(value, "control eps")?;
                if v <= 0.0 {
                    return Err(self.error(
                        value.0.clone(),
                        format!("control eps = {v} is not positive"),
                        "e.g. eps=1e-4",
                    ));
                }
                self.vs3.control.eps = Some(v);
            } else {
                let v = self.integer(value, &format!("control {name}"))?;
                let mut control = std::mem::take(&mut self.vs3.control);
                let slot = control.integer_mut(name);
                let known = slot.is_some();
                if let Some(slot) = slot {
                    *slot = Some(v);
                }
                self.vs3.control = control;
                if !known {
                    return Err(self.error(
                        span,
                        format!("unknown control `{name}`"),
                        "the controls are eps, maxU, maxO, minO, row, col, encl, emit, out, list, prjD and maxV",
                    ));
                }
                let lower = name.to_ascii_lowercase();
                let bad = match lower.as_str() {
                    "out" => !(0..=1).contains(&v),
                    "encl" | "emit" | "prjd" => !(0..=1).contains(&v),
                    _ => v < 0,
                };
                if bad {
                    return Err(self.error(
                        value.0.clone(),
                        format!("control {name} = {v} is out of range"),
                        "encl, emit, out and prjD are 0 or 1; the others are 0 or more",
                    ));
                }
                for (key, known) in [("row", "row"), ("col", "col")] {
                    if lower == key {
                        self.control_spans.push((known, value.0.clone()));
                    }
                }
            }
            k += 2;
        }
        Ok(())
    }

    /// The checks that need the whole file: vertex numbers, row and col, at least one surface.
    fn finish(self) -> Result<Vs3> {
        let nv = self.vs3.vertices.len();
        for (n, spans) in self.vertex_spans.iter().enumerate() {
            for (k, span) in spans.iter().enumerate() {
                let v = self.vs3.surfaces[n].vertices[k];
                if v as usize > nv {
                    return Err(self.error(
                        span.clone(),
                        format!("surface {} names vertex {v}, but the file has {nv} vertices", n + 1),
                        "define every vertex a surface names with a `V n x y z` record",
                    ));
                }
            }
        }
        let radiating = self.vs3.radiating();
        if radiating == 0 {
            return Err(Error::Scene(Box::new(SceneError::file_level(
                self.file,
                "has no radiating surface (S)",
                Some("a .vs3 file lists its surfaces as `S n v1 v2 v3 v4 base cmb emit name`".into()),
            ))));
        }
        let c = &self.vs3.control;
        for (key, span) in &self.control_spans {
            let v = if *key == "row" { c.row } else { c.col }.unwrap_or(0);
            if v as usize > radiating {
                return Err(self.error(
                    span.clone(),
                    format!("control {key} = {v} is more than the {radiating} radiating surfaces"),
                    "0 means every row",
                ));
            }
            if *key == "col" && v != 0 && c.row.unwrap_or(0) == 0 {
                return Err(self.error(span.clone(), "control col is given without row".into(), "set row first"));
            }
        }
        Ok(self.vs3)
    }
}
