//! The iceoryx2 port and sample types the service uses: a request-response server per client
//! handle, the catalog's and the attach service's, and the request and response samples.
//!
//! The server's ports are of iceoryx2's thread-safe IPC service type (`ipc_threadsafe`, the
//! same files and protocol as the clients' `ipc`): a client's port is created on the attacher
//! thread, where iceoryx2 makes its connection, then handed to the service thread.

use iceoryx2::prelude::*;
use torqued_shared::protocol::{RequestHeader, ResponseHeader};

/// The server's iceoryx2 service type.
pub(crate) type Ipc = ipc_threadsafe::Service;

pub(crate) type ModelServer =
    iceoryx2::port::server::Server<Ipc, [f64], RequestHeader, [f64], ResponseHeader>;
pub(crate) type ByteServer = iceoryx2::port::server::Server<Ipc, [u8], (), [u8], ()>;
pub(crate) type ActiveRequest =
    iceoryx2::active_request::ActiveRequest<Ipc, [f64], RequestHeader, [f64], ResponseHeader>;
pub(crate) type LoanedResponse = iceoryx2::response_mut_uninit::ResponseMutUninit<
    Ipc,
    [std::mem::MaybeUninit<f64>],
    ResponseHeader,
>;
