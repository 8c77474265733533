//! Headers, operations and status codes.

use iceoryx2::prelude::ZeroCopySend;

/// Bumped whenever a header, a payload layout or the services change (4: a service per
/// client handle, attached on request).
pub const PROTOCOL_VERSION: u32 = 5;

/// What a request asks for.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operation {
    /// τ = M(q) q̈ + C(q, q̇) q̇ + g(q); payload `[q | q̇ | q̈]` per configuration.
    InverseDynamics = 1,
    /// τ = g(q); payload `[q]` per configuration.
    Gravity = 2,
    /// No computation: the reply has `count·dof` values copied from the request, whose payload
    /// must hold at least that many (a reply is never larger than its request).
    Echo = 3,
    /// The mass matrix M(q); payload `[q]` per configuration, reply dof·dof values (row-major)
    /// per configuration.
    MassMatrix = 4,
    /// Nonlinear effects C(q, q̇) q̇ + g(q); payload `[q | q̇]` per configuration.
    NonlinearEffects = 5,
    /// Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)); payload `[q | q̇ | τ]` per
    /// configuration, reply q̈.
    ForwardDynamics = 6,
    /// Attaches, replaces or removes the payload of a link (a tool change): `count` 1, payload
    /// [`PAYLOAD_VALUES`] values `[link, m, cx, cy, cz, ixx, ixy, ixz, iyy, iyz, izz]` — the
    /// link's index in the catalog's `links`, mass (kg), centre of mass in the link frame (m),
    /// inertia about the centre of mass in the link's axes (kg·m²). All-zero mass properties
    /// remove the link's payload. It applies to the requests of the handle that sends it only
    /// (every client's when the server runs with `--shared-payloads`). The reply has no
    /// values; its `model_version` is the new one.
    SetPayload = 7,
    /// Placements world_from_link of the links named after the configurations (`links`
    /// values: link indices in the catalog's `links`); payload `[q]` per configuration, reply
    /// per configuration and link R (9 values, row-major) then p (3, m).
    Frames = 8,
    /// The frame Jacobian of the one link named after the configurations, 6 × dof row-major
    /// (rows [linear; angular]) in the reference frame `reference` ([`REFERENCE_WORLD`],
    /// [`REFERENCE_LOCAL`], [`REFERENCE_LOCAL_WORLD_ALIGNED`]); payload `[q]`.
    Jacobian = 9,
    /// The centre of mass in the world (3 values, m), then its Jacobian (3 × dof row-major);
    /// payload `[q]`.
    CenterOfMass = 10,
}

/// [`RequestHeader::reference`]: the world frame (Pinocchio's WORLD).
pub const REFERENCE_WORLD: u32 = 0;
/// [`RequestHeader::reference`]: the link's own frame (LOCAL).
pub const REFERENCE_LOCAL: u32 = 1;
/// [`RequestHeader::reference`]: at the link's origin, world axes (LOCAL_WORLD_ALIGNED).
pub const REFERENCE_LOCAL_WORLD_ALIGNED: u32 = 2;

/// Values of a [`Operation::SetPayload`] request.
pub const PAYLOAD_VALUES: usize = 11;

/// Values of one external wrench after a request's configurations: `[link, fx, fy, fz, mx, my,
/// mz]` — the link's index in the catalog's `links`, then the force (N) and the moment about
/// the link origin (N·m) the environment applies to the link, in the link's frame.
pub const WRENCH_VALUES: usize = 7;

/// [`RequestHeader::friction`]: as the server was started (`--friction`).
pub const FRICTION_MODEL_DEFAULT: u32 = 0;
/// [`RequestHeader::friction`]: rigid bodies only.
pub const FRICTION_OFF: u32 = 1;
/// [`RequestHeader::friction`]: with the model file's joint friction.
pub const FRICTION_ON: u32 = 2;

impl Operation {
    /// The operation a header's code names, if any.
    pub fn from_u32(value: u32) -> Option<Operation> {
        match value {
            1 => Some(Operation::InverseDynamics),
            2 => Some(Operation::Gravity),
            3 => Some(Operation::Echo),
            4 => Some(Operation::MassMatrix),
            5 => Some(Operation::NonlinearEffects),
            6 => Some(Operation::ForwardDynamics),
            7 => Some(Operation::SetPayload),
            8 => Some(Operation::Frames),
            9 => Some(Operation::Jacobian),
            10 => Some(Operation::CenterOfMass),
            _ => None,
        }
    }

    /// Whether external wrenches and the friction switch apply (inverse dynamics, nonlinear
    /// effects, forward dynamics).
    pub fn takes_loads(self) -> bool {
        matches!(
            self,
            Operation::InverseDynamics | Operation::NonlinearEffects | Operation::ForwardDynamics
        )
    }

    /// Request values per configuration of a model of `shape` (`None` for echo, which takes
    /// any length): q has nq values, q̇, q̈ and τ nv each.
    pub fn input_stride(self, shape: Shape) -> Option<usize> {
        self.input_fields()
            .map(|fields| shape.nq + (fields.len() - 1) * shape.nv)
    }

    /// The request's fields per configuration, in layout order, as indices into
    /// [`FIELD_NAMES`] (`None` for echo and set-payload, which have their own layouts).
    pub fn input_fields(self) -> Option<&'static [u32]> {
        match self {
            Operation::InverseDynamics => Some(&[0, 1, 2]),
            Operation::Gravity | Operation::MassMatrix => Some(&[0]),
            Operation::NonlinearEffects => Some(&[0, 1]),
            Operation::ForwardDynamics => Some(&[0, 1, 3]),
            Operation::Frames | Operation::Jacobian | Operation::CenterOfMass => Some(&[0]),
            Operation::Echo | Operation::SetPayload => None,
        }
    }

    /// Reply values per configuration: dof·dof for the mass matrix, none for set-payload, dof
    /// for the dynamics, 6·dof for a Jacobian, 3 + 3·dof for the centre of mass and 12 per
    /// link for frames (see [`Operation::output_stride_for`]; here for one link).
    pub fn output_stride(self, dof: usize) -> usize {
        self.output_stride_for(dof, 1)
    }

    /// [`Operation::output_stride`] of a request naming `links` links (frames).
    pub fn output_stride_for(self, dof: usize, links: usize) -> usize {
        match self {
            Operation::MassMatrix => dof * dof,
            Operation::SetPayload => 0,
            Operation::Frames => 12 * links,
            Operation::Jacobian => 6 * dof,
            Operation::CenterOfMass => 3 + 3 * dof,
            _ => dof,
        }
    }

    /// Whether it computes kinematics (frames, a Jacobian, the centre of mass): link indices
    /// may follow its configurations (`RequestHeader::links`).
    pub fn is_kinematics(self) -> bool {
        matches!(
            self,
            Operation::Frames | Operation::Jacobian | Operation::CenterOfMass
        )
    }

    /// The most configurations one request of this operation may carry when the server
    /// accepts `max_batch`: every response slot holds [`response_slot_len`] values, so the
    /// mass matrix (dof² values per configuration) takes max(max_batch, dof) / dof.
    pub fn max_count(self, dof: usize, max_batch: usize) -> usize {
        self.max_count_for(dof, 1, max_batch)
    }

    /// [`Operation::max_count`] of a request naming `links` links (frames).
    pub fn max_count_for(self, dof: usize, links: usize, max_batch: usize) -> usize {
        let out_stride = self.output_stride_for(dof, links);
        if out_stride > dof {
            response_slot_len(max_batch, dof) / out_stride
        } else {
            max_batch
        }
    }
}

/// Names of a free-flyer's six entries of q̇, q̈ and τ, before the joints': the base's linear
/// then angular velocity (or acceleration, or the force then the moment on it), base frame.
pub const FREE_FLYER_DOF_NAMES: [&str; 6] = [
    "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
];

/// The vector lengths of a model: q has `nq` values, q̇, q̈, τ `nv` (its dof). They differ by
/// one for a free-flyer, whose base takes 7 values in q ([x, y, z, qx, qy, qz, qw]) and 6 in
/// the others ([linear, angular], base frame), before the joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Entries of q.
    pub nq: usize,
    /// Entries of q̇, q̈ and τ: the degrees of freedom.
    pub nv: usize,
    /// Whether the root joint is a free-flyer (whose quaternion must be a unit one).
    pub free_flyer: bool,
}

impl Shape {
    /// A fixed-base model of `dof` joints.
    pub fn fixed(dof: usize) -> Shape {
        Shape {
            nq: dof,
            nv: dof,
            free_flyer: false,
        }
    }
}

/// Values one response slot of a `dof`-joint model holds when the server accepts `max_batch`
/// configurations: a batch of τ, and at least one mass matrix.
pub fn response_slot_len(max_batch: usize, dof: usize) -> usize {
    max_batch.max(dof) * dof
}

/// Outcome of a request.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Computed; the payload holds τ.
    Ok = 0,
    /// `dof` in the header is not the model's; `detail_expected` holds the model's dof.
    DofMismatch = 1,
    /// A value is NaN or infinite: configuration `detail_config`, field `detail_field`
    /// (0 q, 1 q̇, 2 q̈, 3 τ: [`FIELD_NAMES`]), dof `detail_index`; or value `detail_index` of
    /// wrench `detail_config` (field 4) or of a set-payload request (field 5).
    NonFiniteInput = 2,
    /// The header's operation code is none of [`Operation`]'s.
    UnknownOperation = 3,
    /// More configurations than the server accepts (`detail_expected` holds its limit for this
    /// operation: `--max-batch`, or max(`--max-batch`, dof) / dof for the mass matrix, whose
    /// reply has dof² values per configuration).
    BatchTooLarge = 4,
    /// The client speaks another protocol version (`detail_expected` holds the server's).
    VersionMismatch = 5,
    /// The payload length is not `count · stride` (`detail_expected` holds the length due).
    PayloadSizeMismatch = 6,
    /// `count` is zero.
    EmptyBatch = 7,
    /// The server could not produce a response (e.g. out of shared memory).
    Internal = 8,
    /// Finite inputs gave a non-finite result (an overflow, e.g. q̇ = 1e200, or a mass matrix
    /// that is not positive definite in forward dynamics): configuration `detail_config`,
    /// index `detail_index` within its result (the dof; row · dof + column for M).
    NonFiniteResult = 9,
    /// The response would take the instance's shared memory past the server's limit
    /// (`--max-shared-memory-mib`), or /dev/shm is nearly full, or every response slot is in
    /// use: nothing was computed; retry later or with a smaller batch. `detail_expected`: the
    /// MiB still available.
    OutOfMemory = 10,
    /// A wrench or payload names a link the model does not have: `detail_config` the wrench
    /// (0 for a payload), `detail_expected` the number of links in the catalog.
    UnknownLink = 11,
    /// The payload is implausible and refused; the model is unchanged. `detail_config` says
    /// why ([`PayloadRefusal`]), `detail_field` is 5 (payload), `detail_index` the value at
    /// fault (1 the mass, 2 the centre of mass, 5 the inertia), `detail_expected` the bound
    /// where there is one.
    InvalidPayload = 12,
    /// The request's loads do not fit it: wrenches or a friction switch on an operation that
    /// takes none (gravity, mass matrix, echo, set-payload), or an unknown friction code. (A
    /// payload that is not `count · stride + wrench_count · WRENCH_VALUES` values is a
    /// `PayloadSizeMismatch`.)
    InvalidLoads = 13,
    /// A free-flyer model's base quaternion (q[3..7]) is not a unit one: its norm is off 1 by
    /// more than 1e-6. `detail_config` names the configuration.
    NotUnitQuaternion = 14,
    /// A kinematics request names no link where it needs some (frames: at least one, a
    /// Jacobian: exactly one), links where it takes none, or a reference frame that does not
    /// exist.
    InvalidQuery = 15,
    /// The operation is not offered over the transport the request came by: a set-payload
    /// request over Zenoh (a payload belongs to a client handle, which only the iceoryx2 path
    /// has).
    Unsupported = 16,
}

impl Status {
    /// The status a header's code names (unknown codes read as `Internal`).
    pub fn from_u32(value: u32) -> Status {
        match value {
            0 => Status::Ok,
            1 => Status::DofMismatch,
            2 => Status::NonFiniteInput,
            3 => Status::UnknownOperation,
            4 => Status::BatchTooLarge,
            5 => Status::VersionMismatch,
            6 => Status::PayloadSizeMismatch,
            7 => Status::EmptyBatch,
            9 => Status::NonFiniteResult,
            10 => Status::OutOfMemory,
            11 => Status::UnknownLink,
            12 => Status::InvalidPayload,
            13 => Status::InvalidLoads,
            14 => Status::NotUnitQuaternion,
            15 => Status::InvalidQuery,
            16 => Status::Unsupported,
            _ => Status::Internal,
        }
    }

    /// A short description, for messages.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::DofMismatch => "dof mismatch",
            Status::NonFiniteInput => "non-finite input",
            Status::UnknownOperation => "unknown operation",
            Status::BatchTooLarge => "batch too large",
            Status::VersionMismatch => "protocol version mismatch",
            Status::PayloadSizeMismatch => "payload size mismatch",
            Status::EmptyBatch => "empty batch",
            Status::Internal => "internal server error",
            Status::NonFiniteResult => "non-finite result",
            Status::OutOfMemory => "out of shared memory",
            Status::UnknownLink => "unknown link",
            Status::InvalidPayload => "invalid payload",
            Status::InvalidLoads => "invalid loads",
            Status::NotUnitQuaternion => "not a unit quaternion",
            Status::InvalidQuery => "invalid kinematics query",
            Status::Unsupported => "not offered over this transport",
        }
    }
}

/// Why a payload was refused: the `detail_config` of an [`Status::InvalidPayload`] answer.
/// (Values that are not finite are answered [`Status::NonFiniteInput`], field 5.)
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadRefusal {
    /// Refused by the model for another reason (the server's log says which).
    Other = 0,
    /// The mass is zero or negative (all-zero mass properties remove a payload instead).
    MassNotPositive = 1,
    /// The mass is above the model's bound, 100 × its mass as loaded and at most 10,000 kg:
    /// `detail_expected` holds the bound in grams.
    MassAboveBound = 2,
    /// The centre of mass is farther from the link's origin than the bound, 10 m:
    /// `detail_expected` holds it in millimetres.
    ComTooFar = 3,
    /// The inertia tensor is not symmetric.
    InertiaNotSymmetric = 4,
    /// The inertia tensor has a negative principal moment.
    InertiaNotPositive = 5,
    /// The principal moments break the triangle inequality (the two smaller do not add up to
    /// the largest).
    InertiaTriangle = 6,
}

impl PayloadRefusal {
    /// The reason a header's code names (unknown codes read as `Other`).
    pub fn from_u32(value: u32) -> PayloadRefusal {
        match value {
            1 => PayloadRefusal::MassNotPositive,
            2 => PayloadRefusal::MassAboveBound,
            3 => PayloadRefusal::ComTooFar,
            4 => PayloadRefusal::InertiaNotSymmetric,
            5 => PayloadRefusal::InertiaNotPositive,
            6 => PayloadRefusal::InertiaTriangle,
            _ => PayloadRefusal::Other,
        }
    }

    /// The `detail_index` of the value at fault (1 the mass, 2 the centre of mass, 5 the
    /// inertia; 0 for `Other`).
    pub fn value_index(self) -> u32 {
        match self {
            PayloadRefusal::Other => 0,
            PayloadRefusal::MassNotPositive | PayloadRefusal::MassAboveBound => 1,
            PayloadRefusal::ComTooFar => 2,
            PayloadRefusal::InertiaNotSymmetric
            | PayloadRefusal::InertiaNotPositive
            | PayloadRefusal::InertiaTriangle => 5,
        }
    }
}

/// Names of the request fields, indexed by `detail_field` (and by
/// [`Operation::input_fields`]): a configuration's fields, then a wrench's values and a
/// set-payload request's values.
pub const FIELD_NAMES: [&str; 6] = ["q", "qd", "qdd", "tau", "wrench", "payload"];

/// The user header of a request (its payload: `count` configurations of `f64`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
pub struct RequestHeader {
    /// [`PROTOCOL_VERSION`] of the client.
    pub version: u32,
    /// An [`Operation`] as u32.
    pub operation: u32,
    /// Configurations in the payload.
    pub count: u32,
    /// The client's idea of the model's dof.
    pub dof: u32,
    /// Echoed in the response.
    pub request_id: u64,
    /// Joint friction: [`FRICTION_MODEL_DEFAULT`], [`FRICTION_OFF`] or [`FRICTION_ON`].
    pub friction: u32,
    /// External wrenches after the configurations ([`WRENCH_VALUES`] values each), applied to
    /// every configuration of the request.
    pub wrench_count: u32,
    /// Kinematics: link indices after the configurations (one value each; frames: at least
    /// one, a Jacobian: exactly one, the centre of mass: none).
    pub links: u32,
    /// A Jacobian's reference frame: [`REFERENCE_WORLD`], [`REFERENCE_LOCAL`] or
    /// [`REFERENCE_LOCAL_WORLD_ALIGNED`].
    pub reference: u32,
}

impl Default for RequestHeader {
    fn default() -> Self {
        RequestHeader {
            version: PROTOCOL_VERSION,
            operation: 0,
            count: 0,
            dof: 0,
            request_id: 0,
            friction: FRICTION_MODEL_DEFAULT,
            wrench_count: 0,
            links: 0,
            reference: REFERENCE_LOCAL_WORLD_ALIGNED,
        }
    }
}

/// The user header of a response (its payload on success: `count · output_stride` values, τ,
/// q̈ or M as the operation says).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
pub struct ResponseHeader {
    /// [`PROTOCOL_VERSION`] of the server.
    pub version: u32,
    /// A [`Status`] as u32.
    pub status: u32,
    /// The request's `request_id`.
    pub request_id: u64,
    /// Configurations in the payload (0 on error).
    pub count: u32,
    /// The model's dof.
    pub dof: u32,
    /// Where an error was found: the configuration (see [`Status`]).
    pub detail_config: u32,
    /// Where an error was found: the field, 0 q, 1 q̇, 2 q̈, 3 τ, 4 a wrench, 5 a payload
    /// ([`FIELD_NAMES`]).
    pub detail_field: u32,
    /// Where an error was found: the dof.
    pub detail_index: u32,
    /// What was expected (a dof, a length, a limit, a version), see [`Status`].
    pub detail_expected: u32,
    /// The version of the model the answer was computed with: 0 as loaded, one more after each
    /// payload change.
    pub model_version: u32,
    /// Time the server spent computing, in nanoseconds.
    pub compute_ns: u64,
}

impl Default for ResponseHeader {
    fn default() -> Self {
        ResponseHeader {
            version: PROTOCOL_VERSION,
            status: Status::Ok as u32,
            request_id: 0,
            count: 0,
            dof: 0,
            detail_config: 0,
            detail_field: 0,
            detail_index: 0,
            detail_expected: 0,
            model_version: 0,
            compute_ns: 0,
        }
    }
}
