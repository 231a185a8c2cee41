//! # babble
//!
//! The babble command line — headless runs (`babble run`) and comparisons of
//! strategies over seeds (`babble compare`) — on top of `babble-engine`. The
//! dashboard server joins it here. Nothing in this crate decides anything about
//! learning: it runs the engine and writes, plots and compares what it reports.

pub mod assets;
pub mod cli;
pub mod report;
pub mod run_folder;
