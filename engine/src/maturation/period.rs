//! The control period between motor impulses (eq. 5): the myelination-limited
//! frequency of muscular impulses. The chapter gives the frequency
//! f(t) = (−(p_max − p_min)/ψ_max · ψ(t) + p_max)⁻¹; we work with its inverse,
//! the period in time steps, which is what the controller uses.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PeriodParams {
    pub enabled: bool,
    /// p_max: time steps between impulses at ψ = 0 (§3.1.3: 3).
    pub max: f64,
    /// p_min: time steps between impulses at ψ_max (§3.1.3: 1).
    pub min: f64,
    /// 0: eq. 5 as written, continuous in ψ. q > 0: ψ is rounded down to a
    /// multiple of q first, so the period jumps; q = 5 with ψ_max = 10 gives
    /// the §3.1.3 variant: 3 steps below ψ = 5, 2 from ψ = 5, 1 at ψ_max.
    pub quantum: f64,
}

impl Default for PeriodParams {
    fn default() -> Self {
        Self { enabled: true, max: 3.0, min: 1.0, quantum: 0.0 }
    }
}

impl PeriodParams {
    /// f⁻¹(ψ), in time steps (a real number; see [`Self::steps`]).
    pub fn period(&self, psi: f64, psi_max: f64) -> f64 {
        let psi = if self.quantum > 0.0 { (psi / self.quantum).floor() * self.quantum } else { psi };
        -(self.max - self.min) / psi_max * psi + self.max
    }

    /// The period the controller applies: a whole number of time steps ≥ 1,
    /// f⁻¹(ψ) rounded to the nearest.
    pub fn steps(&self, psi: f64, psi_max: f64) -> u32 {
        self.period(psi, psi_max).round().max(1.0) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq5_at_zero_half_and_max() {
        let p = PeriodParams::default();
        assert_eq!([p.period(0.0, 10.0), p.period(5.0, 10.0), p.period(10.0, 10.0)], [3.0, 2.0, 1.0]);
        // In between, linear: ψ = 2.5 → 2.5 steps, f = 0.4.
        assert_eq!(p.period(2.5, 10.0), 2.5);
        assert_eq!([p.steps(0.0, 10.0), p.steps(5.0, 10.0), p.steps(10.0, 10.0)], [3, 2, 1]);
        assert_eq!(p.steps(6.0, 10.0), 2); // 1.8 → 2
    }

    #[test]
    fn the_jump_at_psi_5() {
        let p = PeriodParams { quantum: 5.0, ..PeriodParams::default() };
        assert_eq!(p.period(0.0, 10.0), 3.0);
        assert_eq!(p.period(4.999, 10.0), 3.0);
        assert_eq!(p.period(5.0, 10.0), 2.0);
        assert_eq!(p.period(9.99, 10.0), 2.0);
        assert_eq!(p.period(10.0, 10.0), 1.0);
    }
}
