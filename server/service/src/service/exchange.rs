//! A request and the response being written for it, over either transport: iceoryx2 (the
//! request in shared memory, the response loaned there) or Zenoh (both owned by the server:
//! the request's values copied out of the query, the response sent as bytes). The answering
//! code (`answer`, `batches`) is the same for both.

use std::mem::MaybeUninit;

use iceoryx2::port::LoanError;
use torqued_shared::protocol::{RequestHeader, ResponseHeader, Status};
use tracing::{debug, warn};

use super::ports::{ActiveRequest, LoanedResponse};
use crate::zenoh_front::ZenohRequest;

/// A request being answered.
pub(crate) enum Exchange {
    /// From a client handle's iceoryx2 port.
    Ipc(ActiveRequest),
    /// From a Zenoh query.
    Zenoh(ZenohRequest),
}

/// The response of an [`Exchange`], loaned at the size its request implies, its values written
/// by the evaluation before it is sent. (The iceoryx2 variant is kept inline: boxing it would
/// allocate per request on the service thread, which answers without allocating.)
#[allow(clippy::large_enum_variant)]
pub(crate) enum Reply {
    /// In the instance's shared memory.
    Ipc(LoanedResponse),
    /// On the server's heap, sent as bytes.
    Zenoh(Vec<MaybeUninit<f64>>),
}

impl Reply {
    /// The response's values, written or not.
    pub(crate) fn payload(&self) -> &[MaybeUninit<f64>] {
        match self {
            Reply::Ipc(response) => response.payload(),
            Reply::Zenoh(values) => values,
        }
    }

    /// The response's values, to be written.
    pub(crate) fn payload_mut(&mut self) -> &mut [MaybeUninit<f64>] {
        match self {
            Reply::Ipc(response) => response.payload_mut(),
            Reply::Zenoh(values) => values,
        }
    }

    /// The values as `f64`.
    ///
    /// # Safety
    /// Every value must have been written.
    pub(crate) unsafe fn written(&self) -> &[f64] {
        let written = self.payload();
        // SAFETY: every value is initialised (the caller's promise), and `MaybeUninit<f64>`
        // has the layout of `f64`, so the slice may be read as `[f64]`.
        unsafe { std::slice::from_raw_parts(written.as_ptr().cast::<f64>(), written.len()) }
    }
}

impl Exchange {
    /// The request's header.
    pub(crate) fn header(&self) -> &RequestHeader {
        match self {
            Exchange::Ipc(active) => active.user_header(),
            Exchange::Zenoh(request) => &request.header,
        }
    }

    /// The request's values.
    pub(crate) fn payload(&self) -> &[f64] {
        match self {
            Exchange::Ipc(active) => active.payload(),
            Exchange::Zenoh(request) => &request.values,
        }
    }

    /// A response of exactly `len` values, or the status to answer with instead.
    pub(crate) fn loan(&self, len: usize) -> Result<Reply, Status> {
        match self {
            Exchange::Ipc(active) => match active.loan_slice_uninit(len) {
                Ok(response) if response.payload().len() == len => Ok(Reply::Ipc(response)),
                Ok(response) => {
                    warn!(
                        len,
                        got = response.payload().len(),
                        "loaned response of the wrong size"
                    );
                    Err(Status::Internal)
                }
                // Every response slot in use (clients holding many answers), or no room for
                // a segment of this size.
                Err(e @ (LoanError::OutOfMemory | LoanError::ExceedsMaxLoans)) => {
                    debug!(len, "cannot loan a response: {e:?}");
                    Err(Status::OutOfMemory)
                }
                Err(e) => {
                    warn!(len, "cannot loan a response: {e:?}");
                    Err(Status::Internal)
                }
            },
            Exchange::Zenoh(_) => {
                let mut values = Vec::new();
                if values.try_reserve_exact(len).is_err() {
                    return Err(Status::OutOfMemory);
                }
                values.resize(len, MaybeUninit::uninit());
                Ok(Reply::Zenoh(values))
            }
        }
    }

    /// Answers with a header and no values (a rejection, a payload change).
    pub(crate) fn send_header_only(&self, header: ResponseHeader) {
        match self {
            Exchange::Ipc(active) => match active.loan_slice_uninit(0) {
                Ok(response) if response.payload().is_empty() => {
                    // SAFETY: an empty payload has no value to initialise.
                    unsafe { self.send_written(Reply::Ipc(response), header) }
                }
                Ok(_) => warn!("loaned a non-empty response for a header-only answer"),
                Err(e) => warn!("cannot loan a response: {e:?}"),
            },
            Exchange::Zenoh(request) => request.reply(header, &[]),
        }
    }

    /// Sends `reply` under `header`.
    ///
    /// # Safety
    /// Every value of the reply's payload must have been written.
    pub(crate) unsafe fn send_written(&self, reply: Reply, header: ResponseHeader) {
        match (self, reply) {
            (Exchange::Ipc(_), Reply::Ipc(mut response)) => {
                *response.user_header_mut() = header;
                // SAFETY: the caller guarantees that the whole payload is initialised.
                let response = unsafe { response.assume_init() };
                if let Err(e) = response.send() {
                    debug!("response not delivered (client gone?): {e:?}");
                }
            }
            (Exchange::Zenoh(request), reply @ Reply::Zenoh(_)) => {
                // SAFETY: the caller guarantees that the whole payload is initialised.
                request.reply(header, unsafe { reply.written() })
            }
            _ => warn!("a response of one transport for a request of the other: not sent"),
        }
    }
}
