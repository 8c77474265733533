//! Payload changes at run time: a request replaces a model by the same model with a body
//! welded to one of its links, between batches, and bumps the model's version, which every
//! later answer carries.

use std::sync::Arc;

use torqued_shared::protocol::{RequestHeader, ResponseHeader, Status};
use tracing::{info, warn};

use super::catalog::catalog_entry;
use super::request::{self, read_payload};
use super::Server;

impl Server {
    /// Applies a checked set-payload request to model `index`; the answer says what happened.
    /// Batches in progress (of any model) finish first, with the model they started on, so that
    /// no answer mixes two versions.
    pub(crate) fn set_payload(
        &mut self,
        index: usize,
        header: &RequestHeader,
        values: &[f64],
    ) -> ResponseHeader {
        let current = self.pool.models()[index].clone();
        let stamp = |header: ResponseHeader, version: u32| ResponseHeader {
            model_version: version,
            dof: current.dof() as u32,
            ..header
        };
        let version = self.catalog.models[index].version;
        let (link, payload) = match read_payload(header, values, &current) {
            Ok(read) => read,
            Err(rejected) => return stamp(rejected, version),
        };
        let changed = match current.with_payload(&link, payload) {
            Ok(model) => model,
            Err(e) => {
                warn!(model = %current.name(), %link, "payload refused: {e}");
                return stamp(request::rejection(header, Status::InvalidPayload), version);
            }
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
            %link,
            mass = payload.map_or(0.0, |p| p.mass),
            version = version + 1,
            "payload {}",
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
