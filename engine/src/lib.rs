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
//! - [`body`]: the simulated bodies (the n-DOF planar arm, the quadruped, the playground);
//! - [`memory`]: the learner's samples and their nearest-neighbour index;
//! - [`jacobian`]: the local least-squares Jacobian and its pseudo-inverse;
//! - [`learner`]: a body with its lower level of active learning (§2.3.3);
//! - [`maturation`]: McSAGG-RIAC's clock ψ(t) and its constraints (§3.1);
//! - [`strategy`]: SAGG-RIAC, SAGG-Random, ACTUATOR-Random, ACTUATOR-RIAC, McSAGG-RIAC, IAC;
//! - [`developmental_stages`]: the Playground's behaviour curves (Fig. 2) and stages (Table 1);
//! - [`evaluation`]: reaching fixed test goals with the learned model;
//! - [`run`]: config + seed → an iterator of [`event::Event`]s.
//!
//! The engine does no I/O and has no clock: a run is decided by its
//! [`config::Config`] (seed included) and its test goals.
//!
//! ## A run in a few lines
//!
//! A [`Config`] is the TOML of a preset (`assets/presets/`); fields left out
//! take their defaults (`docs/guide/config.md` lists every one). A [`Run`] is
//! an iterator of [`Event`]s: goals chosen, reaching attempts, region splits,
//! evaluations on the test goals. Here a 7-DOF arm learns by SAGG-RIAC for
//! 400 micro-actions and is evaluated on four test goals at the start and at
//! the end:
//!
//! ```
//! use babble_engine::{Config, Event, Run};
//!
//! let config: Config = toml::from_str(
//!     r#"
//!     strategy = "sagg-riac"
//!     steps = 400
//!     seed = 1
//!
//!     [arm]
//!     dofs = 7
//!
//!     [evaluation]
//!     every = 0   # at step 0 and at the last step only
//!     "#,
//! )
//! .expect("a valid config");
//! let test_goals = vec![vec![30.0, 10.0], vec![20.0, -25.0], vec![40.0, 0.0], vec![10.0, 30.0]];
//!
//! let mut run = Run::new(config, test_goals).expect("the config validates");
//! let (mut attempts, mut errors) = (0, Vec::new());
//! for event in &mut run {
//!     match event {
//!         Event::AttemptFinished { competence, .. } => {
//!             assert!((-1.0..=0.0).contains(&competence));
//!             attempts += 1;
//!         }
//!         Event::Evaluation(e) => errors.push((e.step, e.mean)),
//!         _ => {}
//!     }
//! }
//! assert!(run.is_finished());
//! assert_eq!(run.steps(), 400);
//! assert!(attempts > 0);
//! // The untrained arm at step 0, then the learned one at step 400.
//! assert_eq!(errors.iter().map(|&(step, _)| step).collect::<Vec<_>>(), [0, 400]);
//! assert!(errors.iter().all(|&(_, mean)| mean.is_finite() && mean >= 0.0));
//! ```
//!
//! Runs are deterministic: the same config, seed and test goals give the
//! same events, on any machine.

pub mod body;
pub mod competence;
pub mod config;
pub mod developmental_stages;
pub mod evaluation;
pub mod event;
pub mod goal_selection;
pub mod jacobian;
pub mod learner;
pub mod maturation;
pub mod memory;
pub mod region_tree;
pub mod run;
pub mod social;
pub mod space;
pub mod strategy;

/// The random generator of every run: ChaCha8, portable and reproducible from a seed.
pub type Rng = rand_chacha::ChaCha8Rng;

pub use config::Config;
pub use event::Event;
pub use run::Run;
