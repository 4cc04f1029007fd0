//! The page's files: compiled into the binary (built by build.rs), or read from a folder named by
//! `RADIOSITY_WEB_DIR` while developing the page. Only names made of plain path segments are
//! looked up, so no request reaches outside the page's files.

use std::borrow::Cow;
use std::path::PathBuf;

#[derive(rust_embed::Embed)]
#[folder = "$OUT_DIR/web"]
struct Embedded;

/// One file of the page.
pub struct Asset {
    pub bytes: Cow<'static, [u8]>,
    pub mime: String,
}

/// Where the page comes from.
#[derive(Debug, Clone)]
pub enum Assets {
    Embedded,
    /// A built page in a folder (`npm run build` in web/), for working on the page.
    Folder(PathBuf),
}

/// Why a path was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// Not a plain relative path (`..`, `.`, backslashes, NUL, empty segments): 400.
    Malformed,
    /// No such file: 404.
    Missing,
}

impl Assets {
    /// The page of the binary, or of `RADIOSITY_WEB_DIR` when set.
    pub fn from_env() -> Assets {
        match std::env::var_os("RADIOSITY_WEB_DIR") {
            Some(dir) => Assets::Folder(PathBuf::from(dir)),
            None => Assets::Embedded,
        }
    }

    /// Whether the binary was built without the page (no Node.js at build time).
    pub fn is_placeholder(&self) -> bool {
        matches!(self, Assets::Embedded) && Embedded::get("PLACEHOLDER").is_some()
    }

    /// The file for a request path (already percent-decoded, without the leading `/`); the empty
    /// path is index.html.
    pub fn get(&self, path: &str) -> Result<Asset, Refused> {
        let path = if path.is_empty() { "index.html" } else { path };
        if !is_plain(path) || path == "PLACEHOLDER" {
            return Err(if is_plain(path) {
                Refused::Missing
            } else {
                Refused::Malformed
            });
        }
        let mime = mime_of(path);
        match self {
            Assets::Embedded => Embedded::get(path)
                .map(|f| Asset { bytes: f.data, mime })
                .ok_or(Refused::Missing),
            Assets::Folder(dir) => {
                // the segments are plain, so the join stays inside `dir`
                let file = path.split('/').fold(dir.clone(), |p, s| p.join(s));
                std::fs::read(&file)
                    .map(|b| Asset {
                        bytes: Cow::Owned(b),
                        mime,
                    })
                    .map_err(|_| Refused::Missing)
            }
        }
    }
}

/// Segments of letters, digits, `-`, `_`, `.` and `~`, none of them empty, `.` or `..`, and no
/// leading dot (no hidden files).
pub fn is_plain(path: &str) -> bool {
    path.len() <= 256
        && path.split('/').all(|seg| {
            !seg.is_empty()
                && !seg.starts_with('.')
                && seg
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~'))
        })
}

fn mime_of(path: &str) -> String {
    let ext = path.rsplit('.').next().unwrap_or("");
    match ext {
        "html" => "text/html; charset=utf-8".into(),
        "js" | "mjs" => "text/javascript; charset=utf-8".into(),
        "css" => "text/css; charset=utf-8".into(),
        "json" | "map" => "application/json".into(),
        "svg" => "image/svg+xml".into(),
        "png" => "image/png".into(),
        "ico" => "image/x-icon".into(),
        "woff2" => "font/woff2".into(),
        "wasm" => "application/wasm".into(),
        _ => "application/octet-stream".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_paths_are_looked_up() {
        for bad in [
            "../Cargo.toml",
            "assets/../../etc/passwd",
            "./index.html",
            "a//b",
            "a\\b",
            ".env",
            "assets/.hidden",
            "x\0y",
            "%2e%2e/x",
        ] {
            assert!(!is_plain(bad), "{bad:?} passed");
        }
        for good in ["index.html", "assets/index-3f2a.js", "favicon.ico"] {
            assert!(is_plain(good), "{good:?} refused");
        }
    }

    #[test]
    fn folder_assets_stay_inside_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("index.html"), "<p>hi</p>").unwrap();
        let a = Assets::Folder(dir.path().to_path_buf());
        assert_eq!(&*a.get("").unwrap().bytes, b"<p>hi</p>");
        assert_eq!(a.get("../index.html").err(), Some(Refused::Malformed));
        assert_eq!(a.get("nope.js").err(), Some(Refused::Missing));
    }
}
