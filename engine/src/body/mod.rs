//! The simulated bodies. A body is the world the learner acts on: the learner
//! sends motor commands and observes outcomes, and never reads the body's
//! model (forward kinematics, physics) to decide anything (SPEC §2).

pub mod planar_arm;

pub use planar_arm::{ArmConfig, PlanarArm, Segments};
