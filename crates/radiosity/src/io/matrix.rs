//! Writing view-factor matrices: CSV (with names), NPY (dense float64) and NPZ (sparse COO in
//! the layout of `scipy.sparse.save_npz`, so `scipy.sparse.load_npz` reads it). Rows come from a
//! callback as their non-zeros, so a large matrix is streamed to disk row by row and never held
//! twice (nor dense). Also sparse CSR blocks with metadata (view-factor shards), written and
//! read back.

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

/// A callback that puts row i's non-zeros (column, value), by increasing column, into a buffer.
pub type SparseRow<'a> = &'a (dyn Fn(usize, &mut Vec<(usize, f64)>) + Sync);

/// Row i of `row` as n dense values.
fn dense_row(row: SparseRow, i: usize, n: usize, sparse: &mut Vec<(usize, f64)>, out: &mut Vec<f64>) {
    row(i, sparse);
    out.clear();
    out.resize(n, 0.0);
    for &(j, v) in sparse.iter() {
        out[j] = v;
    }
}

/// Writes an n × n matrix whose row i's non-zeros are produced by `row(i, &mut buf)`; `names`
/// label rows and columns in CSV. For NPZ only entries with |value| > `threshold` are kept.
pub fn write_matrix(path: &Path, names: &[String], threshold: f64, row: SparseRow) -> Result<()> {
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

fn write_csv(w: &mut dyn Write, names: &[String], row: SparseRow) -> std::io::Result<()> {
    write!(w, "from\\to")?;
    for n in names {
        write!(w, ",{}", csv_field(n))?;
    }
    writeln!(w)?;
    let (mut sparse, mut buf) = (Vec::new(), Vec::with_capacity(names.len()));
    for (i, name) in names.iter().enumerate() {
        dense_row(row, i, names.len(), &mut sparse, &mut buf);
        write!(w, "{}", csv_field(name))?;
        for v in &buf {
            // shortest representation that reads back to the same f64
            write!(w, ",{v:?}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn write_npy_rows(w: &mut dyn Write, n: usize, row: SparseRow) -> std::io::Result<()> {
    // the header by hand (the format is five lines of spec), then each row as raw little-endian
    // bytes: a third of the time of serialising value by value, which matters at 26 M values
    w.write_all(&npy_header("<f8", &format!("({n}, {n})")))?;
    let (mut sparse, mut buf) = (Vec::new(), Vec::with_capacity(n));
    let mut bytes = Vec::with_capacity(n * 8);
    for i in 0..n {
        dense_row(row, i, n, &mut sparse, &mut buf);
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

fn write_npz(w: &mut dyn Write, n: usize, threshold: f64, row: SparseRow) -> std::io::Result<()> {
    // Step: collect the kept entries (the sparse matrix is what is held, not the dense one)
    let (mut rows, mut cols, mut data) = (Vec::new(), Vec::new(), Vec::new());
    let mut buf = Vec::new();
    for i in 0..n {
        row(i, &mut buf);
        for &(j, v) in buf.iter() {
            if v.abs() > threshold {
                rows.push(i as i32);
                cols.push(j as i32);
                data.push(v);
            }
        }
    }
    // Step: a zip of .npy members, stored, as scipy.sparse.save_npz(compressed=False) writes
    let nnz = data.len() as u64;
    let members = vec![
        ("row.npy".to_string(), npy_bytes(&[nnz], &rows)?),
        ("col.npy".into(), npy_bytes(&[nnz], &cols)?),
        ("data.npy".into(), npy_bytes(&[nnz], &data)?),
        ("shape.npy".into(), npy_bytes(&[2], &[n as i64, n as i64])?),
        ("format.npy".into(), npy_string("coo")),
    ];
    w.write_all(&zip_members(members)?)
}

/// A zip of `members` (name, bytes), stored, with fixed timestamps (equal inputs, equal bytes).
fn zip_members(members: Vec<(String, Vec<u8>)>) -> std::io::Result<Vec<u8>> {
    let mut cursor = std::io::Cursor::new(Vec::new());
    {
        let mut zip = zip::ZipWriter::new(&mut cursor);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default());
        for (name, bytes) in members {
            zip.start_file(name, opts).map_err(std::io::Error::other)?;
            zip.write_all(&bytes)?;
        }
        zip.finish().map_err(std::io::Error::other)?;
    }
    Ok(cursor.into_inner())
}

/// A sparse block in CSR as scipy.sparse writes it (`scipy.sparse.load_npz` reads it as a
/// `csr_matrix`), with row areas and a text member (e.g. JSON metadata) beside it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsrBlock {
    /// Rows and columns.
    pub shape: [usize; 2],
    pub indptr: Vec<u64>,
    pub indices: Vec<u32>,
    pub data: Vec<f32>,
    /// One value per row (`area.npy`).
    pub area: Vec<f64>,
    /// The text of `meta.json`.
    pub meta: String,
}

/// The NPZ bytes of `block`: `data`, `indices`, `indptr`, `shape`, `format` ("csr"), `area.npy`
/// and `meta.json`.
pub fn csr_npz_bytes(block: &CsrBlock) -> std::io::Result<Vec<u8>> {
    let nnz = block.data.len() as u64;
    let indptr: Vec<i64> = block.indptr.iter().map(|&k| k as i64).collect();
    let indices: Vec<i32> = block.indices.iter().map(|&j| j as i32).collect();
    let rows = block.indptr.len() as u64;
    zip_members(vec![
        ("data.npy".into(), npy_bytes(&[nnz], &block.data)?),
        ("indices.npy".into(), npy_bytes(&[nnz], &indices)?),
        ("indptr.npy".into(), npy_bytes(&[rows], &indptr)?),
        (
            "shape.npy".into(),
            npy_bytes(&[2], &[block.shape[0] as i64, block.shape[1] as i64])?,
        ),
        ("format.npy".into(), npy_string("csr")),
        ("area.npy".into(), npy_bytes(&[block.area.len() as u64], &block.area)?),
        ("meta.json".into(), block.meta.clone().into_bytes()),
    ])
}

/// Reads what [`csr_npz_bytes`] wrote; `what` names the bytes in errors (a file, a shard).
pub fn read_csr_npz(bytes: &[u8], what: &str) -> Result<CsrBlock> {
    let bad = |message: String| Error::Invalid {
        message: format!("{what}: {message}"),
        hint: "give a shard written by `radiosity viewfactors --rows` (or radiosity.distributed)".into(),
    };
    let mut zip =
        zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| bad(format!("not an NPZ (zip) file: {e}")))?;
    let mut member = |name: &str| -> Result<Vec<u8>> {
        let mut f = zip.by_name(name).map_err(|_| bad(format!("has no member {name}")))?;
        let mut out = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut out).map_err(|e| bad(format!("cannot read {name}: {e}")))?;
        Ok(out)
    };
    fn array<T: npyz::Deserialize>(bytes: Vec<u8>, name: &str, bad: &dyn Fn(String) -> Error) -> Result<Vec<T>> {
        npyz::NpyFile::new(&bytes[..])
            .and_then(|f| f.into_vec::<T>())
            .map_err(|e| bad(format!("{name} is not the expected array: {e}")))
    }
    let data: Vec<f32> = array(member("data.npy")?, "data.npy", &bad)?;
    let indices: Vec<i32> = array(member("indices.npy")?, "indices.npy", &bad)?;
    let indptr: Vec<i64> = array(member("indptr.npy")?, "indptr.npy", &bad)?;
    let shape: Vec<i64> = array(member("shape.npy")?, "shape.npy", &bad)?;
    let area: Vec<f64> = array(member("area.npy")?, "area.npy", &bad)?;
    let meta = String::from_utf8(member("meta.json")?).map_err(|_| bad("meta.json is not UTF-8".into()))?;
    // Step: the CSR must be consistent before anyone indexes with it
    let (rows, cols) = match shape[..] {
        [r, c] if r >= 0 && c >= 0 => (r as usize, c as usize),
        _ => return Err(bad("shape.npy is not two sizes".into())),
    };
    let ok = indptr.len() == rows + 1
        && area.len() == rows
        && indices.len() == data.len()
        && indptr.first() == Some(&0)
        && indptr.last() == Some(&(data.len() as i64))
        && indptr.windows(2).all(|w| w[0] <= w[1])
        && indptr.windows(2).all(|w| {
            let row = &indices[w[0] as usize..w[1] as usize];
            row.iter().all(|&j| j >= 0 && (j as usize) < cols) && row.windows(2).all(|p| p[0] < p[1])
        });
    if !ok {
        return Err(bad(
            "its CSR arrays do not agree with each other (a damaged shard)".into()
        ));
    }
    Ok(CsrBlock {
        shape: [rows, cols],
        indptr: indptr.into_iter().map(|k| k as u64).collect(),
        indices: indices.into_iter().map(|j| j as u32).collect(),
        data,
        area,
        meta,
    })
}

/// A 0-d NumPy bytes array (dtype |S3), as scipy stores the sparse format name.
fn npy_string(s: &str) -> Vec<u8> {
    let mut out = npy_header(&format!("|S{}", s.len()), "()");
    out.extend_from_slice(s.as_bytes());
    out
}
