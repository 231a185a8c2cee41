//! The quadruped as the body of a [`SynergyLearner`](super::synergy::SynergyLearner):
//! a synergy in, the displacement (u, v, θ) out.

use super::synergy::EpisodicBody;
use crate::body::quadruped::{Gait, Quadruped, QuadrupedConfig};
use crate::space::Bounds;

/// Physics steps between two recorded poses of a watched gait.
const GAIT_EVERY: usize = 2;

impl EpisodicBody for Quadruped {
    fn command_space(&self) -> Bounds {
        QuadrupedConfig::synergy_space()
    }

    fn rest_outcome(&self) -> Vec<f64> {
        Quadruped::rest_outcome().to_vec()
    }

    fn execute(&self, command: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.experiment(command).to_array());
    }

    /// The trunk seen from above where the experimentation left it, in
    /// outcome units (u forward, v left): its outline, then a line to the head.
    fn posture(&self, outcome: &[f64]) -> Vec<[f64; 2]> {
        let c = self.config();
        let s = c.units_per_metre;
        let (hx, hz) = (c.trunk[0] * s, c.trunk[2] * s);
        let (sin, cos) = outcome[2].sin_cos();
        let at = |x: f64, y: f64| [outcome[0] + cos * x - sin * y, outcome[1] + sin * x + cos * y];
        let head = c.head_offset[0] * s + c.head[0] * s;
        vec![at(hx, hz), at(-hx, hz), at(-hx, -hz), at(hx, -hz), at(hx, hz), at(hx, 0.0), at(head, -c.head_offset[2] * s)]
    }

    fn gait(&self, command: &[f64]) -> Option<Gait> {
        Some(self.watch(command, GAIT_EVERY).1)
    }
}
