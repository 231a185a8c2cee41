//! # babble
//!
//! The babble command line on top of `babble-engine`: the dashboard server
//! (`babble serve`, [`serve`]), headless runs (`babble run`), replays of
//! steered runs (`babble replay`, [`intervention`]) and comparisons of
//! strategies over seeds (`babble compare`). Nothing in this crate decides anything about
//! learning: it runs the engine and writes, plots and compares what it reports.

pub mod assets;
pub mod cli;
pub mod intervention;
pub mod recording;
pub mod report;
pub mod run_folder;
pub mod serve;
pub mod session;
