//! Social guidance (§4; SPEC §7): what a person, or a program standing in
//! for one, gives the learner besides its own choices. Social goals are
//! queued by [`crate::Run::inject_goal`]; under McSAGG-RIAC they also seed a
//! new sphere of goals. Demonstrations — whole commands the learner does
//! and learns from as its own — go to IAC ([`crate::Run::demonstrate`]).
//!
//! A **teacher** ([`teacher`]) is a solver outside the learner that knows
//! the body and produces a command for a point of the goal space: the
//! command a demonstration of that point would give.

pub mod teacher;
