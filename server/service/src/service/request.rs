//! Checking a request against the model: everything a client can get wrong becomes a status in
//! the response header, never a panic. The header and sizes are checked before any work; the
//! values' finiteness is reported by the evaluation itself (it costs nothing there, while a
//! separate pass over a large batch costs as much as reading it), and located afterwards only
//! when something was wrong.

use glam::{DMat3, DVec3};
use torqued_dynamics::algorithm::batch::{
    find_bad_quaternion, find_non_finite, find_non_finite_output,
};
use torqued_dynamics::algorithm::kinematics::{KinematicsQuery, Reference};
use torqued_dynamics::loads::{FrictionSwitch, Loads};
use torqued_dynamics::model::{Inertial, Model};
use torqued_dynamics::Operation;
use torqued_shared::protocol::{
    self as wire, RequestHeader, ResponseHeader, Shape, Status, FRICTION_MODEL_DEFAULT,
    FRICTION_OFF, FRICTION_ON, PAYLOAD_VALUES, PROTOCOL_VERSION, REFERENCE_LOCAL,
    REFERENCE_LOCAL_WORLD_ALIGNED, REFERENCE_WORLD, WRENCH_VALUES,
};

/// `FIELD_NAMES` index of a wrench's values.
const WRENCH_FIELD: u32 = 4;
/// `FIELD_NAMES` index of a set-payload request's values.
pub(crate) const PAYLOAD_FIELD: u32 = 5;

/// The dynamics computation a protocol operation asks for (`None` for echo and set-payload,
/// which compute nothing, and for kinematics: [`read_query`]).
pub fn computation(operation: wire::Operation) -> Option<Operation> {
    match operation {
        wire::Operation::InverseDynamics => Some(Operation::InverseDynamics),
        wire::Operation::Gravity => Some(Operation::Gravity),
        wire::Operation::MassMatrix => Some(Operation::MassMatrix),
        wire::Operation::NonlinearEffects => Some(Operation::NonlinearEffects),
        wire::Operation::ForwardDynamics => Some(Operation::ForwardDynamics),
        wire::Operation::Echo
        | wire::Operation::SetPayload
        | wire::Operation::Frames
        | wire::Operation::Jacobian
        | wire::Operation::CenterOfMass => None,
    }
}

/// A request that passed every check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted {
    /// What the request asks for.
    pub operation: wire::Operation,
    /// What to compute; `None` for echo and set-payload.
    pub op: Option<Operation>,
    /// Configurations in the request.
    pub count: usize,
    /// Values of the configurations (the wrenches, or a kinematics request's links, follow
    /// them).
    pub configs_len: usize,
    /// Values in the response payload: count · output stride (dof, or dof² for M).
    pub response_len: usize,
}

/// The response header for a rejected request.
pub fn rejection(request: &RequestHeader, status: Status) -> ResponseHeader {
    ResponseHeader {
        status: status as u32,
        request_id: request.request_id,
        ..ResponseHeader::default()
    }
}

/// Checks header and payload of a request for a model of `shape`.
pub fn check_request(
    header: &RequestHeader,
    payload: &[f64],
    shape: Shape,
    max_batch: usize,
) -> Result<Accepted, ResponseHeader> {
    let dof = shape.nv;
    let reject = |status: Status, expected: usize| ResponseHeader {
        detail_expected: expected.min(u32::MAX as usize) as u32,
        ..rejection(header, status)
    };
    if header.version != PROTOCOL_VERSION {
        return Err(reject(Status::VersionMismatch, PROTOCOL_VERSION as usize));
    }
    let Some(operation) = wire::Operation::from_u32(header.operation) else {
        return Err(reject(Status::UnknownOperation, 0));
    };
    if header.dof as usize != dof {
        return Err(reject(Status::DofMismatch, dof));
    }
    let count = header.count as usize;
    if count == 0 {
        return Err(reject(Status::EmptyBatch, 0));
    }
    let links = header.links as usize;
    let links_fit = match operation {
        wire::Operation::Frames => links >= 1,
        wire::Operation::Jacobian => {
            links == 1 && header.reference <= REFERENCE_LOCAL_WORLD_ALIGNED
        }
        _ => links == 0,
    };
    if !links_fit {
        return Err(reject(Status::InvalidQuery, 0));
    }
    let limit = operation.max_count_for(dof, links, max_batch);
    if count > limit {
        return Err(reject(Status::BatchTooLarge, limit));
    }
    let op = computation(operation);
    let takes_loads = operation.takes_loads();
    if header.friction > FRICTION_ON
        || (!takes_loads && (header.friction != FRICTION_MODEL_DEFAULT || header.wrench_count != 0))
    {
        return Err(reject(Status::InvalidLoads, 0));
    }
    let configs_len = match (operation, operation.input_stride(shape)) {
        (wire::Operation::SetPayload, _) => {
            if count != 1 {
                return Err(reject(Status::BatchTooLarge, 1));
            }
            PAYLOAD_VALUES
        }
        (_, Some(stride)) => count * stride,
        // Echo: any payload of at least count · dof values, so that no reply is larger than
        // its request.
        (_, None) => {
            if payload.len() < count * dof {
                return Err(reject(Status::PayloadSizeMismatch, count * dof));
            }
            payload.len()
        }
    };
    let due = configs_len + header.wrench_count as usize * WRENCH_VALUES + links;
    if payload.len() != due {
        return Err(reject(Status::PayloadSizeMismatch, due));
    }
    if shape.free_flyer && operation.input_fields().is_some() {
        let configs = &payload[..configs_len];
        let stride = configs_len / count;
        if let Some(bad) = find_bad_quaternion(configs, stride) {
            return Err(ResponseHeader {
                detail_config: bad.config as u32,
                detail_field: 0,
                detail_index: 3,
                ..rejection(header, Status::NotUnitQuaternion)
            });
        }
    }
    Ok(Accepted {
        operation,
        op,
        count,
        configs_len,
        response_len: count * operation.output_stride_for(dof, links),
    })
}

/// A link index sent as a value: a whole number naming one of the model's links.
fn link_index(value: f64, model: &Model) -> Option<usize> {
    let links = model.link_names().len();
    (value >= 0.0 && value.fract() == 0.0 && value < links as f64).then_some(value as usize)
}

/// Fills `query` with what an accepted kinematics request asks for: the links after its
/// configurations (`links`, as many as its header says) and a Jacobian's reference frame.
pub fn read_query(
    header: &RequestHeader,
    operation: wire::Operation,
    links: &[f64],
    model: &Model,
    query: &mut KinematicsQuery,
) -> Result<(), ResponseHeader> {
    let index = |k: usize| {
        link_index(links[k], model).ok_or(ResponseHeader {
            detail_config: k as u32,
            detail_expected: model.link_names().len() as u32,
            ..rejection(header, Status::UnknownLink)
        })
    };
    match operation {
        wire::Operation::Frames => {
            // The list is reused from request to request: no allocation once it is long enough.
            let mut list = match std::mem::replace(query, KinematicsQuery::CenterOfMass) {
                KinematicsQuery::Frames(list) => list,
                _ => Vec::new(),
            };
            list.clear();
            for k in 0..links.len() {
                match index(k) {
                    Ok(link) => list.push(link),
                    Err(rejected) => {
                        *query = KinematicsQuery::Frames(list);
                        return Err(rejected);
                    }
                }
            }
            *query = KinematicsQuery::Frames(list);
        }
        wire::Operation::Jacobian => {
            let reference = match header.reference {
                REFERENCE_WORLD => Reference::World,
                REFERENCE_LOCAL => Reference::Local,
                _ => Reference::LocalWorldAligned,
            };
            *query = KinematicsQuery::Jacobian {
                link: index(0)?,
                reference,
            };
        }
        _ => *query = KinematicsQuery::CenterOfMass,
    }
    Ok(())
}

/// Fills `loads` with what an accepted request asks for: its friction switch and the wrenches
/// after its configurations (`wrenches`, checked to be whole entries by [`check_request`]).
pub fn read_loads(
    header: &RequestHeader,
    wrenches: &[f64],
    model: &Model,
    loads: &mut Loads,
) -> Result<(), ResponseHeader> {
    loads.clear();
    loads.friction = match header.friction {
        FRICTION_OFF => FrictionSwitch::Off,
        FRICTION_ON => FrictionSwitch::On,
        _ => FrictionSwitch::ModelDefault,
    };
    for (k, wrench) in wrenches.chunks_exact(WRENCH_VALUES).enumerate() {
        if let Some(bad) = wrench.iter().position(|v| !v.is_finite()) {
            return Err(ResponseHeader {
                detail_config: k as u32,
                detail_field: WRENCH_FIELD,
                detail_index: bad as u32,
                ..rejection(header, Status::NonFiniteInput)
            });
        }
        let unknown = ResponseHeader {
            detail_config: k as u32,
            detail_expected: model.link_names().len() as u32,
            ..rejection(header, Status::UnknownLink)
        };
        let link = link_index(wrench[0], model).ok_or(unknown)?;
        let force = DVec3::new(wrench[1], wrench[2], wrench[3]);
        let moment = DVec3::new(wrench[4], wrench[5], wrench[6]);
        loads
            .add_link_wrench(model, link, force, moment)
            .map_err(|_| unknown)?;
    }
    Ok(())
}

/// The link and mass properties of an accepted set-payload request (`None`: remove the link's
/// payload).
pub fn read_payload(
    header: &RequestHeader,
    values: &[f64],
    model: &Model,
) -> Result<(String, Option<Inertial>), ResponseHeader> {
    if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
        return Err(ResponseHeader {
            detail_field: PAYLOAD_FIELD,
            detail_index: bad as u32,
            ..rejection(header, Status::NonFiniteInput)
        });
    }
    let link = link_index(values[0], model).ok_or(ResponseHeader {
        detail_expected: model.link_names().len() as u32,
        ..rejection(header, Status::UnknownLink)
    })?;
    let name = model.link_names()[link].clone();
    let v = &values[1..];
    if v.iter().all(|&x| x == 0.0) {
        return Ok((name, None));
    }
    let (ixx, ixy, ixz, iyy, iyz, izz) = (v[4], v[5], v[6], v[7], v[8], v[9]);
    let inertia = DMat3::from_cols(
        DVec3::new(ixx, ixy, ixz),
        DVec3::new(ixy, iyy, iyz),
        DVec3::new(ixz, iyz, izz),
    );
    Ok((
        name,
        Some(Inertial {
            mass: v[0],
            com: DVec3::new(v[1], v[2], v[3]),
            inertia_about_com: inertia,
        }),
    ))
}

/// The rejection of a request whose evaluation reported a non-finite value: the first
/// non-finite input if there is one (`NonFiniteInput`), otherwise the first non-finite result
/// of `output`, the evaluation's complete output (`NonFiniteResult`: finite inputs overflowed).
pub fn non_finite_rejection(
    header: &RequestHeader,
    payload: &[f64],
    output: &[f64],
    op: Operation,
    shape: Shape,
) -> ResponseHeader {
    non_finite_rejection_of(
        header,
        payload,
        output,
        op,
        shape,
        op.output_stride(shape.nv),
    )
}

/// [`non_finite_rejection`] for results of `out_stride` values per configuration, from inputs
/// laid out as `op`'s.
pub fn non_finite_rejection_of(
    header: &RequestHeader,
    payload: &[f64],
    output: &[f64],
    op: Operation,
    shape: Shape,
    out_stride: usize,
) -> ResponseHeader {
    if let Some(bad) = find_non_finite(payload, op, shape.nq, shape.nv) {
        // The engine counts fields within the operation's layout; the protocol names them.
        let name = op.input_fields()[bad.field];
        let field = wire::FIELD_NAMES
            .iter()
            .position(|f| *f == name)
            .unwrap_or(bad.field);
        return ResponseHeader {
            detail_config: bad.config as u32,
            detail_field: field as u32,
            detail_index: bad.index as u32,
            ..rejection(header, Status::NonFiniteInput)
        };
    }
    let (config, index) = find_non_finite_output(output, out_stride).unwrap_or((0, 0));
    ResponseHeader {
        detail_config: config as u32,
        detail_index: index as u32,
        ..rejection(header, Status::NonFiniteResult)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The protocol's input layout and the engine's are the same.
    #[test]
    fn wire_and_engine_input_strides_agree() {
        for wire_op in [
            wire::Operation::InverseDynamics,
            wire::Operation::Gravity,
            wire::Operation::MassMatrix,
            wire::Operation::NonlinearEffects,
            wire::Operation::ForwardDynamics,
        ] {
            let op = computation(wire_op).unwrap();
            for dof in [0, 1, 7, 256] {
                assert_eq!(
                    wire_op.input_stride(Shape::fixed(dof)),
                    Some(op.input_stride(dof, dof))
                );
                let floating = Shape {
                    nq: dof + 1,
                    nv: dof,
                    free_flyer: true,
                };
                assert_eq!(
                    wire_op.input_stride(floating),
                    Some(op.input_stride(dof + 1, dof))
                );
                assert_eq!(wire_op.output_stride(dof), op.output_stride(dof));
            }
            let names: Vec<&str> = wire_op
                .input_fields()
                .unwrap()
                .iter()
                .map(|&f| wire::FIELD_NAMES[f as usize])
                .collect();
            assert_eq!(names, op.input_fields(), "{op}");
        }
        assert_eq!(computation(wire::Operation::Echo), None);
    }

    fn header(operation: wire::Operation, count: u32, dof: u32) -> RequestHeader {
        RequestHeader {
            operation: operation as u32,
            count,
            dof,
            request_id: 42,
            ..RequestHeader::default()
        }
    }

    fn status(result: Result<Accepted, ResponseHeader>) -> Status {
        match result {
            Ok(_) => Status::Ok,
            Err(h) => {
                assert_eq!(h.request_id, 42);
                Status::from_u32(h.status)
            }
        }
    }

    #[test]
    fn every_client_mistake_has_its_status() {
        let ok = vec![0.1; 2 * 3 * 7];
        let id = wire::Operation::InverseDynamics;
        assert_eq!(
            status(check_request(&header(id, 2, 7), &ok, Shape::fixed(7), 10)),
            Status::Ok
        );
        assert_eq!(
            status(check_request(&header(id, 2, 6), &ok, Shape::fixed(7), 10)),
            Status::DofMismatch
        );
        assert_eq!(
            status(check_request(&header(id, 0, 7), &[], Shape::fixed(7), 10)),
            Status::EmptyBatch
        );
        assert_eq!(
            status(check_request(&header(id, 11, 7), &ok, Shape::fixed(7), 10)),
            Status::BatchTooLarge
        );
        assert_eq!(
            status(check_request(&header(id, 3, 7), &ok, Shape::fixed(7), 10)),
            Status::PayloadSizeMismatch
        );
        let mut unknown = header(id, 2, 7);
        unknown.operation = 99;
        assert_eq!(
            status(check_request(&unknown, &ok, Shape::fixed(7), 10)),
            Status::UnknownOperation
        );
        let mut old = header(id, 2, 7);
        old.version = 0;
        assert_eq!(
            status(check_request(&old, &ok, Shape::fixed(7), 10)),
            Status::VersionMismatch
        );
        let mut nan = ok.clone();
        nan[21 + 7 + 3] = f64::NAN; // configuration 1, qd[3]
        assert!(check_request(&header(id, 2, 7), &nan, Shape::fixed(7), 10).is_ok());
        let h = non_finite_rejection(
            &header(id, 2, 7),
            &nan,
            &[0.0; 14],
            Operation::InverseDynamics,
            Shape::fixed(7),
        );
        assert_eq!(Status::from_u32(h.status), Status::NonFiniteInput);
        assert_eq!((h.detail_config, h.detail_field, h.detail_index), (1, 1, 3));
        // Finite inputs, a non-finite result: where it is.
        let mut tau = [0.0; 14];
        tau[7 + 5] = f64::INFINITY;
        let h = non_finite_rejection(
            &header(id, 2, 7),
            &ok,
            &tau,
            Operation::InverseDynamics,
            Shape::fixed(7),
        );
        assert_eq!(Status::from_u32(h.status), Status::NonFiniteResult);
        assert_eq!((h.detail_config, h.detail_index), (1, 5));
        // Echo answers count · dof values, never more than its request carries.
        let echo = check_request(
            &header(wire::Operation::Echo, 4, 7),
            &[1.0; 28],
            Shape::fixed(7),
            10,
        )
        .unwrap();
        assert_eq!(echo.response_len, 28);
        assert_eq!(
            status(check_request(
                &header(wire::Operation::Echo, 4, 7),
                &[1.0],
                Shape::fixed(7),
                10
            )),
            Status::PayloadSizeMismatch
        );
    }
}
