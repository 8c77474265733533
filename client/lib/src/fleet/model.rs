//! [`ZenohModel`]: one model served by a fleet; each call splits its configurations across
//! the servers that serve it and reassembles the answers in order.

use std::cell::{Cell, RefCell};
use std::collections::{BTreeSet, HashMap, VecDeque};
use std::ops::Range;
use std::rc::Rc;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use torqued_shared::catalog::CatalogModel;
use torqued_shared::protocol::{Operation, RequestHeader, ResponseHeader, Status, WRENCH_VALUES};
use torqued_shared::zenoh_wire::append_le_bytes;

use super::share::{Event, Share};
use super::split::shares;
use super::Fleet;
use crate::error::ClientError;
use crate::kinematics::{check_com_lengths, KinematicsQuery, Placement, Reference};
use crate::loads::{link_index, Loads};
use crate::model::check_field_len;

/// Fewest configurations worth a server of their own: below it a batch goes to fewer servers
/// (a round trip costs more than evaluating a few configurations).
const MIN_SHARE: usize = 64;
/// Pieces a large share of one server is cut into, sent at once.
const PIPELINE_PIECES: usize = 4;
/// Fewest configurations of a piece.
const MIN_PIECE: usize = 512;
/// How often a waiting call checks that the servers of its shares are still alive.
const LIVENESS_TICK: Duration = Duration::from_millis(10);

/// One model of a fleet over Zenoh.
pub struct ZenohModel {
    fleet: Rc<Fleet>,
    info: CatalogModel,
    model_version: Cell<u32>,
    /// Servers seen serving a different model under this name, with how it differs.
    mismatched: RefCell<BTreeSet<String>>,
    /// Turns the first server of small calls round the fleet.
    turn: Cell<usize>,
}

impl std::fmt::Debug for ZenohModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ZenohModel")
            .field("model", &self.info.name)
            .field("dof", &self.info.dof)
            .finish()
    }
}

impl ZenohModel {
    pub(crate) fn open(fleet: Rc<Fleet>, name: &str) -> Result<ZenohModel, ClientError> {
        let info = {
            let catalogs = fleet.catalogs.borrow();
            let found = catalogs
                .values()
                .flat_map(|c| c.models.iter())
                .find(|m| m.name == name)
                .cloned();
            match found {
                Some(info) => info,
                None => {
                    let served: BTreeSet<&str> = catalogs
                        .values()
                        .flat_map(|c| c.models.iter().map(|m| m.name.as_str()))
                        .collect();
                    return Err(ClientError::ModelNotFound {
                        name: name.to_string(),
                        served: served.into_iter().collect::<Vec<_>>().join(", "),
                    });
                }
            }
        };
        let model = ZenohModel {
            fleet,
            model_version: Cell::new(info.version),
            info,
            mismatched: RefCell::new(BTreeSet::new()),
            turn: Cell::new(0),
        };
        model.candidates();
        Ok(model)
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.info.name
    }

    /// Its degrees of freedom (nv).
    pub fn dof(&self) -> usize {
        self.info.dof
    }

    /// The length of q.
    pub fn nq(&self) -> usize {
        self.info.nq
    }

    /// `fixed` or `free-flyer`.
    pub fn root_joint(&self) -> &str {
        &self.info.root_joint
    }

    /// Joint names in the order of every vector.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.info.joints.iter().map(|j| j.name.as_str())
    }

    /// What the first server that serves it says about it.
    pub fn info(&self) -> &CatalogModel {
        &self.info
    }

    /// The model version of the last answer.
    pub fn model_version(&self) -> u32 {
        self.model_version.get()
    }

    /// Servers that serve a model of this name that differs from this one (and are not used),
    /// each with how it differs.
    pub fn mismatched(&self) -> Vec<String> {
        self.mismatched.borrow().iter().cloned().collect()
    }

    /// The live servers that serve this model, with their workers.
    pub fn servers(&self) -> Vec<(String, usize)> {
        let _ = self.fleet.refresh(Instant::now());
        self.candidates()
    }

    /// The servers whose model of this name is this one (name, dof, nq, joint names), by id,
    /// with their workers; notes the others in `mismatched`.
    fn candidates(&self) -> Vec<(String, usize)> {
        let catalogs = self.fleet.catalogs.borrow();
        let mut found = Vec::new();
        for (id, catalog) in catalogs.iter() {
            let Some(model) = catalog.models.iter().find(|m| m.name == self.info.name) else {
                continue;
            };
            let same_joints = model.joints.iter().map(|j| &j.name).eq(self
                .info
                .joints
                .iter()
                .map(|j| &j.name));
            if model.dof == self.info.dof && model.nq == self.info.nq && same_joints {
                found.push((id.clone(), catalog.workers));
            } else {
                self.mismatched.borrow_mut().insert(format!(
                    "{id}: model '{}' has dof {}, nq {} and {} joints (here: dof {}, nq {}{})",
                    model.name,
                    model.dof,
                    model.nq,
                    model.joints.len(),
                    self.info.dof,
                    self.info.nq,
                    if same_joints {
                        ""
                    } else {
                        ", other joint names"
                    }
                ));
            }
        }
        found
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
            tau,
        )
    }

    /// τ = g(q) for one configuration.
    pub fn gravity(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Gravity, &[("q", q)], tau)
    }

    /// M(q), dof · dof values row-major.
    pub fn mass_matrix(&self, q: &[f64], mass: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::MassMatrix, &[("q", q)], mass)
    }

    /// τ = C(q, q̇) q̇ + g(q) for one configuration.
    pub fn nonlinear_effects(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single(Operation::NonlinearEffects, &[("q", q), ("qd", qd)], tau)
    }

    /// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) for one configuration.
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
            qdd,
        )
    }

    /// A round trip with no computation (q of nq values; `tau` gets its first dof back).
    pub fn echo(&self, q: &[f64], tau: &mut [f64]) -> Result<(), ClientError> {
        self.single(Operation::Echo, &[("q", q)], tau)
    }

    /// [`ZenohModel::inverse_dynamics`] with external wrenches and the friction switch.
    pub fn inverse_dynamics_with(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        loads: &Loads,
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        let fields = [("q", q), ("qd", qd), ("qdd", qdd)];
        self.single_loaded(Operation::InverseDynamics, &fields, loads, tau)
    }

    /// [`ZenohModel::nonlinear_effects`] with external wrenches and the friction switch.
    pub fn nonlinear_effects_with(
        &self,
        q: &[f64],
        qd: &[f64],
        loads: &Loads,
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        let fields = [("q", q), ("qd", qd)];
        self.single_loaded(Operation::NonlinearEffects, &fields, loads, tau)
    }

    /// [`ZenohModel::forward_dynamics`] with external wrenches and the friction switch.
    pub fn forward_dynamics_with(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        loads: &Loads,
        qdd: &mut [f64],
    ) -> Result<(), ClientError> {
        let fields = [("q", q), ("qd", qd), ("tau", tau)];
        self.single_loaded(Operation::ForwardDynamics, &fields, loads, qdd)
    }

    /// world_from_link of `link` at q.
    pub fn frame_placement(&self, q: &[f64], link: &str) -> Result<Placement, ClientError> {
        let mut out = [0.0; 12];
        self.kinematics(&self.frames_query(&[link])?, q, &mut out)?;
        Ok(Placement::from_values(&out))
    }

    /// The 6 × dof frame Jacobian of `link` at q in `reference`, row-major.
    pub fn jacobian(
        &self,
        q: &[f64],
        link: &str,
        reference: Reference,
        jacobian: &mut [f64],
    ) -> Result<(), ClientError> {
        self.kinematics(&self.jacobian_query(link, reference)?, q, jacobian)
    }

    /// The centre of mass at q (world, m) into `com` (3 values) and its 3 × dof Jacobian into
    /// `jacobian`.
    pub fn center_of_mass(
        &self,
        q: &[f64],
        com: &mut [f64],
        jacobian: &mut [f64],
    ) -> Result<(), ClientError> {
        check_com_lengths(&self.info, com, jacobian)?;
        let mut out = vec![0.0; 3 + 3 * self.dof()];
        self.kinematics(&KinematicsQuery::CenterOfMass, q, &mut out)?;
        com.copy_from_slice(&out[..3]);
        jacobian.copy_from_slice(&out[3..]);
        Ok(())
    }

    /// `query` at one configuration q (nq values) into `out` (`query.output_stride(dof)`
    /// values).
    pub fn kinematics(
        &self,
        query: &KinematicsQuery,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        check_field_len(&self.info, "q", q.len())?;
        self.evaluate_kinematics(query, q, out)
    }

    fn single(
        &self,
        operation: Operation,
        fields: &[(&'static str, &[f64])],
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single_loaded(operation, fields, &Loads::default(), out)
    }

    fn single_loaded(
        &self,
        operation: Operation,
        fields: &[(&'static str, &[f64])],
        loads: &Loads,
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        let mut config = Vec::with_capacity(self.nq() + 2 * self.dof());
        for &(field, values) in fields {
            check_field_len(&self.info, field, values.len())?;
            config.extend_from_slice(values);
        }
        self.evaluate_with(operation, &config, loads, out)
    }

    /// Evaluates `inputs`, configurations one after another in the layout of `operation`
    /// (`[q | q̇ | q̈]` for inverse dynamics, …; q of nq values for echo), into `out`
    /// (`count · output stride` values), split across the fleet's servers of this model.
    /// A share whose server dies or does not answer in time goes to the others: every
    /// configuration is answered once. A server's rejection (a non-finite value, say) fails the
    /// call, with the configuration counted from the start of `inputs`.
    pub fn evaluate(
        &self,
        operation: Operation,
        inputs: &[f64],
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        self.evaluate_with(operation, inputs, &Loads::default(), out)
    }

    /// [`ZenohModel::evaluate`] with the external wrenches and friction switch of `loads`
    /// (inverse dynamics, nonlinear effects, forward dynamics), applied to every configuration.
    pub fn evaluate_with(
        &self,
        operation: Operation,
        inputs: &[f64],
        loads: &Loads,
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        let stride = operation
            .input_stride(self.info.shape())
            .unwrap_or(self.nq());
        let mut tail = Vec::with_capacity(loads.wrenches.len() * WRENCH_VALUES);
        for wrench in &loads.wrenches {
            tail.push(self.link_index(&wrench.link)? as f64);
            tail.extend(wrench.force);
            tail.extend(wrench.moment);
        }
        let header = RequestHeader {
            operation: operation as u32,
            friction: loads.friction_code(),
            wrench_count: loads.wrenches.len() as u32,
            ..RequestHeader::default()
        };
        let out_stride = operation.output_stride(self.dof());
        self.evaluate_request(header, inputs, stride, &tail, out_stride, out)
    }

    /// `query` at every configuration q of `qs` (nq values each) into `out`
    /// (`query.output_stride(dof)` values per configuration), split across the servers.
    pub fn evaluate_kinematics(
        &self,
        query: &KinematicsQuery,
        qs: &[f64],
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        let links: Vec<f64> = query.links().iter().map(|&l| l as f64).collect();
        let header = RequestHeader {
            operation: query.operation() as u32,
            links: links.len() as u32,
            reference: match query {
                KinematicsQuery::Jacobian { reference, .. } => reference.code(),
                _ => RequestHeader::default().reference,
            },
            ..RequestHeader::default()
        };
        let out_stride = query.output_stride(self.dof());
        self.evaluate_request(header, qs, self.nq(), &links, out_stride, out)
    }

    /// The query for frames of these links (names of the catalog's `links`).
    pub fn frames_query(&self, links: &[&str]) -> Result<KinematicsQuery, ClientError> {
        links
            .iter()
            .map(|l| self.link_index(l))
            .collect::<Result<_, _>>()
            .map(KinematicsQuery::Frames)
    }

    /// The query for the frame Jacobian of `link` in `reference`.
    pub fn jacobian_query(
        &self,
        link: &str,
        reference: Reference,
    ) -> Result<KinematicsQuery, ClientError> {
        Ok(KinematicsQuery::Jacobian {
            link: self.link_index(link)?,
            reference,
        })
    }

    /// A link's index in the catalog's `links` (an unknown name is an error that lists them).
    pub fn link_index(&self, link: &str) -> Result<usize, ClientError> {
        link_index(&self.info, link)
    }

    /// Sends `inputs` (configurations of `stride` values) under `header` (its operation and
    /// loads or query; count, dof and id are set per share), `tail` after each share's
    /// configurations, and writes each share's `out_stride` values per configuration into its
    /// place in `out`.
    fn evaluate_request(
        &self,
        template: RequestHeader,
        inputs: &[f64],
        stride: usize,
        tail: &[f64],
        out_stride: usize,
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        let dof = self.dof();
        if template.operation == Operation::SetPayload as u32 || stride == 0 {
            return Err(ClientError::Transport(
                "set-payload is not offered over Zenoh (a payload belongs to a client handle)"
                    .to_string(),
            ));
        }
        if inputs.is_empty() || !inputs.len().is_multiple_of(stride) {
            return Err(ClientError::WrongBatchLength {
                what: "the batch",
                expected: inputs.len().div_ceil(stride).max(1) * stride,
                got: inputs.len(),
            });
        }
        let count = inputs.len() / stride;
        if out.len() != count * out_stride {
            return Err(ClientError::WrongBatchLength {
                what: "the output",
                expected: count * out_stride,
                got: out.len(),
            });
        }
        let mut pending: VecDeque<Range<usize>> = VecDeque::new();
        pending.push_back(0..count);
        let mut excluded: BTreeSet<String> = BTreeSet::new();
        let (events_tx, events) = mpsc::channel();
        let mut in_flight: HashMap<usize, Share> = HashMap::new();
        let mut next_share = 0;
        let mut no_server_since: Option<Instant> = None;
        loop {
            if !pending.is_empty() {
                let _ = self.fleet.refresh(Instant::now());
                let candidates: Vec<(String, usize)> = self
                    .candidates()
                    .into_iter()
                    .filter(|(id, _)| !excluded.contains(id) && self.fleet.is_live(id))
                    .collect();
                if candidates.is_empty() {
                    if in_flight.is_empty() {
                        let since = *no_server_since.get_or_insert_with(Instant::now);
                        if since.elapsed() >= self.fleet.options.reattach_timeout {
                            return Err(ClientError::ServerGone {
                                instance: format!("zenoh fleet '{}'", self.fleet.fleet),
                            });
                        }
                        // Servers restarted get new ids: the ones that failed may come back.
                        excluded.clear();
                        std::thread::sleep(LIVENESS_TICK);
                        continue;
                    }
                } else {
                    // The most configurations a server takes in one request of this operation
                    // (M, Jacobians, frames and the centre of mass answer more values per
                    // configuration, and take fewer).
                    let max_batch = Operation::from_u32(template.operation)
                        .map_or(1, |op| {
                            op.max_count_for(dof, template.links as usize, self.max_batch())
                        })
                        .max(1);
                    let echo = template.operation == Operation::Echo as u32;
                    while let Some(range) = pending.pop_front() {
                        // Echo is the transport's baseline: one server, as a single request.
                        let candidates = if echo {
                            &candidates[..1]
                        } else {
                            &candidates[..]
                        };
                        for (server, share) in self.split(range, candidates, max_batch) {
                            let request_id = self.fleet.next_request_id();
                            let header = RequestHeader {
                                count: share.len() as u32,
                                dof: dof as u32,
                                request_id,
                                ..template
                            };
                            let values = &inputs[share.start * stride..share.end * stride];
                            let mut bytes = Vec::with_capacity((values.len() + tail.len()) * 8);
                            append_le_bytes(&mut bytes, values);
                            append_le_bytes(&mut bytes, tail);
                            let id = next_share;
                            next_share += 1;
                            match self.fleet.send_share(
                                &server,
                                &self.info.name,
                                &header,
                                bytes,
                                id,
                                &events_tx,
                            ) {
                                Ok(()) => {
                                    in_flight.insert(
                                        id,
                                        Share {
                                            range: share,
                                            server,
                                            request_id,
                                            sent: Instant::now(),
                                        },
                                    );
                                }
                                Err(_) => {
                                    excluded.insert(server);
                                    pending.push_back(share);
                                }
                            }
                        }
                        if !pending.is_empty() {
                            break;
                        }
                    }
                }
            }
            if in_flight.is_empty() {
                if pending.is_empty() {
                    return Ok(());
                }
                continue;
            }
            match events.recv_timeout(LIVENESS_TICK) {
                Ok((id, event)) => {
                    let Some(share) = in_flight.get(&id) else {
                        continue; // answered already, or given up on
                    };
                    match event {
                        Event::Answer(header, values) if header.request_id == share.request_id => {
                            let share = in_flight.remove(&id).expect("in flight");
                            match Status::from_u32(header.status) {
                                Status::Ok => {}
                                // The server's own trouble (memory, an internal error): the
                                // share goes to another server.
                                Status::OutOfMemory | Status::Internal => {
                                    excluded.insert(share.server);
                                    pending.push_back(share.range);
                                    continue;
                                }
                                _ => return Err(rejection(header, share.range.start)),
                            }
                            let slot = &mut out
                                [share.range.start * out_stride..share.range.end * out_stride];
                            if values.len() != slot.len() {
                                return Err(ClientError::Transport(format!(
                                    "server {} answered {} values for {}",
                                    share.server,
                                    values.len(),
                                    slot.len()
                                )));
                            }
                            slot.copy_from_slice(&values);
                            self.model_version.set(header.model_version);
                            no_server_since = None;
                        }
                        Event::Answer(..) => {}
                        Event::Broken(_) | Event::Ended => {
                            // The share goes to another server; so does the next one of this
                            // server's (it is left out of this call).
                            let share = in_flight.remove(&id).expect("in flight");
                            excluded.insert(share.server);
                            pending.push_back(share.range);
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    let gone: Vec<usize> = in_flight
                        .iter()
                        .filter(|(_, share)| {
                            !self.fleet.is_live(&share.server)
                                || share.sent.elapsed() > self.fleet.timeout.get()
                        })
                        .map(|(&id, _)| id)
                        .collect();
                    for id in gone {
                        let share = in_flight.remove(&id).expect("in flight");
                        excluded.insert(share.server);
                        pending.push_back(share.range);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => unreachable!("a sender is held"),
            }
        }
    }

    /// The smallest `max_batch` of the fleet's catalogs.
    fn max_batch(&self) -> usize {
        self.fleet
            .catalogs
            .borrow()
            .values()
            .map(|c| c.max_batch)
            .min()
            .unwrap_or(1)
            .max(1)
    }

    /// Splits `range` across `candidates` in proportion to their workers, on fewer servers
    /// when it is small, in pieces of at most `max_batch`.
    fn split(
        &self,
        range: Range<usize>,
        candidates: &[(String, usize)],
        max_batch: usize,
    ) -> Vec<(String, Range<usize>)> {
        let used = candidates.len().min(range.len().div_ceil(MIN_SHARE)).max(1);
        let first = self.turn.get() % candidates.len();
        self.turn.set(self.turn.get().wrapping_add(1));
        let chosen: Vec<&(String, usize)> = (0..used)
            .map(|k| &candidates[(first + k) % candidates.len()])
            .collect();
        let weights: Vec<usize> = chosen.iter().map(|(_, workers)| *workers).collect();
        let mut pieces = Vec::new();
        for ((server, _), share) in chosen.iter().zip(shares(range.len(), &weights)) {
            let mut start = range.start + share.start;
            let end = range.start + share.end;
            // A large share goes as a few pieces in flight at once, so that the server computes
            // one while the next is on the wire.
            let piece = (end - start)
                .div_ceil(PIPELINE_PIECES)
                .max(MIN_PIECE)
                .min(max_batch);
            while start < end {
                let stop = end.min(start + piece);
                pieces.push((server.clone(), start..stop));
                start = stop;
            }
        }
        pieces
    }
}

/// A server's rejection of a share, its configuration counted from the start of the call.
fn rejection(mut header: ResponseHeader, share_start: usize) -> ClientError {
    let status = Status::from_u32(header.status);
    let names_a_configuration = match status {
        Status::NonFiniteInput => header.detail_field < 4,
        Status::NonFiniteResult | Status::NotUnitQuaternion => true,
        _ => false,
    };
    if names_a_configuration {
        header.detail_config += share_start as u32;
    }
    ClientError::Rejected {
        status,
        header: Box::new(header),
    }
}
