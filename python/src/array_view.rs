//! NumPy arrays over memory a Python object owns: no copy, the owner kept alive by the array.

use numpy::ndarray::{ArrayView, IxDyn, ShapeBuilder};
use numpy::{Element, PyArrayDyn};
use pyo3::prelude::*;

/// An array of `shape` whose element `i` (in row-major index order) lies `strides` elements
/// apart per axis from `ptr`, as the base of which `owner` is kept alive; read-only unless
/// `writeable`.
///
/// # Safety
/// Every element the shape and strides reach must lie inside one allocation that `owner`
/// keeps at the same address, holding valid values of `T`, for as long as `owner` lives.
pub(crate) unsafe fn array_over<'py, T: Element>(
    owner: &Bound<'py, PyAny>,
    ptr: *const T,
    shape: &[usize],
    strides: &[usize],
    writeable: bool,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let dim = IxDyn(shape).strides(IxDyn(strides));
    // SAFETY: the caller guarantees that every element reached lies in `owner`'s allocation.
    let view = unsafe { ArrayView::from_shape_ptr(dim, ptr) };
    // SAFETY: the view's memory stays valid while `owner` lives, and the array holds `owner`.
    let array = unsafe { PyArrayDyn::borrow_from_array(&view, owner.clone()) };
    if !writeable {
        let kwargs = pyo3::types::PyDict::new(owner.py());
        kwargs.set_item("write", false)?;
        array.call_method("setflags", (), Some(&kwargs))?;
    }
    Ok(array)
}
