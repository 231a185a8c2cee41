//! # babble-engine
//!
//! Curiosity-driven learning of sensorimotor skills, after Oudeyer, Baranes and
//! Kaplan, *Intrinsically Motivated Learning of Real World Sensorimotor Skills
//! with Developmental Constraints* (the chapter; SPEC.md distils it).
//!
//! One module per idea of the chapter:
//! - [`competence`]: eq. 4, the competence γ of one reaching attempt;
//! - [`region_tree`]: regions of a space, their interest (eq. 2) and splits;
//! - [`goal_selection`]: the three modes p1/p2/p3 and eq. 3;
//! - [`body`]: the simulated bodies (the n-DOF planar arm);
//! - [`memory`]: the learner's samples and their nearest-neighbour index;
//! - [`jacobian`]: the local least-squares Jacobian and its pseudo-inverse;
//! - [`learner`]: a body with its lower level of active learning (§2.3.3);
//! - [`maturation`]: McSAGG-RIAC's clock ψ(t) and its constraints (§3.1);
//! - [`strategy`]: SAGG-RIAC, SAGG-Random, ACTUATOR-Random, ACTUATOR-RIAC, McSAGG-RIAC;
//! - [`evaluation`]: reaching fixed test goals with the learned model;
//! - [`run`]: config + seed → an iterator of [`event::Event`]s.
//!
//! The engine does no I/O and has no clock: a run is decided by its
//! [`config::Config`] (seed included) and its test goals.

pub mod body;
pub mod competence;
pub mod config;
pub mod evaluation;
pub mod event;
pub mod goal_selection;
pub mod jacobian;
pub mod learner;
pub mod maturation;
pub mod memory;
pub mod region_tree;
pub mod run;
pub mod space;
pub mod strategy;

/// The random generator of every run: ChaCha8, portable and reproducible from a seed.
pub type Rng = rand_chacha::ChaCha8Rng;

pub use config::Config;
pub use event::Event;
pub use run::Run;
