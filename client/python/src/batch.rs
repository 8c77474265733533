//! `Model.batch(op, n)`: a batch written straight into the loaned shared memory through numpy
//! views, and its answer read in place through a read-only view.
//!
//! The views keep their owner (the `Batch` or the `Result`) alive, which keeps the model
//! handle, and with it the shared-memory segments, mapped: a view can never point at unmapped
//! memory. Once a batch is sent its request memory belongs to the transport, so the views
//! handed out are made read-only then (a view derived from them before that stays writable:
//! writing through it after `send` changes nothing the server reads, but may change a later
//! request's memory — do not).

use std::rc::Rc;

use numpy::ndarray::{ArrayView2, ArrayView3, ShapeBuilder};
use numpy::{PyArray2, PyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use torqued_client::{BatchRequest, BatchResponse, ModelHandle, Operation};

use crate::errors::to_py;

/// Runs `f` with the interpreter lock released. `f` and its value stay on this thread:
/// `allow_threads` runs the closure synchronously on the calling thread, so values that are
/// not `Send` (iceoryx2 ports and samples) may go in and come out.
fn without_gil<T>(py: Python<'_>, f: impl FnOnce() -> T) -> T {
    struct OnThisThread<F>(F);
    // SAFETY: `allow_threads` calls the closure on the thread that called it and returns its
    // value there; nothing wrapped here is ever touched by another thread.
    unsafe impl<F> Send for OnThisThread<F> {}
    let job = OnThisThread(f);
    let done = py.allow_threads(move || {
        let job = job;
        OnThisThread((job.0)())
    });
    done.0
}

/// A batch being written in place (``Model.batch(op, n)``): ``q``, ``qd``, ``qdd`` or ``tau``
/// (the operation's inputs) are writeable (n, dof) views onto the request's shared memory,
/// zero until written. ``send()`` sends it and returns the ``BatchResult``; afterwards the
/// views are read-only. Use it on the thread that made it.
#[pyclass(unsendable, module = "torqued")]
pub struct Batch {
    // Declared before `handle`, so dropped first: it borrows the handle.
    request: Option<BatchRequest<'static>>,
    handle: Rc<ModelHandle>,
    op: Operation,
    fields: &'static [&'static str],
    count: usize,
    views: Vec<Py<PyAny>>,
}

impl Batch {
    pub(crate) fn new(
        py: Python<'_>,
        handle: Rc<ModelHandle>,
        op: Operation,
        fields: &'static [&'static str],
        count: usize,
    ) -> PyResult<Batch> {
        // SAFETY: the request borrows the handle, which the `Rc` keeps at one heap address for
        // as long as this `Batch` holds the `Rc`; the request is dropped (or consumed by
        // `send`) before the `Rc` (field order), so the borrow never outlives the handle.
        let handle_ref: &'static ModelHandle = unsafe { &*Rc::as_ptr(&handle) };
        let mut request = handle_ref.batch(op, count).map_err(|e| to_py(py, e))?;
        // Initialise the whole loan now (zeros): the views never show unwritten memory.
        request.values_mut();
        Ok(Batch {
            request: Some(request),
            handle,
            op,
            fields,
            count,
            views: Vec::new(),
        })
    }
}

#[pymethods]
impl Batch {
    /// Configurations in the batch.
    fn __len__(&self) -> usize {
        self.count
    }

    /// The (n, width) view of one input field (``q``: width nq; ``qd``, ``qdd``, ``tau``:
    /// dof).
    fn field<'py>(slf: Bound<'py, Self>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let (ptr, stride, width, count, start) = {
            let mut this = slf.borrow_mut();
            let index = this.fields.iter().position(|f| *f == name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "this {} batch has no field '{name}' (its fields: {})",
                    this.op_name(),
                    this.fields.join(", ")
                ))
            })?;
            let (nq, dof) = (this.handle.nq(), this.handle.dof());
            // q first (nq values), then each further field (dof values).
            let (start, width) = if index == 0 {
                (0, nq)
            } else {
                (nq + (index - 1) * dof, dof)
            };
            let count = this.count;
            let request = this
                .request
                .as_mut()
                .ok_or_else(|| PyRuntimeError::new_err("this batch was sent already"))?;
            let stride = request.stride();
            (
                request.values_mut().as_mut_ptr(),
                stride,
                width,
                count,
                start,
            )
        };
        // SAFETY: the loan holds count · stride initialised values (zeroed at creation), the
        // field of configuration k at k · stride + start, `width` values (start + width ≤
        // stride: the fields' widths add up to the stride); the view covers exactly those.
        // The memory stays mapped as long as the view's base (this Batch, which holds the
        // model handle and the loan) lives.
        let view = unsafe {
            ArrayView2::from_shape_ptr(
                (count, width).strides((stride, 1)),
                ptr.add(start) as *const f64,
            )
        };
        // SAFETY: the memory is not reallocated while the Batch lives (it is shared memory).
        let array = unsafe { PyArray2::borrow_from_array(&view, slf.clone().into_any()) };
        slf.borrow_mut()
            .views
            .push(array.clone().into_any().unbind());
        Ok(array.into_any())
    }

    /// Joint positions q (rad, m): writeable (n, dof) view.
    #[getter]
    fn q<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(slf, "q")
    }

    /// Joint velocities q̇ (rad/s, m/s): writeable (n, dof) view.
    #[getter]
    fn qd<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(slf, "qd")
    }

    /// Joint accelerations q̈ (rad/s², m/s²): writeable (n, dof) view (rnea).
    #[getter]
    fn qdd<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(slf, "qdd")
    }

    /// Joint torques τ (N·m, N): writeable (n, dof) view (forward).
    #[getter]
    fn tau<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::field(slf, "tau")
    }

    /// Sends the batch and waits for the answer (the interpreter lock released meanwhile).
    fn send(&mut self, py: Python<'_>) -> PyResult<BatchResult> {
        let request = self
            .request
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("this batch was sent already"))?;
        for view in self.views.drain(..) {
            view.bind(py)
                .getattr("flags")?
                .setattr("writeable", false)?;
        }
        let response = without_gil(py, || request.submit().and_then(|pending| pending.wait()))
            .map_err(|e| to_py(py, e))?;
        Ok(BatchResult {
            response,
            _handle: self.handle.clone(),
            op: self.op,
            dof: self.handle.dof(),
        })
    }
}

impl Batch {
    fn op_name(&self) -> &'static str {
        match self.op {
            Operation::InverseDynamics => "rnea",
            Operation::Gravity => "gravity",
            Operation::MassMatrix => "mass_matrix",
            Operation::NonlinearEffects => "nle",
            Operation::ForwardDynamics => "forward",
            Operation::Echo => "echo",
            Operation::SetPayload => "set_payload",
            Operation::Frames => "frames",
            Operation::Jacobian => "jacobian",
            Operation::CenterOfMass => "com",
        }
    }
}

/// The answer to a ``Batch``, read in place: ``values`` is a read-only view onto the response
/// in shared memory, (n, dof) — or (n, dof, dof) for the mass matrix — valid while this object
/// (or any view of it) lives. ``tau``, ``qdd`` and ``M`` name the same view.
#[pyclass(unsendable, module = "torqued")]
pub struct BatchResult {
    response: BatchResponse,
    // Keeps the port, and so the response's segment, alive as long as the response.
    _handle: Rc<ModelHandle>,
    op: Operation,
    dof: usize,
}

#[pymethods]
impl BatchResult {
    fn __len__(&self) -> usize {
        self.response.count()
    }

    /// The results, read-only, in shared memory.
    #[getter]
    fn values<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let (ptr, count, dof, op) = {
            let this = slf.borrow();
            (
                this.response.as_slice().as_ptr(),
                this.response.count(),
                this.dof,
                this.op,
            )
        };
        let owner = slf.clone().into_any();
        // SAFETY: the response holds count · output-stride initialised values (checked by the
        // client when it arrived) and stays mapped, unchanged, while this object lives: it is
        // the view's base.
        let array = unsafe {
            if op == Operation::MassMatrix {
                let view = ArrayView3::from_shape_ptr((count, dof, dof), ptr);
                PyArray3::borrow_from_array(&view, owner).into_any()
            } else {
                let view = ArrayView2::from_shape_ptr((count, dof), ptr);
                PyArray2::borrow_from_array(&view, owner).into_any()
            }
        };
        array.getattr("flags")?.setattr("writeable", false)?;
        Ok(array)
    }

    /// τ (N·m, N), the same view as ``values``.
    #[getter]
    fn tau<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::values(slf)
    }

    /// q̈ (rad/s², m/s²), the same view as ``values``.
    #[getter]
    fn qdd<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::values(slf)
    }

    /// M (dof × dof per configuration), the same view as ``values``.
    #[getter(M)]
    fn mass_matrix<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::values(slf)
    }

    /// Time the server spent computing (s).
    #[getter]
    fn compute_seconds(&self) -> f64 {
        self.response.compute_time().as_secs_f64()
    }
}
