//! The message of the last failed call: kept per model (`torqued_last_error(m)`), and per
//! thread for calls that have no model yet (`torqued_last_error(NULL)`: opening a client or a
//! model).

use std::cell::RefCell;
use std::ffi::c_char;
use std::fmt::Write as _;

use ::torqued_client::{ClientError, Status, FIELD_NAMES};

use crate::model::torqued_model;
use crate::status::torqued_status;

/// A failed call's message (NUL-terminated) and, where the server said, the configuration and
/// field at fault.
#[derive(Debug)]
pub(crate) struct LastError {
    message: String,
    configuration: i64,
    field: &'static [u8],
}

impl LastError {
    pub(crate) fn new() -> LastError {
        let mut message = String::with_capacity(512);
        message.push('\0');
        LastError {
            message,
            configuration: -1,
            field: b"\0",
        }
    }

    /// Records `error`; returns its status.
    pub(crate) fn set(&mut self, error: &ClientError) -> torqued_status {
        self.message.clear();
        let _ = write!(self.message, "{error}");
        // A message never holds a NUL of its own: C would read it as the end.
        self.message.retain(|c| c != '\0');
        self.message.push('\0');
        (self.configuration, self.field) = (-1, b"\0");
        if let ClientError::Rejected { status, header } = error {
            if matches!(
                status,
                Status::NonFiniteInput | Status::NonFiniteResult | Status::NotUnitQuaternion
            ) {
                self.configuration = header.detail_config as i64;
            }
            if *status == Status::NonFiniteInput {
                self.field = match FIELD_NAMES.get(header.detail_field as usize) {
                    Some(&"q") => b"q\0",
                    Some(&"qd") => b"qd\0",
                    Some(&"qdd") => b"qdd\0",
                    Some(&"tau") => b"tau\0",
                    Some(&"wrench") => b"wrench\0",
                    Some(&"payload") => b"payload\0",
                    _ => b"\0",
                };
            }
        }
        if let ClientError::WrongLength { field, .. } = error {
            self.field = field_name(field);
        }
        torqued_status::of(error)
    }

    /// Records a message of this library's own (a bad argument, a caught panic).
    pub(crate) fn set_message(&mut self, status: torqued_status, message: &str) -> torqued_status {
        self.message.clear();
        self.message.push_str(message);
        self.message.retain(|c| c != '\0');
        self.message.push('\0');
        (self.configuration, self.field) = (-1, b"\0");
        status
    }

    fn message(&self) -> *const c_char {
        self.message.as_ptr().cast()
    }
}

/// The NUL-terminated name of a client-side length error's field.
fn field_name(field: &str) -> &'static [u8] {
    match field {
        "q" => b"q\0",
        "qd" => b"qd\0",
        "qdd" => b"qdd\0",
        "tau" => b"tau\0",
        "M" => b"M\0",
        "com" => b"com\0",
        "Jcom" => b"Jcom\0",
        "out" => b"out\0",
        _ => b"\0",
    }
}

thread_local! {
    static THREAD_LAST_ERROR: RefCell<LastError> = RefCell::new(LastError::new());
}

/// Records an error of a call that has no model (opening a client or a model).
pub(crate) fn set_thread_error(error: &ClientError) -> torqued_status {
    THREAD_LAST_ERROR.with(|last| last.borrow_mut().set(error))
}

/// Records a message of a call that has no model.
pub(crate) fn set_thread_message(status: torqued_status, message: &str) -> torqued_status {
    THREAD_LAST_ERROR.with(|last| last.borrow_mut().set_message(status, message))
}

/// The message of `m`'s last failed call ("" if none failed), valid until `m`'s next failing
/// call or `torqued_model_close(m)`. With `m` NULL: the message of the calling thread's last
/// failed `torqued_client_open*` or `torqued_model_open`, valid until that thread's next one.
/// Same thread rules as `m`'s other calls; with NULL, any thread.
#[no_mangle]
pub unsafe extern "C" fn torqued_last_error(m: *const torqued_model) -> *const c_char {
    // SAFETY: the caller passes NULL or a model from `torqued_model_open` not yet closed.
    match unsafe { m.as_ref() } {
        Some(model) => model.error.message(),
        // The thread-local outlives the call; its buffer moves only when a later failing call
        // of this thread rewrites it, which the contract above allows.
        None => THREAD_LAST_ERROR.with(|last| last.borrow().message()),
    }
}

/// The configuration (0-based, within the call's n) that `m`'s last failed call stopped at,
/// where the server named one (a non-finite input or result, a quaternion off unit); −1
/// otherwise. Same thread rules as `m`'s other calls.
#[no_mangle]
pub unsafe extern "C" fn torqued_last_error_configuration(m: *const torqued_model) -> i64 {
    // SAFETY: as in `torqued_last_error`.
    match unsafe { m.as_ref() } {
        Some(model) => model.error.configuration,
        None => -1,
    }
}

/// The field ("q", "qd", "qdd", "tau", "M", …) of `m`'s last failed call where one was at
/// fault, "" otherwise; a constant string. Same thread rules as `m`'s other calls.
#[no_mangle]
pub unsafe extern "C" fn torqued_last_error_field(m: *const torqued_model) -> *const c_char {
    // SAFETY: as in `torqued_last_error`.
    match unsafe { m.as_ref() } {
        Some(model) => model.error.field.as_ptr().cast(),
        None => c"".as_ptr(),
    }
}
