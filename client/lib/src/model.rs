//! A handle on one served model: its description and single-configuration calls.

use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use torqued_shared::catalog::CatalogModel;
use torqued_shared::protocol::{Operation, RequestHeader, PAYLOAD_VALUES};
use torqued_shared::services::{client_model_service_name, model_service, ModelServiceFactory};

use crate::connection::Connection;
use crate::error::{transport, ClientError};
use crate::loads::Loads;
use crate::ports::{Pending, Port, RequestUninit, Response};
use crate::wait::{wait_for, SPIN_BEFORE_YIELD};

/// Requests for one model of a connected server.
pub struct ModelHandle {
    pub(crate) connection: Rc<Connection>,
    pub(crate) info: CatalogModel,
    port: Port,
    next_id: Cell<u64>,
    /// The model version of the last answer.
    model_version: Cell<u32>,
    /// The handle's own service (one client: this handle; one server).
    service: ModelServiceFactory<ipc::Service>,
    service_name: String,
    /// For a server in wait mode: this handle's notifier on its wake event (made once the
    /// handle is attached, so that only served handles hold one).
    wake: Option<(
        iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
        iceoryx2::port::notifier::Notifier<ipc::Service>,
    )>,
    /// The payloads this handle set and has not cleared, as the set-payload requests that
    /// set them (link index first): sent again to a server that attaches the handle after a
    /// restart, which knows none of them, so that no answer silently comes from the model
    /// without them.
    pub(crate) own_payloads: RefCell<Vec<[f64; PAYLOAD_VALUES]>>,
}

impl std::fmt::Debug for ModelHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelHandle")
            .field("model", &self.info.name)
            .field("dof", &self.info.dof)
            .finish()
    }
}

impl ModelHandle {
    /// Creates the handle's own service and client port, then asks the server to attach it.
    pub(crate) fn open(
        connection: Rc<Connection>,
        info: CatalogModel,
    ) -> Result<Self, ClientError> {
        let service_name =
            client_model_service_name(&connection.client_id, connection.next_handle());
        let service = model_service(&connection.node, &service_name, true)
            .map_err(|e| transport("the handle's service", e))?;
        let port = service
            .client_builder()
            .initial_max_slice_len(3 * info.nq.max(1) * 1024)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| transport("client port", e))?;
        let version = info.version;
        let mut handle = ModelHandle {
            connection,
            info,
            port,
            next_id: Cell::new(1),
            model_version: Cell::new(version),
            service,
            service_name,
            wake: None,
            own_payloads: RefCell::new(Vec::new()),
        };
        let timeout = handle.connection.timeout.get();
        let deadline = Instant::now() + timeout;
        if !handle.connection.attach(
            &handle.info.name,
            handle.dof(),
            handle.nq(),
            &handle.service_name,
            deadline,
        )? {
            return Err(ClientError::ServerNotAnswering {
                instance: handle.connection.instance.clone(),
                timeout_ms: timeout.as_millis(),
            });
        }
        if handle.connection.wait_mode() {
            handle.wake = Some(handle.connection.wake_notifier()?);
        }
        let q = vec![0.0; handle.nq()];
        let mut tau = vec![0.0; handle.dof()];
        for _ in 0..handle.connection.options.warmup_round_trips {
            handle.echo(&q, &mut tau)?;
        }
        Ok(handle)
    }

    /// Sets how long every call of this handle's client (this handle and the others opened
    /// from the same [`Client`](crate::Client)) waits for its answer before it fails with
    /// [`ClientError::Timeout`].
    pub fn set_timeout(&self, timeout: Duration) {
        self.connection.timeout.set(timeout);
    }

    /// The model's name on the server.
    pub fn name(&self) -> &str {
        &self.info.name
    }

    /// Its degrees of freedom: the length of every q̇, q̈ and τ vector (nv), and of q where
    /// the base is fixed.
    pub fn dof(&self) -> usize {
        self.info.dof
    }

    /// The length of q: [`ModelHandle::dof`], or one more with a free-flyer root joint
    /// (q = [x, y, z, qx, qy, qz, qw | joints], the base's 6 entries first in q̇, q̈ and τ).
    pub fn nq(&self) -> usize {
        self.info.nq
    }

    /// The vector lengths as the protocol states them.
    pub fn shape(&self) -> torqued_shared::Shape {
        self.info.shape()
    }

    /// `fixed` or `free-flyer`.
    pub fn root_joint(&self) -> &str {
        &self.info.root_joint
    }

    /// A name for every entry of q̇, q̈ and τ: a free-flyer's six
    /// ([`FREE_FLYER_DOF_NAMES`](torqued_shared::protocol::FREE_FLYER_DOF_NAMES)), then the
    /// joints'.
    pub fn dof_names(&self) -> Vec<String> {
        let base = self.dof() - self.info.joints.len();
        torqued_shared::protocol::FREE_FLYER_DOF_NAMES[..base.min(6)]
            .iter()
            .map(|s| s.to_string())
            .chain(self.joint_names().map(str::to_string))
            .collect()
    }

    /// Joint names in the order of every vector.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.info.joints.iter().map(|j| j.name.as_str())
    }

    /// Everything the server said about this model when the handle was opened (limits,
    /// gravity, mass, links).
    pub fn info(&self) -> &CatalogModel {
        &self.info
    }

    /// The version of the model the last answer was computed with: the catalog's at opening,
    /// then each answer's (one more after each of this handle's own payload changes, and
    /// after each change for every client on a server with `--shared-payloads`).
    pub fn model_version(&self) -> u32 {
        self.model_version.get()
    }

    /// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) for one configuration.
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single(
            Operation::InverseDynamics,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            ("tau", tau),
        )
    }

    /// τ = g(q) for one configuration.
    pub fn gravity(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Gravity, &[("q", q)], ("tau", tau))
    }

    /// M(q), the joint-space mass matrix, into `mass` (dof · dof values, row-major; kg·m²
    /// between revolute joints, kg between prismatic ones, kg·m between the two).
    pub fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::MassMatrix, &[("q", q)], ("M", mass))
    }

    /// τ = C(q, q̇) q̇ + g(q), the nonlinear effects, for one configuration.
    pub fn nonlinear_effects(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single(
            Operation::NonlinearEffects,
            &[("q", q), ("qd", qd)],
            ("tau", tau),
        )
    }

    /// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)), forward dynamics, for one configuration.
    pub fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single(
            Operation::ForwardDynamics,
            &[("q", q), ("qd", qd), ("tau", tau)],
            ("qdd", qdd),
        )
    }

    /// A round trip with no computation: the transport's own cost (q of nq values, as the
    /// dynamics take it; `tau` gets its first dof values back).
    pub fn echo(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Echo, &[("q", q)], ("tau", tau))
    }

    fn single(
        &self,
        operation: Operation,
        fields: &[(&'static str, &[f64])],
        out: (&'static str, &mut [f64]),
    ) -> Result<(), ClientError> {
        self.single_loaded(operation, fields, None, out)
    }

    /// One configuration, with the wrenches and friction switch of `loads` if given.
    pub(crate) fn single_loaded(
        &self,
        operation: Operation,
        fields: &[(&'static str, &[f64])],
        loads: Option<&Loads>,
        (out_field, out): (&'static str, &mut [f64]),
    ) -> Result<(), ClientError> {
        let n = self.dof();
        for &(field, values) in fields {
            self.check_len(field, values.len())?;
        }
        let out_len = operation.output_stride(n);
        let configs_len: usize = fields.iter().map(|(_, values)| values.len()).sum();
        if out.len() != out_len {
            return Err(ClientError::WrongLength {
                model: self.info.name.clone(),
                field: out_field,
                expected: out_len,
                got: out.len(),
            });
        }
        let mut request = self.loan_with_loads(operation, 1, configs_len, loads)?;
        let configs = &mut request.payload_mut()[..configs_len];
        let values = fields.iter().flat_map(|(_, values)| values.iter());
        for (dst, &src) in configs.iter_mut().zip(values) {
            dst.write(src);
        }
        // SAFETY: the payload holds exactly configs_len values and then the wrenches, which
        // `loan_with_loads` wrote (it checked the length); the loop wrote the first
        // configs_len, the fields' values one after another: configs_len is their total.
        let request = unsafe { request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.wake_server();
        let response = self.answer_of(&pending)?;
        let answer = response.payload();
        if answer.len() != out_len {
            return Err(ClientError::Transport(format!(
                "an ok answer of {} values for {out_len}",
                answer.len()
            )));
        }
        out.copy_from_slice(answer);
        Ok(())
    }

    pub(crate) fn record_model_version(&self, version: u32) {
        self.model_version.set(version);
    }

    /// Waits for the answer and records its model version.
    pub(crate) fn answer_of(&self, pending: &Pending) -> Result<Response, ClientError> {
        let response = wait_for(&self.connection, pending, SPIN_BEFORE_YIELD);
        if let Ok(response) = &response {
            self.record_model_version(response.user_header().model_version);
        }
        response
    }

    /// Sends a set-payload request; returns the model's new version.
    pub(crate) fn send_payload(&self, values: &[f64; PAYLOAD_VALUES]) -> Result<u32, ClientError> {
        let mut request = self.loan_with_loads(Operation::SetPayload, 1, PAYLOAD_VALUES, None)?;
        for (dst, &src) in request.payload_mut().iter_mut().zip(values) {
            dst.write(src);
        }
        // SAFETY: the payload holds exactly PAYLOAD_VALUES values (`loan_with_loads` checked
        // the length; no wrenches follow), and the loop just wrote each of them.
        let request = unsafe { request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.wake_server();
        self.answer_of(&pending)?;
        Ok(self.model_version())
    }

    /// Checks q's length (nq).
    pub(crate) fn check_q(&self, got: usize) -> Result<(), ClientError> {
        self.check_len("q", got)
    }

    /// The most configurations the server takes in one request.
    pub(crate) fn connection_max_batch(&self) -> usize {
        self.connection.catalog.max_batch
    }

    /// Checks a field's length: q has nq values, the others dof.
    fn check_len(&self, field: &'static str, got: usize) -> Result<(), ClientError> {
        check_field_len(&self.info, field, got)
    }

    pub(crate) fn loan(
        &self,
        operation: Operation,
        count: usize,
        len: usize,
    ) -> Result<RequestUninit, ClientError> {
        self.await_server()?;
        let mut request = self
            .port
            .loan_slice_uninit(len)
            .map_err(|e| transport("loan request", e))?;
        let id = self.next_id.get();
        self.next_id.set(id.wrapping_add(1));
        *request.user_header_mut() = RequestHeader {
            operation: operation as u32,
            count: count as u32,
            dof: self.dof() as u32,
            request_id: id,
            ..RequestHeader::default()
        };
        Ok(request)
    }

    /// Returns at once while the handle's service has a server; otherwise (the server stopped
    /// or died) asks the instance's attach service again, until a new server attaches it or
    /// `reattach_timeout` has passed, cleaning up after dead processes on the way so that a
    /// killed server is not counted.
    fn await_server(&self) -> Result<(), ClientError> {
        if self.service.dynamic_config().number_of_servers() > 0 {
            return Ok(());
        }
        let deadline = Instant::now() + self.connection.options.reattach_timeout;
        loop {
            self.connection.node.try_cleanup_dead_nodes();
            if self.service.dynamic_config().number_of_servers() > 0 {
                return Ok(());
            }
            let attached = self.connection.attach(
                &self.info.name,
                self.dof(),
                self.nq(),
                &self.service_name,
                deadline,
            )?;
            if attached && self.service.dynamic_config().number_of_servers() > 0 {
                return self.send_own_payloads_again();
            }
            if Instant::now() >= deadline {
                return Err(ClientError::ServerGone {
                    instance: self.connection.instance.clone(),
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// After a new server attached the handle: this handle's payloads, set again in the order
    /// they were set. A refusal (the new server's model differs, say) is the caller's error:
    /// the request that found the new server is not sent without them.
    fn send_own_payloads_again(&self) -> Result<(), ClientError> {
        let payloads = self.own_payloads.borrow().clone();
        for values in &payloads {
            self.send_payload(values)?;
        }
        Ok(())
    }

    pub(crate) fn wake_server(&self) {
        if let Some((_, notifier)) = &self.wake {
            let _ = notifier.notify();
        }
    }
}

/// Checks a field's length for the model `info` describes: q has nq values (a floating
/// model's error spells the layout), the others dof.
pub(crate) fn check_field_len(
    info: &CatalogModel,
    field: &'static str,
    got: usize,
) -> Result<(), ClientError> {
    let expected = if field == "q" { info.nq } else { info.dof };
    if got == expected {
        Ok(())
    } else if field == "q" && info.root_joint == "free-flyer" {
        Err(ClientError::WrongConfigurationLength {
            model: info.name.clone(),
            got,
            nq: info.nq,
            nv: info.dof,
            joints: info.joints.len(),
        })
    } else {
        Err(ClientError::WrongLength {
            model: info.name.clone(),
            field,
            expected,
            got,
        })
    }
}
