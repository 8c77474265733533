//! The iceoryx2 port and sample types of a handle's own request-response service, client side.

use std::mem::MaybeUninit;

use iceoryx2::prelude::*;
use torqued_shared::protocol::{RequestHeader, ResponseHeader};

pub(crate) type Port =
    iceoryx2::port::client::Client<ipc::Service, [f64], RequestHeader, [f64], ResponseHeader>;
pub(crate) type Pending = iceoryx2::pending_response::PendingResponse<
    ipc::Service,
    [f64],
    RequestHeader,
    [f64],
    ResponseHeader,
>;
pub(crate) type Response = iceoryx2::response::Response<ipc::Service, [f64], ResponseHeader>;
pub(crate) type RequestUninit = iceoryx2::request_mut_uninit::RequestMutUninit<
    ipc::Service,
    [MaybeUninit<f64>],
    RequestHeader,
    [f64],
    ResponseHeader,
>;
