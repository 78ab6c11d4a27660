//! railcrash-core: train-collision physics in pure Rust.
//!
//! `laws` holds the force laws (data, evaluated against small histories);
//! `longitudinal` the 1D collision engine built on them.

pub mod error;
pub mod laws;
pub mod longitudinal;

pub use error::{Error, Result};
