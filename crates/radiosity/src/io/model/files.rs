//! The files a model names (an OBJ's `mtllib`, a glTF's `buffers[].uri` and `images[].uri`):
//! where they may be, and how they are read. This is the one owner of the rule; the command
//! line's `--allow-outside-files` and Python's `allow_outside_files=True` only choose
//! [`ReferencedFiles::Anywhere`].
//!
//! By default ([`ReferencedFiles::InModelFolder`]) a referenced file must lie in the model's
//! folder or below it: an absolute path, a `file:` URI, a `..` that climbs out of the folder
//! (also percent-encoded, `..%2F`) and a path whose symbolic links resolve outside it (the
//! canonical path is checked against the folder's) are refused, so that a model cannot copy an
//! arbitrary local file into the outputs. Whatever the setting, every file read (the model file
//! itself and what it names) must be a regular file (not a device such as `/dev/zero`, a FIFO
//! or a directory) of at most [`MAX_FILE_BYTES`], checked before it is opened.

use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// Largest model file, or file a model names, that is read: 2 GiB.
pub const MAX_FILE_BYTES: u64 = 2 << 30;

/// Where the files a model names may be.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ReferencedFiles {
    /// In the model's folder or below it (the default).
    #[default]
    InModelFolder,
    /// Anywhere: absolute paths, `file:` URIs and `..` are followed (for trusted models whose
    /// files live elsewhere). Files must still be regular files within [`MAX_FILE_BYTES`].
    Anywhere,
}

impl ReferencedFiles {
    /// [`ReferencedFiles::Anywhere`] when `allow_outside_files`, else the default.
    pub fn allowing_outside(allow_outside_files: bool) -> Self {
        if allow_outside_files {
            ReferencedFiles::Anywhere
        } else {
            ReferencedFiles::InModelFolder
        }
    }
}

/// What to do about a refused file.
pub(crate) const OUTSIDE_HINT: &str = "a model may name only files in its own folder or below; if the model is \
     trusted, allow files elsewhere (the command line's --allow-outside-files, Python's allow_outside_files=True)";

/// The path of a file that a model in `base` names as `name` (a path, relative to `base`),
/// checked against `files`. `what` names it in messages ("material library `x.mtl`").
pub(crate) fn confine(base: &Path, name: &Path, files: ReferencedFiles, what: &str) -> Result<PathBuf, String> {
    let full = base.join(name);
    if files == ReferencedFiles::Anywhere {
        return Ok(full);
    }
    let refuse = |why: String| Err(format!("{what} {why}; {OUTSIDE_HINT}"));
    if name.has_root() || name.is_absolute() || name.components().any(|c| matches!(c, Component::Prefix(_))) {
        return refuse("is an absolute path".into());
    }
    let mut depth = 0i64;
    for c in name.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::ParentDir => depth -= 1,
            _ => {}
        }
        if depth < 0 {
            return refuse("climbs out of the model's folder with `..`".into());
        }
    }
    let canonical = |p: &Path| {
        p.canonicalize()
            .map_err(|e| format!("{what} cannot be read ({}: {e})", p.display()))
    };
    let (file, folder) = (canonical(&full)?, canonical(base)?);
    if !file.starts_with(&folder) {
        return refuse(format!(
            "resolves, through a symbolic link, to {} outside the model's folder {}",
            file.display(),
            folder.display()
        ));
    }
    Ok(file)
}

/// The path that a glTF `uri` names in `base`, or `None` for a `data:` URI (the bytes are in
/// the URI). A relative URI is percent-decoded first (as the glTF specification says), so that
/// `%2e%2e%2f` is `../`; a `file:` URI is followed only with [`ReferencedFiles::Anywhere`].
pub(crate) fn uri_path(base: &Path, uri: &str, files: ReferencedFiles, what: &str) -> Result<Option<PathBuf>, String> {
    if uri.starts_with("data:") {
        return Ok(None);
    }
    let decode = |s: &str| {
        percent_encoding::percent_decode_str(s)
            .decode_utf8()
            .map(|c| c.into_owned())
            .map_err(|_| format!("{what}: its URI `{uri}` is not UTF-8 once percent-decoded"))
    };
    if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
        if files == ReferencedFiles::InModelFolder {
            return Err(format!(
                "{what} is a `file:` URI (`{uri}`), which may name any file; {OUTSIDE_HINT}"
            ));
        }
        return Ok(Some(PathBuf::from(decode(rest)?)));
    }
    if let Some((scheme, _)) = uri.split_once(':') {
        if !scheme.is_empty() && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)) {
            return Err(format!(
                "{what}: the URI scheme `{scheme}:` of `{uri}` is not supported (only relative paths, \
                 `data:` and, with files outside the model's folder allowed, `file:`)"
            ));
        }
    }
    confine(base, Path::new(&decode(uri)?), files, what).map(Some)
}

/// The bytes of a regular file of at most [`MAX_FILE_BYTES`]: its type and size are checked
/// before it is opened (so that a FIFO or a device is never opened), and the read stops past
/// the cap should the file grow meanwhile.
pub(crate) fn read_regular(path: &Path) -> Result<Vec<u8>, ReadError> {
    let meta = std::fs::metadata(path).map_err(ReadError::Os)?;
    check_kind(&meta)?;
    let file = std::fs::File::open(path).map_err(ReadError::Os)?;
    check_kind(&file.metadata().map_err(ReadError::Os)?)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Os)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge(bytes.len() as u64));
    }
    Ok(bytes)
}

fn check_kind(meta: &std::fs::Metadata) -> Result<(), ReadError> {
    if meta.is_dir() {
        return Err(ReadError::Directory);
    }
    if !meta.is_file() {
        return Err(ReadError::NotRegular);
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge(meta.len()));
    }
    Ok(())
}

/// Why [`read_regular`] read nothing.
#[derive(Debug)]
pub(crate) enum ReadError {
    /// The system's error (not found, permission denied, …).
    Os(std::io::Error),
    Directory,
    /// A device, FIFO or socket.
    NotRegular,
    /// Its size in bytes.
    TooLarge(u64),
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Os(e) => write!(f, "{e}"),
            ReadError::Directory => write!(f, "it is a directory, not a file"),
            ReadError::NotRegular => write!(
                f,
                "it is not a regular file (a device, FIFO or socket), which a model cannot be read from"
            ),
            ReadError::TooLarge(n) => write!(
                f,
                "it has {n} bytes, more than the {MAX_FILE_BYTES} bytes (2 GiB) a model file or a file it \
                 names may have"
            ),
        }
    }
}

impl ReadError {
    /// The system's error, when there is one.
    pub(crate) fn into_os(self) -> Option<std::io::Error> {
        match self {
            ReadError::Os(e) => Some(e),
            _ => None,
        }
    }
}

/// [`read_regular`] of a file a model names: the message names it (`what`) and its path.
pub(crate) fn read_named(path: &Path, what: &str) -> Result<Vec<u8>, String> {
    read_regular(path).map_err(|e| format!("{what} cannot be read ({}: {e})", path.display()))
}

/// Adds `path` to the files a reader opened, once.
pub(crate) fn note_opened(opened: &mut Vec<PathBuf>, path: PathBuf) {
    if !opened.contains(&path) {
        opened.push(path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_are_refused_and_the_opt_in_follows_them() {
        let d = tempfile::tempdir().unwrap();
        let base = d.path().join("model");
        std::fs::create_dir_all(base.join("sub")).unwrap();
        std::fs::write(base.join("sub/in.bin"), b"in").unwrap();
        std::fs::write(d.path().join("outside.bin"), b"out").unwrap();
        let inside = confine(
            &base,
            Path::new("sub/../sub/in.bin"),
            ReferencedFiles::InModelFolder,
            "buffer 0",
        );
        assert!(inside.unwrap().ends_with("sub/in.bin"));
        for name in ["../outside.bin", "sub/../../outside.bin"] {
            let e = confine(&base, Path::new(name), ReferencedFiles::InModelFolder, "buffer 0").unwrap_err();
            assert!(e.contains("climbs out of the model's folder"), "{e}");
            assert!(e.contains("--allow-outside-files"), "{e}");
        }
        let abs = d.path().join("outside.bin");
        let e = confine(&base, &abs, ReferencedFiles::InModelFolder, "buffer 0").unwrap_err();
        assert!(e.contains("is an absolute path"), "{e}");
        let e = uri_path(
            &base,
            "%2e%2e%2foutside.bin",
            ReferencedFiles::InModelFolder,
            "buffer 0",
        )
        .unwrap_err();
        assert!(e.contains("climbs out"), "{e}");
        let e = uri_path(
            &base,
            "http://example.com/x.bin",
            ReferencedFiles::InModelFolder,
            "buffer 0",
        )
        .unwrap_err();
        assert!(e.contains("scheme `http:`"), "{e}");
        assert_eq!(
            uri_path(&base, "data:,abc", ReferencedFiles::InModelFolder, "b").unwrap(),
            None
        );
        let any = ReferencedFiles::allowing_outside(true);
        assert_eq!(
            std::fs::read(confine(&base, Path::new("../outside.bin"), any, "b").unwrap()).unwrap(),
            b"out"
        );
        let uri = format!("file://{}", abs.display());
        assert_eq!(uri_path(&base, &uri, any, "b").unwrap(), Some(abs.clone()));
    }

    #[cfg(unix)]
    #[test]
    fn devices_fifos_and_directories_are_not_read() {
        let e = read_regular(Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(e, ReadError::NotRegular), "{e}");
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(read_regular(d.path()).unwrap_err(), ReadError::Directory));
        let missing = read_regular(&d.path().join("none")).unwrap_err();
        assert_eq!(missing.into_os().unwrap().kind(), std::io::ErrorKind::NotFound);
    }
}
