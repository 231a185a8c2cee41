//! The perception tolerance ε_D(t) (eq. 6): how close the hand must be for the
//! learner to tell it from the goal — poor acuity early, finer later.
//! ε_D(ψ) = −(ε_Dmax − ε_Dmin)/ψ_max · ψ + ε_Dmax.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ToleranceParams {
    pub enabled: bool,
    /// ε_Dmax, at ψ = 0 (§3.1.3: 5 units, a tenth of the arm's length).
    pub max: f64,
    /// ε_Dmin, at ψ_max (§3.1.3: 1 unit).
    pub min: f64,
}

impl Default for ToleranceParams {
    fn default() -> Self {
        Self { enabled: true, max: 5.0, min: 1.0 }
    }
}

impl ToleranceParams {
    /// ε_D(ψ), a distance in S'.
    pub fn tolerance(&self, psi: f64, psi_max: f64) -> f64 {
        -(self.max - self.min) / psi_max * psi + self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq6_at_zero_half_and_max() {
        let t = ToleranceParams::default();
        assert_eq!([t.tolerance(0.0, 10.0), t.tolerance(5.0, 10.0), t.tolerance(10.0, 10.0)], [5.0, 3.0, 1.0]);
    }
}
