//! Writing `.vs3` files: every number in Rust's shortest form that reads back to the same f64
//! (and that View3D's `atof` reads), so a file read and written back keeps its numbers exactly.

use super::{SurfaceKind, Vs3};
use std::fmt::Write;

/// The `.vs3` text of `vs3` (`F 3`): title, control line (the controls given), vertices,
/// surfaces, the end marker. Comments are not kept.
pub fn vs3_text(vs3: &Vs3) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    if !vs3.title.is_empty() {
        line(format!("T {}", vs3.title));
    }
    let c = &vs3.control;
    let mut control: Vec<String> = c.eps.map(|e| format!("eps={e:?}")).into_iter().collect();
    control.extend(
        c.integers()
            .iter()
            .filter_map(|(name, v)| v.map(|v| format!("{name}={v}"))),
    );
    if !control.is_empty() {
        line(format!("C {}", control.join(" ")));
    }
    line("F 3".into());
    line("!  #   x   y   z".into());
    for (k, v) in vs3.vertices.iter().enumerate() {
        line(format!("V {} {:?} {:?} {:?}", k + 1, v[0], v[1], v[2]));
    }
    line("!  #   v1  v2  v3  v4  base  cmb  emit  name".into());
    for (k, s) in vs3.surfaces.iter().enumerate() {
        let mut text = String::new();
        let letter = match s.kind {
            SurfaceKind::Radiating => 'S',
            SurfaceKind::Obstruction => 'O',
        };
        let _ = write!(text, "{letter} {}", k + 1);
        for i in 0..4 {
            let _ = write!(text, " {}", s.vertices.get(i).copied().unwrap_or(0));
        }
        if let Some(e) = s.emissivity {
            let name = if s.name.is_empty() { "-" } else { &s.name };
            let _ = write!(text, " {} {} {e:?} {name}", s.base, s.combine);
        }
        line(text);
    }
    line("End of data".into());
    out
}
