//! The multibody (3D) collision engine. Every car is a car body, two bogie frames, four
//! wheelsets and two coupler mounting bases, all rigid 6-DOF bodies; suspensions, car-end
//! structures, couplers, devices and wheel–rail contacts are penalty force elements
//! between them (no constraint solver), integrated explicitly.
//!
//! Frames: x along the track (the train runs towards +x), y to the left, z up; the rail
//! top is z = 0. Body angular velocities and torques are in body frames.

pub mod channels;
pub mod elements;
pub mod linear;
pub mod model;
pub mod run;
pub mod state;
pub mod summary;
pub mod wheel;

pub use model::Model;
pub use run::{run, Output};
pub use state::State;
pub use summary::Summary;
