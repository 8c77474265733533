//! The torqued wire protocol: what the server and its clients must agree on.
//!
//! # Transport
//! iceoryx2 request-response, one service per client handle (created by the client and
//! attached by the server on request: [`attach`]), `[f64]` payloads both ways with a
//! [`RequestHeader`] / [`ResponseHeader`] user header. A catalog service answers an empty
//! request with a JSON [`Catalog`] of the served models.
//!
//! # Payload layout
//! A request for `count` configurations of a `dof`-joint model carries, per configuration:
//! - inverse dynamics: `[q (nq) | q̇ (dof) | q̈ (dof)]`, `nq + 2·dof` values;
//! - gravity: `[q (nq)]`;
//! - echo: at least `count·dof` values; the reply has `count·dof` of them and no computation
//!   (the transport baseline), never more than the request carried.
//!
//! The response carries τ per configuration, `count·dof` values, configuration-major. A model
//! with a fixed base has nq = dof; a free-flyer's q has one more value ([`protocol::Shape`]).
//!
//! Between hosts the same headers and payloads travel over Zenoh ([`zenoh_wire`]).

#![warn(missing_docs)]

pub mod attach;
pub mod catalog;
pub mod protocol;
pub mod root_path;
pub mod services;
pub mod zenoh_wire;

pub use catalog::{Catalog, CatalogJoint, CatalogModel};
pub use protocol::{Operation, RequestHeader, ResponseHeader, Shape, Status, PROTOCOL_VERSION};
pub use services::{
    attach_service, catalog_service, client_model_service_name, iceoryx_config, model_service,
    validate_instance, wake_event_service, ATTACH_SERVICE_NAME, CATALOG_SERVICE_NAME,
    DEFAULT_INSTANCE, INSTANCE_ENV, WAKE_EVENT_NAME,
};
