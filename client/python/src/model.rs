//! `torqued.Model`: one served model; every call takes numpy arrays of shape (dof,) for one
//! configuration or (n, dof) for a batch of n, and returns a new numpy array.

use pyo3::prelude::*;
use torqued_client::{
    ClientError, Friction, KinematicsQuery, Loads, ModelHandle, Operation, Payload, Reference,
    Wrench, ZenohModel,
};

use crate::arrays::{configurations, float_array, into_array, shape, values};
use crate::batch::Batch;
use crate::connections::{handle, with_handle, with_zenoh_model, Target};
use crate::errors::to_py;

/// A model served by a torqued server: its description, and its dynamics computed by the
/// server. Arrays are float64 in the model's dof order (``joint_names``), SI units: q in rad
/// (m for prismatic joints), q̇ in rad/s (m/s), q̈ in rad/s² (m/s²), τ in N·m (N).
///
/// Every call takes arrays of shape ``(dof,)`` (one configuration) or ``(n, dof)`` (a batch of
/// n, sent as one request and evaluated on the server's SIMD lanes and cores); other real
/// dtypes are converted, anything else is a ``TypeError``. The inputs are copied once, into
/// the request's shared memory, and the result once, out of the response. The interpreter
/// lock is released while the server computes.
#[pyclass(frozen, module = "torqued")]
pub struct Model {
    pub(crate) target: Target,
    pub(crate) info: torqued_client::CatalogModel,
}

impl Model {
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        op: Operation,
        inputs: &[(&str, &Bound<'py, PyAny>)],
    ) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate_loaded(py, op, inputs, None)
    }

    fn evaluate_loaded<'py>(
        &self,
        py: Python<'py>,
        op: Operation,
        inputs: &[(&str, &Bound<'py, PyAny>)],
        loads: Option<Loads>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.info.dof;
        let arrays = inputs
            .iter()
            .map(|(name, value)| float_array(py, value, name))
            .collect::<PyResult<Vec<_>>>()?;
        // q has nq values per configuration (one more than dof with a free-flyer), the others
        // dof.
        let width = |name: &str| if name == "q" { self.info.nq } else { dof };
        let first_shape = shape(&arrays[0]);
        let batch = configurations(&first_shape, width(inputs[0].0), inputs[0].0)
            .map_err(|e| self.explain_layout(py, e))?;
        for (array, (name, _)) in arrays.iter().zip(inputs).skip(1) {
            let this = configurations(&shape(array), width(name), name)?;
            if this != batch {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{name} has shape {:?} but {} has shape {first_shape:?}",
                    shape(array),
                    inputs[0].0
                )));
            }
        }
        let fields: Vec<&[f64]> = arrays.iter().map(values).collect();
        let (target, name) = (&self.target, self.info.name.as_str());
        let result = match &target.zenoh {
            Some(zenoh) => {
                let loads = loads.unwrap_or_default();
                py.allow_threads(|| {
                    with_zenoh_model(zenoh, target.options, name, |model| {
                        run_over_zenoh(model, op, &fields, batch.unwrap_or(1), &loads)
                    })
                })
            }
            None => py.allow_threads(|| {
                with_handle(target, name, |handle| {
                    run(handle, op, &fields, batch, loads.as_ref())
                })
            }),
        };
        let values = result.map_err(|e| to_py(py, e))?;
        let result_shape: Vec<usize> = match (batch, op) {
            (None, Operation::MassMatrix) => vec![dof, dof],
            (None, _) => vec![dof],
            (Some(n), Operation::MassMatrix) => vec![n, dof, dof],
            (Some(n), _) => vec![n, dof],
        };
        into_array(py, values, &result_shape)
    }
}

impl Model {
    /// A shape error about q, with the free-flyer's layout spelled out where the model has one.
    fn explain_layout(&self, py: Python<'_>, error: PyErr) -> PyErr {
        if self.info.root_joint != "free-flyer" {
            return error;
        }
        let message = format!(
            "{}; this model floats (free-flyer): q has nq = {} values per configuration, the \
             base's [x, y, z, qx, qy, qz, qw] (unit quaternion, scalar last) then the {} \
             joints, and q̇, q̈, τ have nv = {} (the base's linear and angular part first, base \
             frame)",
            error.value(py),
            self.info.nq,
            self.info.joints.len(),
            self.info.dof
        );
        pyo3::exceptions::PyValueError::new_err(message)
    }
}

/// The error of a call a Zenoh client does not offer.
fn over_zenoh_unsupported(what: &str) -> PyErr {
    pyo3::exceptions::PyNotImplementedError::new_err(format!(
        "{what} are not offered over Zenoh (Client(zenoh=...)): ask the local server"
    ))
}

impl Model {
    /// Refuses a call that a Zenoh client does not offer.
    fn local_only(&self, what: &str) -> PyResult<()> {
        match self.target.zenoh {
            Some(_) => Err(over_zenoh_unsupported(what)),
            None => Ok(()),
        }
    }
}

/// `count` configurations of `fields` (each `count` rows, configuration-major) as one batch
/// of a fleet over Zenoh, split across its servers.
fn run_over_zenoh(
    model: &ZenohModel,
    op: Operation,
    fields: &[&[f64]],
    count: usize,
    loads: &Loads,
) -> Result<Vec<f64>, ClientError> {
    let widths: Vec<usize> = fields.iter().map(|f| f.len() / count.max(1)).collect();
    let stride: usize = widths.iter().sum();
    let mut inputs = Vec::with_capacity(count * stride);
    for k in 0..count {
        for (field, &width) in fields.iter().zip(&widths) {
            inputs.extend_from_slice(&field[k * width..(k + 1) * width]);
        }
    }
    let mut out = vec![0.0; count * op.output_stride(model.dof())];
    model.evaluate_with(op, &inputs, loads, &mut out)?;
    Ok(out)
}

/// What a kinematics call asks of the server.
enum KinematicsCall {
    Frame(String),
    Jacobian(String, Reference),
    CenterOfMass,
}

impl Model {
    /// A kinematics call at q (shape (nq,) or (n, nq)): its flat results and the batch size.
    fn kinematics_values(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        call: &KinematicsCall,
    ) -> PyResult<(Vec<f64>, Option<usize>)> {
        let array = float_array(py, q, "q")?;
        let batch = configurations(&shape(&array), self.info.nq, "q")
            .map_err(|e| self.explain_layout(py, e))?;
        let q = values(&array);
        let (target, name) = (&self.target, self.info.name.as_str());
        if let Some(zenoh) = &target.zenoh {
            let result = py.allow_threads(|| {
                with_zenoh_model(zenoh, target.options, name, |model| {
                    let query = match call {
                        KinematicsCall::Frame(link) => model.frames_query(&[link.as_str()])?,
                        KinematicsCall::Jacobian(link, reference) => {
                            model.jacobian_query(link, *reference)?
                        }
                        KinematicsCall::CenterOfMass => KinematicsQuery::CenterOfMass,
                    };
                    let mut out = vec![0.0; batch.unwrap_or(1) * query.output_stride(model.dof())];
                    model.evaluate_kinematics(&query, q, &mut out)?;
                    Ok(out)
                })
            });
            return Ok((result.map_err(|e| to_py(py, e))?, batch));
        }
        let result = py.allow_threads(|| {
            with_handle(target, name, |handle| {
                let query = match call {
                    KinematicsCall::Frame(link) => handle.frames_query(&[link.as_str()])?,
                    KinematicsCall::Jacobian(link, reference) => {
                        handle.jacobian_query(link, *reference)?
                    }
                    KinematicsCall::CenterOfMass => KinematicsQuery::CenterOfMass,
                };
                let count = batch.unwrap_or(1);
                let mut request = handle.kinematics_batch(&query, count)?;
                request.write_all(q)?;
                Ok(request.send()?.as_slice().to_vec())
            })
        });
        Ok((result.map_err(|e| to_py(py, e))?, batch))
    }
}

/// One request: a single configuration (`batch` None) or a batch, written field by field
/// straight into the loaned request.
fn run(
    handle: &ModelHandle,
    op: Operation,
    fields: &[&[f64]],
    batch: Option<usize>,
    loads: Option<&Loads>,
) -> Result<Vec<f64>, ClientError> {
    let dof = handle.dof();
    let widths: Vec<usize> = (0..fields.len())
        .map(|k| if k == 0 { handle.nq() } else { dof })
        .collect();
    // Without loads, the same requests as the plain calls (no friction switch, no wrench).
    let no_loads = Loads::default();
    let loads = loads.unwrap_or(&no_loads);
    let Some(count) = batch else {
        let mut out = vec![0.0; op.output_stride(dof)];
        match (op, fields) {
            (Operation::InverseDynamics, [q, qd, qdd]) => {
                handle.inverse_dynamics_with(q, qd, qdd, loads, &mut out)?
            }
            (Operation::Gravity, [q]) => handle.gravity(q, &mut out)?,
            (Operation::MassMatrix, [q]) => handle.mass_matrix(q, &mut out)?,
            (Operation::NonlinearEffects, [q, qd]) => {
                handle.nonlinear_effects_with(q, qd, loads, &mut out)?
            }
            (Operation::ForwardDynamics, [q, qd, tau]) => {
                handle.forward_dynamics_with(q, qd, tau, loads, &mut out)?
            }
            _ => unreachable!("each method passes its operation's fields"),
        }
        return Ok(out);
    };
    // A large batch goes as a few requests in flight: the server computes the first while
    // this thread writes the next, and this thread reads answers while the server computes.
    let parts = (count / PIPELINE_FROM).clamp(1, MAX_PARTS);
    let per_part = count.div_ceil(parts);
    let mut pending = Vec::with_capacity(parts);
    let mut slices: [&[f64]; 3] = [&[]; 3];
    for start in (0..count).step_by(per_part) {
        let end = (start + per_part).min(count);
        let mut request = handle.batch_with(op, end - start, loads)?;
        for k in start..end {
            for ((slice, field), width) in slices.iter_mut().zip(fields).zip(&widths) {
                *slice = &field[k * width..(k + 1) * width];
            }
            request.push_fields(&slices[..fields.len()])?;
        }
        pending.push(request.submit()?);
    }
    let mut out = Vec::with_capacity(count * op.output_stride(dof));
    for part in pending {
        out.extend_from_slice(part.wait()?.as_slice());
    }
    Ok(out)
}

/// The loads of a call's keywords (`None` when it has none).
fn loads_of(
    wrenches: Option<std::collections::BTreeMap<String, [f64; 6]>>,
    friction: Option<bool>,
) -> Option<Loads> {
    if wrenches.is_none() && friction.is_none() {
        return None;
    }
    Some(Loads {
        friction: match friction {
            None => Friction::ServerDefault,
            Some(true) => Friction::On,
            Some(false) => Friction::Off,
        },
        wrenches: wrenches
            .unwrap_or_default()
            .into_iter()
            .map(|(link, w)| Wrench {
                link,
                force: [w[0], w[1], w[2]],
                moment: [w[3], w[4], w[5]],
            })
            .collect(),
    })
}

/// Batches of at least twice this many configurations are sent in parts.
const PIPELINE_FROM: usize = 1024;
/// At most this many parts (each client may have 16 requests in flight).
const MAX_PARTS: usize = 4;

#[pymethods]
impl Model {
    /// The model's name on the server.
    #[getter]
    fn name(&self) -> &str {
        &self.info.name
    }

    /// Degrees of freedom: the length of every q̇, q̈ and τ vector (``nv``), and of q where
    /// the base is fixed.
    #[getter]
    fn dof(&self) -> usize {
        self.info.dof
    }

    /// The length of q̇, q̈ and τ (the same as ``dof``).
    #[getter]
    fn nv(&self) -> usize {
        self.info.dof
    }

    /// The length of q: ``dof``, or ``dof + 1`` with a free-flyer root joint, whose q is
    /// ``[x, y, z, qx, qy, qz, qw, joints...]`` (base position in the world in m, unit
    /// quaternion world_from_base, scalar last) and whose q̇, q̈, τ start with the base's
    /// linear and angular entries in the base frame (Pinocchio's layout).
    #[getter]
    fn nq(&self) -> usize {
        self.info.nq
    }

    /// ``"fixed"`` (the root link welded to the world) or ``"free-flyer"`` (a floating base).
    #[getter]
    fn root_joint(&self) -> &str {
        &self.info.root_joint
    }

    /// Joint names, in the order of every vector (for URDF models Pinocchio's order).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.info.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Joint types (``revolute``, ``continuous`` or ``prismatic``), in dof order.
    #[getter]
    fn joint_types(&self) -> Vec<String> {
        self.info.joints.iter().map(|j| j.kind.clone()).collect()
    }

    /// Position limits ``(lower, upper)`` per joint (rad or m; ``None`` where the model gives
    /// none).
    #[getter]
    fn limits(&self) -> Vec<(Option<f64>, Option<f64>)> {
        self.info
            .joints
            .iter()
            .map(|j| (j.lower, j.upper))
            .collect()
    }

    /// Gravitational acceleration in the world frame (m/s²).
    #[getter]
    fn gravity_vector(&self) -> (f64, f64, f64) {
        let [x, y, z] = self.info.gravity;
        (x, y, z)
    }

    /// Total mass of the links (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.info.total_mass
    }

    /// Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (RNEA).
    ///
    /// q (rad, m), qd (rad/s, m/s), qdd (rad/s², m/s²): shape (dof,) or (n, dof), all the
    /// same. Returns τ (N·m, N) of the same shape.
    ///
    /// ``wrenches``: ``{link: (fx, fy, fz, mx, my, mz)}``, what the environment applies to each
    /// link, in the link's frame (N; N·m about the link origin): τ then produces q̈ while they
    /// act. ``friction``: ``True``/``False`` switches the model file's joint friction on or off
    /// (``None``: as the server was started). For an (n, dof) input they apply to every
    /// configuration.
    #[pyo3(signature = (q, qd, qdd, *, wrenches=None, friction=None))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        wrenches: Option<std::collections::BTreeMap<String, [f64; 6]>>,
        friction: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate_loaded(
            py,
            Operation::InverseDynamics,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            loads_of(wrenches, friction),
        )
    }

    /// The placement world_from_link of ``link`` in the world: ``(R, p)`` with R the rotation
    /// (3, 3) (the link's axes are its columns) and p its origin (3,), m; for q of shape
    /// (n, nq), ``(R (n, 3, 3), p (n, 3))``. Any link of ``links``, those merged into a body by
    /// fixed joints included; an unknown name raises ``ValueError`` listing them.
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: String,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (flat, batch) = self.kinematics_values(py, q, &KinematicsCall::Frame(link))?;
        let rotation: Vec<f64> = flat.chunks(12).flat_map(|c| c[..9].to_vec()).collect();
        let origin: Vec<f64> = flat.chunks(12).flat_map(|c| c[9..].to_vec()).collect();
        let (r_shape, p_shape) = match batch {
            None => (vec![3, 3], vec![3]),
            Some(n) => (vec![n, 3, 3], vec![n, 3]),
        };
        Ok((
            into_array(py, rotation, &r_shape)?,
            into_array(py, origin, &p_shape)?,
        ))
    }

    /// The frame Jacobian of ``link``: (6, nv), rows [linear (m/s); angular (rad/s)] per unit
    /// of q̇, or (n, 6, nv) for q of shape (n, nq). ``reference`` is Pinocchio's
    /// ``ReferenceFrame``: ``"world"``, ``"local"`` or ``"local-world-aligned"`` (the
    /// default: the velocity of the link origin in world axes).
    #[pyo3(signature = (q, link, reference="local-world-aligned"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: String,
        reference: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let reference: Reference = reference
            .parse()
            .map_err(pyo3::exceptions::PyValueError::new_err)?;
        let call = KinematicsCall::Jacobian(link, reference);
        let (flat, batch) = self.kinematics_values(py, q, &call)?;
        let n = self.info.dof;
        let result_shape = match batch {
            None => vec![6, n],
            Some(count) => vec![count, 6, n],
        };
        into_array(py, flat, &result_shape)
    }

    /// The centre of mass of the moving bodies in the world (m): (3,), or (n, 3) for q of
    /// shape (n, nq). A fixed root link is not counted, a floating base is (as Pinocchio's
    /// ``centerOfMass``).
    fn com<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let (flat, batch) = self.kinematics_values(py, q, &KinematicsCall::CenterOfMass)?;
        let stride = 3 + 3 * self.info.dof;
        let com: Vec<f64> = flat.chunks(stride).flat_map(|c| c[..3].to_vec()).collect();
        let result_shape = match batch {
            None => vec![3],
            Some(count) => vec![count, 3],
        };
        into_array(py, com, &result_shape)
    }

    /// The Jacobian of the centre of mass: (3, nv) (m/s per unit of q̇), or (n, 3, nv).
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (flat, batch) = self.kinematics_values(py, q, &KinematicsCall::CenterOfMass)?;
        let n = self.info.dof;
        let jacobian: Vec<f64> = flat
            .chunks(3 + 3 * n)
            .flat_map(|c| c[3..].to_vec())
            .collect();
        let result_shape = match batch {
            None => vec![3, n],
            Some(count) => vec![count, 3, n],
        };
        into_array(py, jacobian, &result_shape)
    }

    /// Gravity torques g(q) (N·m, N): q shape (dof,) or (n, dof); returns the same shape.
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate(py, Operation::Gravity, &[("q", q)])
    }

    /// The joint-space mass matrix M(q): q shape (dof,) gives (dof, dof), (n, dof) gives
    /// (n, dof, dof). Symmetric positive definite; kg·m² between revolute joints, kg between
    /// prismatic ones.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate(py, Operation::MassMatrix, &[("q", q)])
    }

    /// Nonlinear effects C(q, q̇) q̇ + g(q) (N·m, N): q, qd shape (dof,) or (n, dof); returns
    /// the same shape.
    /// ``wrenches`` and ``friction`` as for ``rnea``.
    #[pyo3(signature = (q, qd, *, wrenches=None, friction=None))]
    fn nle<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        wrenches: Option<std::collections::BTreeMap<String, [f64; 6]>>,
        friction: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate_loaded(
            py,
            Operation::NonlinearEffects,
            &[("q", q), ("qd", qd)],
            loads_of(wrenches, friction),
        )
    }

    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) (rad/s², m/s²): q, qd, tau (N·m,
    /// N) shape (dof,) or (n, dof); returns the same shape. ``wrenches`` and ``friction`` as
    /// for ``rnea`` (the motion under τ while the wrenches act).
    #[pyo3(signature = (q, qd, tau, *, wrenches=None, friction=None))]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        wrenches: Option<std::collections::BTreeMap<String, [f64; 6]>>,
        friction: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.evaluate_loaded(
            py,
            Operation::ForwardDynamics,
            &[("q", q), ("qd", qd), ("tau", tau)],
            loads_of(wrenches, friction),
        )
    }

    /// The links, by name (what ``wrenches`` and payloads name).
    #[getter]
    fn links(&self) -> Vec<String> {
        self.info.links.clone()
    }

    /// The version of the model this thread's last answer was computed with: 0 as loaded, one
    /// more after each of this thread's payload changes on the model (and after each change
    /// of any client's on a server started with ``--shared-payloads``).
    #[getter]
    fn model_version(&self, py: Python<'_>) -> PyResult<u32> {
        if let Some(zenoh) = &self.target.zenoh {
            return with_zenoh_model(zenoh, self.target.options, &self.info.name, |m| {
                Ok(m.model_version())
            })
            .map_err(|e| to_py(py, e));
        }
        with_handle(&self.target, &self.info.name, |h| Ok(h.model_version()))
            .map_err(|e| to_py(py, e))
    }

    /// Fixes a payload to ``link`` (a tool change), replacing the one it had: ``mass`` (kg),
    /// ``com`` the centre of mass in the link frame (m), ``inertia`` about the centre of mass
    /// in the link's axes, ``(ixx, ixy, ixz, iyy, iyz, izz)`` (kg·m²). Returns the model's new
    /// version. The payload belongs to this thread's handle on the model (each thread has its
    /// own; a new ``Client`` on the thread opens new ones, without it): only its calls see it,
    /// no other client's, unless the server was started with ``--shared-payloads``, where it
    /// is every client's. Implausible payloads are refused (``Rejected``, the message naming
    /// the bound): mass not positive or above 100 × the model's mass (at most 10,000 kg), the
    /// centre of mass beyond 10 m of the link's origin, a non-physical inertia.
    #[pyo3(signature = (link, mass, com=(0.0, 0.0, 0.0), inertia=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)))]
    fn set_payload(
        &self,
        py: Python<'_>,
        link: &str,
        mass: f64,
        com: (f64, f64, f64),
        inertia: (f64, f64, f64, f64, f64, f64),
    ) -> PyResult<u32> {
        self.local_only("payloads")?;
        let payload = Payload {
            mass,
            com: [com.0, com.1, com.2],
            inertia: [
                inertia.0, inertia.1, inertia.2, inertia.3, inertia.4, inertia.5,
            ],
        };
        let (target, name) = (&self.target, self.info.name.as_str());
        py.allow_threads(|| with_handle(target, name, |h| h.set_payload(link, payload)))
            .map_err(|e| to_py(py, e))
    }

    /// Removes the payload of ``link`` (this thread's, as ``set_payload``); returns the model's
    /// new version.
    fn clear_payload(&self, py: Python<'_>, link: &str) -> PyResult<u32> {
        self.local_only("payloads")?;
        let (target, name) = (&self.target, self.info.name.as_str());
        py.allow_threads(|| with_handle(target, name, |h| h.clear_payload(link)))
            .map_err(|e| to_py(py, e))
    }

    /// A batch of ``n`` configurations written in place: ``op`` is ``"rnea"``, ``"gravity"``,
    /// ``"mass_matrix"`` (or ``"mass-matrix"``, as torquectl spells it), ``"nle"`` or
    /// ``"forward"``; fill ``batch.q`` (and ``qd``, ``qdd`` or
    /// ``tau``, the operation's inputs), writeable (n, dof) views onto shared memory, then
    /// ``result = batch.send()``: ``result.values`` (also ``tau``, ``qdd``, ``M``) is a
    /// read-only view onto the answer in shared memory, valid while ``result`` lives.
    fn batch(&self, py: Python<'_>, op: &str, n: usize) -> PyResult<Batch> {
        let (operation, fields): (Operation, &'static [&'static str]) = match op {
            "rnea" => (Operation::InverseDynamics, &["q", "qd", "qdd"]),
            "gravity" => (Operation::Gravity, &["q"]),
            "mass_matrix" | "mass-matrix" => (Operation::MassMatrix, &["q"]),
            "nle" => (Operation::NonlinearEffects, &["q", "qd"]),
            "forward" => (Operation::ForwardDynamics, &["q", "qd", "tau"]),
            _ => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "unknown operation '{op}' (rnea, gravity, mass_matrix, nle or forward)"
                )))
            }
        };
        self.local_only("zero-copy batches")?;
        let handle = handle(&self.target, &self.info.name).map_err(|e| to_py(py, e))?;
        Batch::new(py, handle, operation, fields, n)
    }

    fn __repr__(&self) -> String {
        format!(
            "torqued.Model(name={:?}, dof={}, instance={:?})",
            self.info.name, self.info.dof, self.target.instance
        )
    }
}
