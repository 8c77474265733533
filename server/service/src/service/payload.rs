//! Payload changes at run time. A payload belongs to the client handle that set it: the handle
//! gets a version of the model of its own (the served model with the handle's payloads),
//! which its later requests are evaluated with and no other handle sees, and its answers' model
//! version goes up by one. Under `--shared-payloads` (a server-side decision) a change replaces
//! the served model for every client instead, between batches, and bumps the model's version
//! in the catalog, which every later answer carries.

use std::sync::Arc;

use torqued_dynamics::model::payload::{PayloadError, MAX_PAYLOAD_REACH};
use torqued_dynamics::model::{Inertial, Model};
use torqued_shared::protocol::{PayloadRefusal, RequestHeader, ResponseHeader, Status};
use tracing::{debug, info, warn};

use super::catalog::catalog_entry;
use super::request::{self, read_payload, PAYLOAD_FIELD};
use super::Server;

/// The answer to a payload that [`Model::check_payload`] refused: why, and the bound.
fn refusal(header: &RequestHeader, error: &PayloadError) -> ResponseHeader {
    let (reason, expected) = match *error {
        // Not reached from the wire: `read_payload` answers non-finite values itself.
        PayloadError::NotFinite { .. } => (PayloadRefusal::Other, 0),
        PayloadError::MassNotPositive { .. } => (PayloadRefusal::MassNotPositive, 0),
        // In grams: at most 1e7.
        PayloadError::MassAboveBound { bound, .. } => (
            PayloadRefusal::MassAboveBound,
            (bound * 1e3).floor().min(u32::MAX as f64) as u32,
        ),
        PayloadError::ComTooFar { .. } => (
            PayloadRefusal::ComTooFar,
            (MAX_PAYLOAD_REACH * 1e3).round() as u32,
        ),
        PayloadError::InertiaNotSymmetric => (PayloadRefusal::InertiaNotSymmetric, 0),
        PayloadError::InertiaNotPositive { .. } => (PayloadRefusal::InertiaNotPositive, 0),
        PayloadError::InertiaTriangle { .. } => (PayloadRefusal::InertiaTriangle, 0),
    };
    ResponseHeader {
        detail_config: reason as u32,
        detail_field: PAYLOAD_FIELD,
        detail_index: reason.value_index(),
        detail_expected: expected,
        ..request::rejection(header, Status::InvalidPayload)
    }
}

/// `current` with the payload change a checked set-payload request asks for: the link, the
/// payload (`None`: removed) and the changed model; or the answer refusing it.
fn changed_model(
    current: &Model,
    header: &RequestHeader,
    values: &[f64],
    handle: u64,
) -> Result<(String, Option<Inertial>, Model), ResponseHeader> {
    let (link, payload) = read_payload(header, values, current)?;
    if let Some(payload) = &payload {
        if let Err(e) = current.check_payload(payload) {
            warn!(model = %current.name(), handle, %link, "payload refused: {e}");
            return Err(refusal(header, &e));
        }
    }
    match current.with_payload(&link, payload) {
        Ok(model) => Ok((link, payload, model)),
        Err(e) => {
            warn!(model = %current.name(), handle, %link, "payload refused: {e}");
            Err(request::rejection(header, Status::InvalidPayload))
        }
    }
}

impl Server {
    /// Applies a checked set-payload request of handle `k` (an index into `self.handles`); the
    /// answer says what happened and carries the model version the handle's later answers will.
    pub(crate) fn set_payload(
        &mut self,
        k: usize,
        header: &RequestHeader,
        values: &[f64],
    ) -> ResponseHeader {
        if self.shared_payloads {
            self.set_shared_payload(k, header, values)
        } else {
            self.set_own_payload(k, header, values)
        }
    }

    /// The payload for handle `k` only: its own version of the model, from its next request on.
    /// Its batches in progress finish with the version they started with (they hold it).
    fn set_own_payload(
        &mut self,
        k: usize,
        header: &RequestHeader,
        values: &[f64],
    ) -> ResponseHeader {
        let index = self.handles[k].model;
        let served = &self.pool.models()[index];
        let served_version = self.catalog.models[index].version;
        let handle = &self.handles[k];
        let current = handle.own_model.as_ref().unwrap_or(served);
        let stamp = |header: ResponseHeader, version: u32| ResponseHeader {
            model_version: version,
            dof: served.dof() as u32,
            ..header
        };
        let version = handle.model_version(served_version);
        let (link, payload, changed) = match changed_model(current, header, values, handle.id) {
            Ok(change) => change,
            Err(rejected) => return stamp(rejected, version),
        };
        let same_as_served = changed.payloads() == served.payloads();
        let answer = stamp(
            ResponseHeader {
                request_id: header.request_id,
                ..ResponseHeader::default()
            },
            version.wrapping_add(1),
        );
        let handle = &mut self.handles[k];
        // Back to the served model itself once the handle's payloads are all removed.
        handle.own_model = (!same_as_served).then(|| Arc::new(changed));
        handle.own_changes = handle.own_changes.wrapping_add(1);
        debug!(
            handle = handle.id,
            client = %handle.client_node,
            %link,
            mass = payload.map_or(0.0, |p| p.mass),
            version = answer.model_version,
            "the handle's own payload {}",
            if payload.is_some() { "set" } else { "removed" }
        );
        answer
    }

    /// `--shared-payloads`: the payload for every client of the model. Batches in progress (of
    /// any model) finish first, with the model they started on, so that no answer mixes two
    /// versions.
    fn set_shared_payload(
        &mut self,
        k: usize,
        header: &RequestHeader,
        values: &[f64],
    ) -> ResponseHeader {
        let (index, handle, client) = (
            self.handles[k].model,
            self.handles[k].id,
            self.handles[k].client_node,
        );
        let current = self.pool.models()[index].clone();
        let stamp = |header: ResponseHeader, version: u32| ResponseHeader {
            model_version: version,
            dof: current.dof() as u32,
            ..header
        };
        let version = self.catalog.models[index].version;
        let (link, payload, changed) = match changed_model(&current, header, values, handle) {
            Ok(change) => change,
            Err(rejected) => return stamp(rejected, version),
        };
        let mut catalog = self.catalog.clone();
        catalog.models[index] = catalog_entry(&changed, version + 1);
        let json = match serde_json::to_vec(&catalog) {
            Ok(json) if json.len() <= self.catalog_capacity => json,
            _ => {
                warn!(model = %current.name(), "payload refused: the catalog would not fit");
                return stamp(request::rejection(header, Status::OutOfMemory), version);
            }
        };
        while !self.in_flight.is_empty() {
            self.advance_batches();
            self.finish_batches();
        }
        let changed = Arc::new(changed);
        if let Err(reason) = self.pool.replace_model(index, changed.clone()) {
            warn!(model = %current.name(), "payload not applied: {reason}");
            return stamp(request::rejection(header, Status::Internal), version);
        }
        // The catalog holds every model's version, which answers carry.
        self.catalog = catalog;
        *self
            .catalog_json
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = json;
        info!(
            model = %current.name(),
            handle,
            client = %client,
            %link,
            mass = payload.map_or(0.0, |p| p.mass),
            com = ?payload.map(|p| p.com.to_array()),
            version = version + 1,
            "payload {} for every client (--shared-payloads)",
            if payload.is_some() { "set" } else { "removed" }
        );
        stamp(
            ResponseHeader {
                request_id: header.request_id,
                ..ResponseHeader::default()
            },
            version + 1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DVec3};
    use torqued_dynamics::model::builtin::builtin;

    /// Each refusal names its reason, the value at fault and the bound where there is one.
    #[test]
    fn refusals_say_why_and_the_bound() {
        let model = builtin("panda", Default::default()).unwrap().unwrap();
        let header = RequestHeader {
            request_id: 7,
            ..RequestHeader::default()
        };
        let refused = |mass: f64, com: DVec3, inertia: DMat3| {
            let error = model
                .check_payload(&Inertial {
                    mass,
                    com,
                    inertia_about_com: inertia,
                })
                .unwrap_err();
            let answer = refusal(&header, &error);
            assert_eq!(Status::from_u32(answer.status), Status::InvalidPayload);
            assert_eq!((answer.request_id, answer.detail_field), (7, PAYLOAD_FIELD));
            (
                PayloadRefusal::from_u32(answer.detail_config),
                answer.detail_index,
                answer.detail_expected,
            )
        };
        let (near, point) = (DVec3::new(0.0, 0.0, 0.1), DMat3::ZERO);
        let grams = (model.payload_mass_bound() * 1e3).floor() as u32;
        assert_eq!(
            refused(1e300, near, point),
            (PayloadRefusal::MassAboveBound, 1, grams)
        );
        assert_eq!(
            refused(-1.0, near, point),
            (PayloadRefusal::MassNotPositive, 1, 0)
        );
        assert_eq!(
            refused(1.0, DVec3::new(0.0, 11.0, 0.0), point),
            (PayloadRefusal::ComTooFar, 2, 10_000)
        );
        assert_eq!(
            refused(
                1.0,
                near,
                DMat3::from_diagonal(DVec3::new(0.01, 0.01, 0.03))
            ),
            (PayloadRefusal::InertiaTriangle, 5, 0)
        );
        assert_eq!(
            refused(
                1.0,
                near,
                DMat3::from_diagonal(DVec3::new(0.01, 0.01, -0.01))
            ),
            (PayloadRefusal::InertiaNotPositive, 5, 0)
        );
    }
}
