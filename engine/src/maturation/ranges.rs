//! Proximo-distal joint ranges (eq. 7): r_i(ψ) = min(r_0 + ψ·k_i, r_max), with
//! k_1 ≥ k_2 ≥ … ≥ k_n, so joints near the base are freed first (Fig. 8).
//!
//! The learner may command joint i only within [−r_i, r_i] around the rest
//! posture. Eq. 7 is the case r_0 = 0; we add the intercept r_0 because at
//! r_i = 0 the arm cannot move at all, its competence is then constant, CP is 0
//! and ψ — which only rises on positive progress — would never leave 0.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangeParams {
    pub enabled: bool,
    /// k_1 (rad per unit of ψ) of the joint at the base.
    pub k_first: f64,
    /// k_n of the last joint; the k_i in between are evenly spaced, so
    /// k_first ≥ k_last gives the proximo-distal order.
    pub k_last: f64,
    /// r_0 (rad): every joint's range at ψ = 0. Default 0.05: small moves.
    pub initial: f64,
    /// r_max (rad), the same for every joint. Default π: the joint limits.
    pub max: f64,
}

impl Default for RangeParams {
    /// k from 0.3 to 0.1 rad per unit of ψ: at ψ_max = 10 the base joint is
    /// past π/2 (where the wall stops it anyway) and the last joint at ±1.05
    /// rad, more than the bends the arm's reaching postures use.
    fn default() -> Self {
        Self { enabled: true, k_first: 0.3, k_last: 0.1, initial: 0.05, max: std::f64::consts::PI }
    }
}

impl RangeParams {
    /// k_i of joint `i` (0-based) of `n`.
    pub fn k(&self, i: usize, n: usize) -> f64 {
        if n <= 1 {
            return self.k_first;
        }
        self.k_first + (self.k_last - self.k_first) * i as f64 / (n - 1) as f64
    }

    /// Writes r_i(ψ) for the `out.len()` joints.
    pub fn ranges(&self, psi: f64, out: &mut [f64]) {
        let n = out.len();
        for (i, r) in out.iter_mut().enumerate() {
            *r = (self.initial + psi * self.k(i, n)).min(self.max);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq7_at_zero_half_and_max() {
        // Eq. 7 exactly (r_0 = 0), three joints, k = 0.6, 0.4, 0.2, r_max = 3.
        let p = RangeParams { enabled: true, k_first: 0.6, k_last: 0.2, initial: 0.0, max: 3.0 };
        let mut r = [0.0; 3];
        p.ranges(0.0, &mut r);
        assert_eq!(r, [0.0; 3]);
        p.ranges(5.0, &mut r);
        // 5·0.6 = 3 (= r_max), 5·0.4 = 2, 5·0.2 = 1.
        for (a, b) in r.iter().zip([3.0, 2.0, 1.0]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        p.ranges(10.0, &mut r);
        // 6 → 3, 4 → 3, 2.
        for (a, b) in r.iter().zip([3.0, 3.0, 2.0]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // With the intercept: r_0 + ψ·k.
        let q = RangeParams { initial: 0.05, ..p };
        q.ranges(0.0, &mut r);
        assert_eq!(r, [0.05; 3]);
        q.ranges(5.0, &mut r);
        assert!((r[2] - 1.05).abs() < 1e-12 && r[0] == 3.0);
    }

    #[test]
    fn proximal_joints_first() {
        let p = RangeParams::default();
        let mut r = [0.0; 15];
        for psi in [0.5, 3.0, 7.0] {
            p.ranges(psi, &mut r);
            assert!(r.windows(2).all(|w| w[0] >= w[1]), "{r:?}");
        }
    }
}
