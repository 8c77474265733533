//! The iceoryx2 port types the service uses: one request-response server per model, the
//! catalog's, and the request and response samples.

use iceoryx2::prelude::*;
use torqued_shared::protocol::{RequestHeader, ResponseHeader};

pub(crate) type ModelServer =
    iceoryx2::port::server::Server<ipc::Service, [f64], RequestHeader, [f64], ResponseHeader>;
pub(crate) type CatalogServer = iceoryx2::port::server::Server<ipc::Service, [u8], (), [u8], ()>;
pub(crate) type ActiveRequest = iceoryx2::active_request::ActiveRequest<
    ipc::Service,
    [f64],
    RequestHeader,
    [f64],
    ResponseHeader,
>;
pub(crate) type LoanedResponse = iceoryx2::response_mut_uninit::ResponseMutUninit<
    ipc::Service,
    [std::mem::MaybeUninit<f64>],
    ResponseHeader,
>;
