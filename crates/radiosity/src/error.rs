//! Typed errors. Every error names the place (file, line, column, or object) and carries a hint.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

/// An error in a scene file or a file it refers to, located by byte span and line/column.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// File name as the user gave it (or a label such as `<built-in>`).
    pub file: String,
    /// The whole text of that file, when available, so a front end can show the snippet.
    pub source_text: Option<String>,
    /// Byte range of the offending value or key in `source_text`.
    pub span: Option<Range<usize>>,
    /// 1-based line and column of the start of `span`; 0 when unknown.
    pub line: usize,
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// What to do about it.
    pub hint: Option<String>,
}

impl SceneError {
    /// An error about a whole file (unreadable, missing) with no position inside it.
    pub fn file_level(file: impl Into<String>, message: impl Into<String>, hint: Option<String>) -> Self {
        Self {
            file: file.into(),
            source_text: None,
            span: None,
            line: 0,
            column: 0,
            message: message.into(),
            hint,
        }
    }

    /// An error at a byte span of `text`; line and column are computed from it.
    pub fn at_span(
        file: impl Into<String>,
        text: &str,
        span: Range<usize>,
        message: impl Into<String>,
        hint: Option<String>,
    ) -> Self {
        let (line, column) = line_column(text, span.start);
        Self {
            file: file.into(),
            source_text: Some(text.to_string()),
            span: Some(span),
            line,
            column,
            message: message.into(),
            hint,
        }
    }
}

/// 1-based line and column (in characters) of byte offset `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "{}:{}:{}: {}", self.file, self.line, self.column, self.message)?;
        } else {
            write!(f, "{}: {}", self.file, self.message)?;
        }
        if let Some(h) = &self.hint {
            write!(f, "\n  hint: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene file or a file it names is wrong.
    #[error("{0}")]
    Scene(Box<SceneError>),
    /// An object could not be turned into surfaces or elements.
    #[error("object '{object}': {message}\n  hint: {hint}")]
    Object {
        object: String,
        message: String,
        hint: String,
    },
    /// The solver refused or failed.
    #[error("solver: {message}\n  hint: {hint}")]
    Solver { message: String, hint: String },
    /// An input or output file could not be read or written.
    #[error("{}: {message}", path.display())]
    Io {
        path: PathBuf,
        message: String,
        #[source]
        source: Option<std::io::Error>,
    },
    /// Invalid argument to a library call.
    #[error("{message}\n  hint: {hint}")]
    Invalid { message: String, hint: String },
    /// A stage produced a value that is not a finite number (a NaN or an infinity): caught where
    /// it first appears, so that no image or table of it is written.
    #[error("{stage}: {place} is {value}, not a finite number\n  hint: {hint}")]
    NonFinite {
        /// The stage that made it (form factors, solve, render, …).
        stage: String,
        /// Where: the object (and element, band), the link's objects, or the pixel.
        place: String,
        value: f64,
        hint: String,
        /// The element, when the stage knew only that ([`crate::finite::name_element`] names
        /// its object).
        element: Option<usize>,
    },
    /// The caller asked to stop (the best result so far is discarded by this error).
    #[error("cancelled")]
    Cancelled,
}

impl From<SceneError> for Error {
    fn from(e: SceneError) -> Self {
        Error::Scene(Box::new(e))
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn line_and_column() {
        let t = "a = 1\nbé = 2\n";
        assert_eq!(line_column(t, 0), (1, 1));
        assert_eq!(line_column(t, 6), (2, 1));
        assert_eq!(line_column(t, 10), (2, 4));
    }
}
