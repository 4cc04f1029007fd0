//! Writing view-factor matrices: CSV (with names), NPY (dense float64) and NPZ (sparse COO in
//! the layout of `scipy.sparse.save_npz`, so `scipy.sparse.load_npz` reads it). Rows come from a
//! callback, so a large matrix is streamed to disk row by row and never held twice.

use crate::error::{Error, Result};
use npyz::WriterBuilder;
use std::io::Write;
use std::path::Path;

/// Matrix output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatrixFormat {
    /// Comma-separated, a header row of names and a name column.
    Csv,
    /// Dense NumPy array, float64, C order.
    Npy,
    /// Sparse COO (`row`, `col`, `data`, `shape`, `format`) of the entries above a threshold.
    Npz,
}

impl MatrixFormat {
    /// The format named by a path's extension.
    pub fn from_path(path: &Path) -> Result<MatrixFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(MatrixFormat::Csv),
            Some("npy") => Ok(MatrixFormat::Npy),
            Some("npz") => Ok(MatrixFormat::Npz),
            _ => Err(Error::Invalid {
                message: format!("cannot tell the matrix format of '{}'", path.display()),
                hint: "name the output .csv, .npy (dense) or .npz (sparse COO)".into(),
            }),
        }
    }
}

/// Writes an n × n matrix whose row i is produced by `row(i, &mut buf)`; `names` label rows and
/// columns in CSV. For NPZ only entries with |value| > `threshold` are kept.
pub fn write_matrix(
    path: &Path,
    names: &[String],
    threshold: f64,
    row: &(dyn Fn(usize, &mut Vec<f64>) + Sync),
) -> Result<()> {
    let n = names.len();
    let format = MatrixFormat::from_path(path)?;
    super::write_atomic(path, |w| match format {
        MatrixFormat::Csv => write_csv(w, names, row),
        MatrixFormat::Npy => write_npy_rows(w, n, row),
        MatrixFormat::Npz => write_npz(w, n, threshold, row),
    })
}

pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn write_csv(w: &mut dyn Write, names: &[String], row: &(dyn Fn(usize, &mut Vec<f64>) + Sync)) -> std::io::Result<()> {
    write!(w, "from\\to")?;
    for n in names {
        write!(w, ",{}", csv_field(n))?;
    }
    writeln!(w)?;
    let mut buf = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        row(i, &mut buf);
        write!(w, "{}", csv_field(name))?;
        for v in &buf {
            // shortest representation that reads back to the same f64
            write!(w, ",{v:?}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn write_npy_rows(w: &mut dyn Write, n: usize, row: &(dyn Fn(usize, &mut Vec<f64>) + Sync)) -> std::io::Result<()> {
    // the header by hand (the format is five lines of spec), then each row as raw little-endian
    // bytes: a third of the time of serialising value by value, which matters at 26 M values
    w.write_all(&npy_header("<f8", &format!("({n}, {n})")))?;
    let mut buf = Vec::with_capacity(n);
    let mut bytes = Vec::with_capacity(n * 8);
    for i in 0..n {
        row(i, &mut buf);
        bytes.clear();
        for v in &buf {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&bytes)?;
    }
    Ok(())
}

/// An NPY version 1.0 header for `descr` and `shape`, padded so the data starts on 64 bytes.
fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}").into_bytes();
    let total = 10 + h.len() + 1;
    h.extend(std::iter::repeat_n(b' ', (64 - total % 64) % 64));
    h.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(&h);
    out
}

fn npy_bytes<T: npyz::Serialize + npyz::AutoSerialize + Copy>(shape: &[u64], data: &[T]) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    let mut out = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut bytes)
        .begin_nd()?;
    out.extend(data.iter().copied())?;
    out.finish()?;
    Ok(bytes)
}

fn write_npz(
    w: &mut dyn Write,
    n: usize,
    threshold: f64,
    row: &(dyn Fn(usize, &mut Vec<f64>) + Sync),
) -> std::io::Result<()> {
    // Step: collect the kept entries (the sparse matrix is what is held, not the dense one)
    let (mut rows, mut cols, mut data) = (Vec::new(), Vec::new(), Vec::new());
    let mut buf = Vec::with_capacity(n);
    for i in 0..n {
        row(i, &mut buf);
        for (j, &v) in buf.iter().enumerate() {
            if v.abs() > threshold {
                rows.push(i as i32);
                cols.push(j as i32);
                data.push(v);
            }
        }
    }
    // Step: a zip of .npy members, stored, as scipy.sparse.save_npz(compressed=False) writes
    let mut cursor = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut cursor);
        let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
        let nnz = data.len() as u64;
        let members: [(&str, Vec<u8>); 5] = [
            ("row.npy", npy_bytes(&[nnz], &rows)?),
            ("col.npy", npy_bytes(&[nnz], &cols)?),
            ("data.npy", npy_bytes(&[nnz], &data)?),
            ("shape.npy", npy_bytes(&[2], &[n as i64, n as i64])?),
            ("format.npy", npy_string("coo")),
        ];
        for (name, bytes) in members {
            zip.start_file(name, opts).map_err(std::io::Error::other)?;
            zip.write_all(&bytes)?;
        }
        zip.finish().map_err(std::io::Error::other)?;
    }
    w.write_all(&cursor.into_inner())
}

/// A 0-d NumPy bytes array (dtype |S3), as scipy stores the sparse format name.
fn npy_string(s: &str) -> Vec<u8> {
    let mut out = npy_header(&format!("|S{}", s.len()), "()");
    out.extend_from_slice(s.as_bytes());
    out
}
