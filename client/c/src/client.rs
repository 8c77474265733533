//! Opening and closing a client: a connection to the server of one iceoryx2 instance.

use std::ffi::{c_char, CStr};
use std::time::Duration;

use ::torqued_client::{Client, ClientOptions, Polling};

use crate::last_error::{set_thread_error, set_thread_message};
use crate::status::torqued_status;

/// A connection to a torqued server. Opaque; from `torqued_client_open*`, freed by
/// `torqued_client_close`.
#[allow(non_camel_case_types)]
#[derive(Debug)]
pub struct torqued_client {
    pub(crate) client: Client,
}

/// How a call waits for its answer.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(non_camel_case_types)]
pub enum torqued_polling {
    /// Busy-poll for up to 200 µs, then yield the core between polls, then sleep: lowest
    /// latency on an idle machine (the default).
    TORQUED_POLLING_SPIN = 0,
    /// Sleep between polls from the start: frees the core, costs latency.
    TORQUED_POLLING_SLEEP = 1,
    /// Busy-poll until the answer or the timeout, never yielding: for a real-time loop under
    /// SCHED_FIFO on a core of its own.
    TORQUED_POLLING_BUSY = 2,
}

/// Options of a client (`torqued_options_default()`, then change what you need).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
#[allow(non_camel_case_types)]
pub struct torqued_options {
    /// How long a call waits for its answer before `TORQUED_TIMEOUT` (ms; default 5000).
    pub timeout_ms: u32,
    /// How a call waits.
    pub polling: torqued_polling,
    /// How long opening waits for a server that is not there yet before `TORQUED_NO_SERVER`
    /// (ms; default 0: fail at once).
    pub start_wait_ms: u32,
    /// How long a call keeps looking for a restarted server before `TORQUED_SERVER_GONE`
    /// (ms; default 2000).
    pub reattach_timeout_ms: u32,
    /// Round trips made when a model is opened, so that its first call is as fast as the
    /// others (default 8).
    pub warmup_round_trips: u32,
}

/// The default options. Any thread.
#[no_mangle]
pub extern "C" fn torqued_options_default() -> torqued_options {
    let defaults = ClientOptions::default();
    torqued_options {
        timeout_ms: millis(defaults.timeout),
        polling: torqued_polling::TORQUED_POLLING_SPIN,
        start_wait_ms: millis(defaults.start_wait),
        reattach_timeout_ms: millis(defaults.reattach_timeout),
        warmup_round_trips: defaults.warmup_round_trips as u32,
    }
}

fn millis(d: Duration) -> u32 {
    d.as_millis().min(u32::MAX as u128) as u32
}

/// Connects to the server of `instance` (NULL: `$TORQUED_INSTANCE`, or "torqued") with the
/// default options; `*out` receives the client. On failure `*out` is NULL and
/// `torqued_last_error(NULL)` says why. Any thread; the client then belongs to it.
#[no_mangle]
pub unsafe extern "C" fn torqued_client_open(
    instance: *const c_char,
    out: *mut *mut torqued_client,
) -> torqued_status {
    let options = torqued_options_default();
    // SAFETY: the caller's pointers, passed on under the same contract.
    unsafe { torqued_client_open_with(instance, &options, out) }
}

/// [`torqued_client_open`] with `options` (NULL: the defaults).
#[no_mangle]
pub unsafe extern "C" fn torqued_client_open_with(
    instance: *const c_char,
    options: *const torqued_options,
    out: *mut *mut torqued_client,
) -> torqued_status {
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if out.is_null() {
            return set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "out is NULL");
        }
        // SAFETY: `out` is not NULL and points at the caller's pointer.
        unsafe { *out = std::ptr::null_mut() };
        let instance = if instance.is_null() {
            std::env::var("TORQUED_INSTANCE").unwrap_or_else(|_| "torqued".to_string())
        } else {
            // SAFETY: the caller passes a NUL-terminated string.
            match unsafe { CStr::from_ptr(instance) }.to_str() {
                Ok(name) => name.to_string(),
                Err(_) => {
                    return set_thread_message(
                        torqued_status::TORQUED_BAD_ARGUMENT,
                        "instance is not UTF-8",
                    )
                }
            }
        };
        // SAFETY: NULL or the caller's options.
        let options = unsafe { options.as_ref() }
            .copied()
            .unwrap_or_else(|| torqued_options_default());
        let options = ClientOptions {
            polling: match options.polling {
                torqued_polling::TORQUED_POLLING_SPIN => Polling::Spin,
                torqued_polling::TORQUED_POLLING_SLEEP => Polling::Sleep,
                torqued_polling::TORQUED_POLLING_BUSY => Polling::Busy,
            },
            timeout: Duration::from_millis(options.timeout_ms as u64),
            warmup_round_trips: options.warmup_round_trips as usize,
            reattach_timeout: Duration::from_millis(options.reattach_timeout_ms as u64),
            start_wait: Duration::from_millis(options.start_wait_ms as u64),
        };
        match Client::connect_with(&instance, options) {
            Ok(client) => {
                // SAFETY: checked not NULL above.
                unsafe { *out = Box::into_raw(Box::new(torqued_client { client })) };
                torqued_status::TORQUED_OK
            }
            Err(e) => set_thread_error(&e),
        }
    }));
    result.unwrap_or_else(|_| {
        set_thread_message(
            torqued_status::TORQUED_CLIENT_BUG,
            "torqued_client_open panicked",
        )
    })
}

/// Sets how long every call of `c`'s models waits for its answer before `TORQUED_TIMEOUT`.
/// The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_client_set_timeout_ms(
    c: *mut torqued_client,
    timeout_ms: u32,
) -> torqued_status {
    // SAFETY: NULL or a client from `torqued_client_open*` not yet closed.
    match unsafe { c.as_ref() } {
        Some(c) => {
            c.client
                .set_timeout(Duration::from_millis(timeout_ms as u64));
            torqued_status::TORQUED_OK
        }
        None => set_thread_message(torqued_status::TORQUED_BAD_ARGUMENT, "client is NULL"),
    }
}

/// Closes the connection (NULL: nothing). Models opened from `c` stay usable until closed.
/// The client's thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_client_close(c: *mut torqued_client) {
    if !c.is_null() {
        // SAFETY: `c` came from `Box::into_raw` in `torqued_client_open_with` and is closed
        // once, as the contract says.
        drop(unsafe { Box::from_raw(c) });
    }
}
