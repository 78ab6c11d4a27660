//! The longitudinal (1D) collision engine: cars as point masses on one axis, couplers,
//! end structures, car-end contacts and devices as axial elements between them.

pub mod channels;
pub mod model;
pub mod run;
pub mod state;
pub mod summary;
pub use crate::scenario as spec;

pub use model::{ElementKind, Model};
pub use run::{run, Output};
pub use spec::Scenario;
pub use state::State;
pub use summary::Summary;
