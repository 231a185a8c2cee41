//! The adaptive maturational clock ψ(t) (§3.1.1, SPEC §5).
//!
//! ψ rises when the global competence, after a period of progress, is
//! stabilising: with CP(W) = mean(newer half of W) − mean(older half of W)
//! (no absolute value) over the last ζ attempts anywhere in S',
//!
//! ψ ← ψ + min(max_evol, λ / CP(newer ζ/2))
//!   if 0 < CP(newer ζ/2) < max_CP and CP(older ζ/2) > 0 and ψ < ψ_max,
//!
//! and ψ stays put otherwise. ψ is clamped at ψ_max (the chapter's rule would
//! let one last step overshoot it).

use serde::{Deserialize, Serialize};

/// The clock's constants.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClockParams {
    /// ψ_max: where every constraint is lifted (§3.1.3: 10).
    pub psi_max: f64,
    /// ζ: attempts (sub-goals included) the clock looks back over; even, ≥ 4.
    /// Default 40, so each CP compares two means of 10 competences. The arm's
    /// γ are mostly 0 (reached) or near −1 (timed out), so CP over fewer
    /// values is dominated by which of the two a handful of attempts gave.
    pub window: usize,
    /// λ > 0: a step of ψ is λ / CP. Default 0.01: at CP = max_CP a step is
    /// 0.1, half of max_evol, so slowing progress speeds the clock up.
    pub lambda: f64,
    /// max_evol: the largest step of ψ per attempt. Default 0.2. On the 3-DOF
    /// arm of §3.1.3 (about 1 000 attempts in 15 000 steps) the three
    /// conditions held after 5–10 % of the attempts (measured on its
    /// goals.csv); with 0.2 ψ reached ψ_max within the 15 000 steps on 9 of
    /// seeds 1–10 (at 0.1 it ended between 4.9 and 7.3 on seeds 1–5).
    pub max_evol: f64,
    /// max_CP: a progress below this counts as "stabilising". Default 0.1, a
    /// tenth of the competence range [−1, 0]; 0.05 held half as often.
    pub max_cp: f64,
}

impl Default for ClockParams {
    fn default() -> Self {
        Self { psi_max: 10.0, window: 40, lambda: 0.01, max_evol: 0.2, max_cp: 0.1 }
    }
}

/// CP of a window, oldest first: mean of its newer half minus mean of its
/// older half (an odd window drops its oldest value). 0 below two values.
pub fn competence_progress(values: &[f64]) -> f64 {
    let h = values.len() / 2;
    if h == 0 {
        return 0.0;
    }
    let n = values.len();
    let older: f64 = values[n - 2 * h..n - h].iter().sum();
    let newer: f64 = values[n - h..].iter().sum();
    (newer - older) / h as f64
}

/// ψ(t) and the competences it is computed from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Clock {
    params: ClockParams,
    psi: f64,
    /// The last ζ competences, a ring: `next` is where the oldest sits once full.
    ring: Vec<f64>,
    next: usize,
    /// The window in time order, rebuilt from the ring at each update.
    ordered: Vec<f64>,
}

impl Clock {
    pub fn new(params: ClockParams) -> Self {
        Self { params, psi: 0.0, ring: Vec::with_capacity(params.window), next: 0, ordered: Vec::with_capacity(params.window) }
    }

    pub fn psi(&self) -> f64 {
        self.psi
    }

    pub fn params(&self) -> ClockParams {
        self.params
    }

    /// Records one attempt's competence γ and updates ψ; returns whether ψ moved.
    pub fn observe(&mut self, competence: f64) -> bool {
        let z = self.params.window;
        if self.ring.len() < z {
            self.ring.push(competence);
        } else {
            self.ring[self.next] = competence;
            self.next = (self.next + 1) % z;
        }
        if self.ring.len() < z || self.psi >= self.params.psi_max {
            return false;
        }
        self.ordered.clear();
        self.ordered.extend_from_slice(&self.ring[self.next..]);
        self.ordered.extend_from_slice(&self.ring[..self.next]);
        let (older, newer) = self.ordered.split_at(z / 2);
        let (cp_new, cp_old) = (competence_progress(newer), competence_progress(older));
        if !(cp_new > 0.0 && cp_new < self.params.max_cp && cp_old > 0.0) {
            return false;
        }
        let step = self.params.max_evol.min(self.params.lambda / cp_new);
        self.psi = (self.psi + step).min(self.params.psi_max);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ClockParams {
        ClockParams { psi_max: 1.0, window: 8, lambda: 0.01, max_evol: 0.5, max_cp: 0.3 }
    }

    #[test]
    fn cp_by_hand() {
        // [-1, -1, -0.5, -0.5]: newer mean -0.5, older -1 → +0.5.
        assert_eq!(competence_progress(&[-1.0, -1.0, -0.5, -0.5]), 0.5);
        // Getting worse is negative: no absolute value.
        assert_eq!(competence_progress(&[-0.5, -0.5, -1.0, -1.0]), -0.5);
        // Odd: the oldest is dropped, [-0.8, -0.6] → 0.2.
        assert!((competence_progress(&[-5.0, -0.8, -0.6]) - 0.2).abs() < 1e-12);
        assert_eq!(competence_progress(&[-0.3]), 0.0);
    }

    /// A window of 8 where both halves progress: older half
    /// [-1, -1, -0.6, -0.6] (CP +0.4), newer half [-0.5, -0.5, -0.4, -0.4] (CP +0.1).
    const PROGRESS: [f64; 8] = [-1.0, -1.0, -0.6, -0.6, -0.5, -0.5, -0.4, -0.4];

    #[test]
    fn does_not_move_before_a_full_window() {
        let mut c = Clock::new(params());
        for (i, &g) in PROGRESS.iter().enumerate() {
            let moved = c.observe(g);
            // Only the 8th attempt completes the window of ζ = 8.
            assert_eq!(moved, i == 7, "attempt {}", i + 1);
        }
        // CP(newer) = 0.1 ∈ (0, 0.3), CP(older) = 0.4 > 0: step min(0.5, 0.01/0.1) = 0.1.
        assert!((c.psi() - 0.1).abs() < 1e-12, "{}", c.psi());
    }

    fn after(window: [f64; 8]) -> f64 {
        let mut c = Clock::new(params());
        for g in window {
            c.observe(g);
        }
        c.psi()
    }

    #[test]
    fn moves_only_under_the_three_conditions() {
        assert!(after(PROGRESS) > 0.0);
        // CP(newer) = 0: no progress lately.
        assert_eq!(after([-1.0, -1.0, -0.6, -0.6, -0.5, -0.5, -0.5, -0.5]), 0.0);
        // CP(newer) = -0.1 < 0: getting worse.
        assert_eq!(after([-1.0, -1.0, -0.6, -0.6, -0.4, -0.4, -0.5, -0.5]), 0.0);
        // CP(newer) = 0.4 ≥ max_CP = 0.3: still progressing fast, not stabilising.
        assert_eq!(after([-1.0, -1.0, -0.6, -0.6, -0.8, -0.8, -0.4, -0.4]), 0.0);
        // CP(older) = 0: no earlier progress.
        assert_eq!(after([-0.6, -0.6, -0.6, -0.6, -0.5, -0.5, -0.4, -0.4]), 0.0);
        // CP(older) < 0.
        assert_eq!(after([-0.6, -0.6, -1.0, -1.0, -0.5, -0.5, -0.4, -0.4]), 0.0);
    }

    #[test]
    fn small_progress_steps_are_capped_by_max_evol() {
        // CP(newer) = 0.01: λ / CP = 1 > max_evol = 0.5.
        let w = [-1.0, -1.0, -0.6, -0.6, -0.5, -0.5, -0.49, -0.49];
        assert!((after(w) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn never_exceeds_psi_max() {
        let mut c = Clock::new(params());
        // Steady progress of 0.01 per attempt: every half window has CP = 0.02,
        // so each update adds min(0.5, 0.01 / 0.02) = 0.5, and 0.5 + 0.5 + 0.5
        // would pass ψ_max = 1.
        let mut history = Vec::new();
        for k in 0..100 {
            c.observe(-1.0 + 0.01 * f64::from(k));
            history.push(c.psi());
        }
        assert!(history.iter().all(|&p| p <= 1.0), "{history:?}");
        let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(near(history[7], 0.5) && near(history[8], 1.0) && history[9] == 1.0, "{:?}", &history[..10]);
        assert!(!c.observe(0.0), "ψ_max reached: the clock is stopped");
    }
}
