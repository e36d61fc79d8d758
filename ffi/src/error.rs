//! Status codes, the [`Error`] type and the thread-local "last error" that
//! the C ABI exposes through `minicell_last_error*`.

use core::cell::RefCell;
use core::fmt;
use std::ffi::CString;

use minicell::{EngineError, InvariantError, MeshError, ParamError};

/// The result code of every fallible C entry point (`MinicellStatus` in C).
///
/// `0` is success; every other value comes with a message retrievable on
/// the same thread through `minicell_last_error()`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullPointer = 1,
    /// A parameter or argument is out of range (the message names it).
    InvalidArgument = 2,
    /// The scene string could not be parsed (the message names the line).
    Scene = 3,
    /// An output buffer is too small; the required length was still written.
    BufferTooSmall = 4,
    /// The requested state violates a hard constraint (bond window, minimal
    /// distance, substrate wall); nothing was changed.
    Constraint = 5,
    /// A checkpoint could not be written or read.
    Checkpoint = 6,
    /// An earlier call on this handle failed with an internal error; the
    /// handle may only be freed.
    Poisoned = 7,
    /// An internal error (a Rust panic, caught at the boundary). Please report it.
    Internal = 8,
}

impl Status {
    /// A static, NUL-terminated name of the code (e.g. `"MINICELL_STATUS_SCENE"`).
    pub fn name(self) -> &'static core::ffi::CStr {
        match self {
            Status::Ok => c"MINICELL_STATUS_OK",
            Status::NullPointer => c"MINICELL_STATUS_NULL_POINTER",
            Status::InvalidArgument => c"MINICELL_STATUS_INVALID_ARGUMENT",
            Status::Scene => c"MINICELL_STATUS_SCENE",
            Status::BufferTooSmall => c"MINICELL_STATUS_BUFFER_TOO_SMALL",
            Status::Constraint => c"MINICELL_STATUS_CONSTRAINT",
            Status::Checkpoint => c"MINICELL_STATUS_CHECKPOINT",
            Status::Poisoned => c"MINICELL_STATUS_POISONED",
            Status::Internal => c"MINICELL_STATUS_INTERNAL",
        }
    }
}

/// An error of the embedding API: a [`Status`] plus a message in words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// The code a C caller receives.
    pub status: Status,
    /// What went wrong, naming the offending parameter, line or vertex.
    pub message: String,
}

impl Error {
    /// An error with code `status` and message `message`.
    pub fn new(status: Status, message: impl Into<String>) -> Error {
        Error {
            status,
            message: message.into(),
        }
    }

    /// A [`Status::InvalidArgument`] error.
    pub fn invalid(message: impl Into<String>) -> Error {
        Error::new(Status::InvalidArgument, message)
    }

    /// A [`Status::Constraint`] error.
    pub fn constraint(message: impl Into<String>) -> Error {
        Error::new(Status::Constraint, message)
    }

    /// A [`Status::NullPointer`] error for argument `arg`.
    pub fn null(arg: &str) -> Error {
        Error::new(Status::NullPointer, format!("argument `{arg}` is NULL"))
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl core::error::Error for Error {}

impl From<ParamError> for Error {
    fn from(e: ParamError) -> Self {
        Error::invalid(e.to_string())
    }
}

impl From<MeshError> for Error {
    fn from(e: MeshError) -> Self {
        Error::invalid(format!("mesh: {e}"))
    }
}

impl From<InvariantError> for Error {
    fn from(e: InvariantError) -> Self {
        Error::constraint(e.to_string())
    }
}

impl From<EngineError> for Error {
    fn from(e: EngineError) -> Self {
        match e {
            EngineError::Param(p) => p.into(),
            EngineError::Invariant(i) => Error::constraint(format!("initial state: {i}")),
            other => Error::constraint(format!("{other}")),
        }
    }
}

/// The last error of this thread.
struct LastError {
    status: Status,
    message: CString,
}

std::thread_local! {
    static LAST_ERROR: RefCell<LastError> = RefCell::new(LastError {
        status: Status::Ok,
        message: CString::default(),
    });
}

/// Records `e` as this thread's last error.
pub(crate) fn set_last_error(e: &Error) {
    // Interior NULs cannot be represented in a C string: replace them.
    let bytes: Vec<u8> = e.message.bytes().map(|b| if b == 0 { b'?' } else { b }).collect();
    let message = CString::new(bytes).unwrap_or_default();
    LAST_ERROR.with(|l| {
        *l.borrow_mut() = LastError {
            status: e.status,
            message,
        }
    });
}

/// Clears this thread's last error (every C entry point does so first).
pub(crate) fn clear_last_error() {
    LAST_ERROR.with(|l| {
        let mut l = l.borrow_mut();
        if l.status != Status::Ok {
            *l = LastError {
                status: Status::Ok,
                message: CString::default(),
            };
        }
    });
}

/// The code of this thread's last error ([`Status::Ok`] if the last call succeeded).
pub fn last_error_status() -> Status {
    LAST_ERROR.with(|l| l.borrow().status)
}

/// The message of this thread's last error (empty if the last call succeeded).
pub fn last_error_message() -> String {
    LAST_ERROR.with(|l| l.borrow().message.to_string_lossy().into_owned())
}

/// Calls `f` with a pointer to this thread's last message (NUL-terminated;
/// valid until the next `minicell_*` call on this thread).
pub(crate) fn with_last_message<R>(f: impl FnOnce(&core::ffi::CStr) -> R) -> R {
    LAST_ERROR.with(|l| f(l.borrow().message.as_c_str()))
}

/// The stored message's pointer. It stays valid after the borrow ends
/// because the `CString`'s heap buffer only changes when a later call
/// replaces the last error.
pub(crate) fn last_message_ptr() -> *const core::ffi::c_char {
    LAST_ERROR.with(|l| l.borrow().message.as_ptr())
}
