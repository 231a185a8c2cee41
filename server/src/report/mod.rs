pub mod maturation;
pub mod plots;
pub mod stats;
