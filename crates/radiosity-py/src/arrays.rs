//! numpy arrays over the core's buffers. A view borrows a buffer owned by a frozen Python object
//! (its `base`), so it costs no copy and stays valid while the array lives; views are read-only,
//! since the core's results are shared. Owned buffers are moved into numpy, not copied.

use glam::DVec3;
use numpy::ndarray::{Array, ArrayView, Dimension, IntoDimension};
use numpy::{Element, PyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn read_only<'py, T: Element, D: Dimension>(a: Bound<'py, PyArray<T, D>>) -> PyResult<Bound<'py, PyArray<T, D>>> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

/// A read-only view of `data` with `shape`, kept alive by `owner`.
///
/// # Safety
/// `data` must be owned by `owner` and never be changed or moved while `owner` lives (the
/// owner is a frozen pyclass holding the buffer).
pub unsafe fn view<'py, T: Element, Sh: IntoDimension>(
    owner: &Bound<'py, PyAny>,
    data: &[T],
    shape: Sh,
) -> PyResult<Bound<'py, PyArray<T, Sh::Dim>>> {
    let v = ArrayView::from_shape(shape, data).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    read_only(PyArray::borrow_from_array(&v, owner.clone()))
}

/// A read-only (n, 3) float64 view of points or vectors.
///
/// # Safety
/// As for [`view`].
pub unsafe fn view_points<'py>(owner: &Bound<'py, PyAny>, data: &[DVec3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    // DVec3 is #[repr(C)] { x, y, z: f64 } with no padding: n points are 3n contiguous f64
    let flat = std::slice::from_raw_parts(data.as_ptr() as *const f64, data.len() * 3);
    view(owner, flat, [data.len(), 3])
}

/// A read-only (n, k) view of fixed-size index rows.
///
/// # Safety
/// As for [`view`].
pub unsafe fn view_rows<'py, const K: usize>(
    owner: &Bound<'py, PyAny>,
    data: &[[u32; K]],
) -> PyResult<Bound<'py, PyArray2<u32>>> {
    let flat = std::slice::from_raw_parts(data.as_ptr() as *const u32, data.len() * K);
    view(owner, flat, [data.len(), K])
}

/// Moves `data` into a new numpy array of `shape` (no copy).
pub fn owned<'py, T: Element>(py: Python<'py>, data: Vec<T>, shape: [usize; 2]) -> PyResult<Bound<'py, PyArray2<T>>> {
    let a = Array::from_shape_vec(shape, data).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(PyArray::from_owned_array(py, a))
}

/// Moves `data` into a new 1-D numpy array (no copy).
pub fn owned1<T: Element>(py: Python<'_>, data: Vec<T>) -> Bound<'_, PyArray1<T>> {
    PyArray1::from_vec(py, data)
}
