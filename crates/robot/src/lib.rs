//! Pure models of the spherical underwater robot (no FFI, no I/O).
//!
//! - [`damping`]: the identified damping table shared by the surrogate plant and the controller.
#![forbid(unsafe_code)]

pub mod damping;
