//! Numbers from CSV text, for every CSV the library reads (points to fit, grids of heights): one
//! row of numbers per line, the fields separated by commas, semicolons or white space. Blank
//! lines and lines starting with `#` are skipped, and so are lines without any number before the
//! first row (a header). Every error names its line and column.

use std::fmt;

/// What is wrong where in CSV text: 1-based line and column (in characters); line 0 for the
/// whole text.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl CsvError {
    /// An error about the whole text.
    pub fn whole(message: impl Into<String>) -> Self {
        CsvError {
            line: 0,
            column: 0,
            message: message.into(),
        }
    }

    /// The error after the name of its file: `file:line:column: message` (`file: message` for
    /// the whole text).
    pub fn located(&self, file: &str) -> String {
        if self.line > 0 {
            format!("{file}:{}:{}: {}", self.line, self.column, self.message)
        } else {
            format!("{file}: {}", self.message)
        }
    }
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}, column {}: {}", self.line, self.column, self.message)
        } else {
            f.write_str(&self.message)
        }
    }
}

impl std::error::Error for CsvError {}

/// One row of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// 1-based line.
    pub line: usize,
    pub values: Vec<f64>,
    /// 1-based column of each value.
    pub columns: Vec<usize>,
}

impl Row {
    /// An error at value `k` of the row (its first column when the row has fewer values).
    pub fn error(&self, k: usize, message: impl Into<String>) -> CsvError {
        CsvError {
            line: self.line,
            column: self.columns.get(k).or(self.columns.first()).copied().unwrap_or(1),
            message: message.into(),
        }
    }

    /// An error at the first value that is not finite, if any.
    pub fn non_finite(&self, message: impl Into<String>) -> Option<CsvError> {
        let k = self.values.iter().position(|v| !v.is_finite())?;
        Some(self.error(k, message))
    }
}

/// The rows of numbers of `text`, in order; reading stops at the first error.
pub fn rows(text: &str) -> Rows<'_> {
    Rows {
        lines: text.lines().enumerate(),
        any: false,
        failed: false,
    }
}

/// The iterator of [`rows`].
pub struct Rows<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    /// Whether a row has been given (headers are only skipped before the first).
    any: bool,
    failed: bool,
}

impl Iterator for Rows<'_> {
    type Item = Result<Row, CsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        for (n, raw) in self.lines.by_ref() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields = fields(raw);
            let values: Vec<Option<f64>> = fields.iter().map(|(_, s)| s.parse::<f64>().ok()).collect();
            if let Some(bad) = values.iter().position(Option::is_none) {
                if !self.any && values.iter().all(Option::is_none) {
                    continue;
                }
                self.failed = true;
                return Some(Err(CsvError {
                    line: n + 1,
                    column: fields[bad].0,
                    message: format!("`{}` is not a number", fields[bad].1),
                }));
            }
            self.any = true;
            return Some(Ok(Row {
                line: n + 1,
                values: values.into_iter().flatten().collect(),
                columns: fields.iter().map(|(c, _)| *c).collect(),
            }));
        }
        None
    }
}

/// The non-empty fields of a line with their 1-based columns.
fn fields(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None;
    let is_separator = |c: char| c == ',' || c == ';' || c.is_whitespace();
    let mut column = 0;
    for (byte, c) in line.char_indices() {
        column += 1;
        match (is_separator(c), start) {
            (true, Some((b, col))) => {
                out.push((col, &line[b..byte]));
                start = None;
            }
            (false, None) => start = Some((byte, column)),
            _ => {}
        }
    }
    if let Some((b, col)) = start {
        out.push((col, &line[b..]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_with_columns() {
        let r: Vec<Row> = rows("x, y\n# note\n\n 1,2 ;3\n4\t5\n").map(Result::unwrap).collect();
        assert_eq!(r.len(), 2);
        assert_eq!(
            (r[0].line, &r[0].values, &r[0].columns),
            (4, &vec![1.0, 2.0, 3.0], &vec![2, 4, 7])
        );
        assert_eq!((r[1].line, &r[1].values), (5, &vec![4.0, 5.0]));
        let e = rows("1,2\nx,y\n").nth(1).unwrap().unwrap_err();
        assert_eq!((e.line, e.column), (2, 1));
        assert_eq!(e.located("p.csv"), "p.csv:2:1: `x` is not a number");
        let e = rows("1, 2, z9\n").next().unwrap().unwrap_err();
        assert_eq!((e.line, e.column, e.message.as_str()), (1, 7, "`z9` is not a number"));
    }

    #[test]
    fn fields_match_a_split_at_separators() {
        for line in ["a,b", ",,a;;b  c\t", "  x ", "", "1e3;-2,,+4"] {
            let split: Vec<&str> = line
                .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .collect();
            let f: Vec<&str> = fields(line).into_iter().map(|(_, s)| s).collect();
            assert_eq!(f, split, "{line:?}");
        }
    }
}
