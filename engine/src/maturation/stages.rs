//! Maturational stages (Fig. 10b): periods where ψ is flat (stationary) and
//! where it rises fast (evolution), told apart online from the slope of ψ over
//! a sliding window of time steps. A boundary is a change of that slope across
//! a threshold — a large second derivative of ψ(t), which is how the chapter
//! marks its stages A–K by eye.
//!
//! Thresholds are in units of ψ_max / budget, the mean slope a run needs to
//! reach ψ_max at its last step, so one setting serves 15 000- and
//! 200 000-step runs alike. Hysteresis (enter above `enter`, leave below
//! `leave`) keeps noise near one threshold from cutting a stage into many.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StageParams {
    /// The slope window, as a fraction of the step budget. Default 0.04 (600
    /// steps of a 15 000-step run): on the 3-DOF preset it finds 11–14 stages
    /// (the chapter marks 11, A–K); 0.02 cut the same curves into 14–23.
    pub window: f64,
    /// An evolution stage starts when the slope reaches this (default 1: as
    /// fast as the mean pace to ψ_max).
    pub enter: f64,
    /// … and ends when the slope falls below this (default 0.4).
    pub leave: f64,
}

impl Default for StageParams {
    fn default() -> Self {
        Self { window: 0.04, enter: 1.0, leave: 0.4 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// ψ flat or slow: competence progress unstable or negative.
    Stationary,
    /// ψ rising fast.
    Evolution,
}

/// A stage that began.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageChange {
    /// 0 for the first stage (A), 1 for B, …
    pub index: u32,
    pub kind: StageKind,
    /// The estimated step where it began: the middle of the slope window at
    /// detection, which is where a sharp change of slope lies when the
    /// windowed slope crosses a threshold halfway between the two slopes.
    pub from: u64,
    /// ψ at `from`.
    pub psi: f64,
}

/// Online stage detector fed (step, ψ) after every clock update.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StageDetector {
    window: u64,
    enter: f64,
    leave: f64,
    samples: VecDeque<(u64, f64)>,
    current: Option<StageChange>,
}

impl StageDetector {
    /// `budget` steps to reach `psi_max` set the slope unit.
    pub fn new(params: StageParams, budget: u64, psi_max: f64) -> Self {
        let unit = psi_max / budget.max(1) as f64;
        Self {
            window: ((params.window * budget as f64).round() as u64).max(2),
            enter: params.enter * unit,
            leave: params.leave * unit,
            samples: VecDeque::new(),
            current: None,
        }
    }

    pub fn current(&self) -> Option<StageChange> {
        self.current
    }

    /// The slope window in steps.
    pub fn window(&self) -> u64 {
        self.window
    }

    /// Records ψ at `step`; returns the stage that begins, if one does. The
    /// first call opens stage 0, stationary, at step 0 (stage A: ψ waits for ζ attempts).
    pub fn observe(&mut self, step: u64, psi: f64) -> Option<StageChange> {
        self.samples.push_back((step, psi));
        let Some(cur) = self.current else {
            let first = StageChange { index: 0, kind: StageKind::Stationary, from: 0, psi: 0.0 };
            self.current = Some(first);
            return Some(first);
        };
        // Keep one sample at or before the window's start, to measure from.
        let start = step.saturating_sub(self.window);
        while self.samples.len() > 2 && self.samples[1].0 <= start {
            self.samples.pop_front();
        }
        let (s0, p0) = self.samples[0];
        if step < self.window || step - s0 < self.window {
            return None;
        }
        let slope = (psi - p0) / (step - s0) as f64;
        let kind = match cur.kind {
            StageKind::Stationary if slope >= self.enter => StageKind::Evolution,
            StageKind::Evolution if slope < self.leave => StageKind::Stationary,
            _ => return None,
        };
        let from = (step - self.window / 2).max(cur.from);
        let psi_from = self.samples.iter().take_while(|s| s.0 <= from).last().map_or(p0, |s| s.1);
        let change = StageChange { index: cur.index + 1, kind, from, psi: psi_from };
        self.current = Some(change);
        Some(change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ψ flat for 3000 steps, rising 1 per 1000 steps until 6000, flat again:
    /// with a budget of 10 000 and ψ_max 10 the unit slope is 1 per 1000.
    #[test]
    fn finds_the_two_bends_of_a_ramp() {
        let params = StageParams { window: 0.04, enter: 0.8, leave: 0.4 }; // 400 steps
        let mut d = StageDetector::new(params, 10_000, 10.0);
        assert_eq!(d.window(), 400);
        let psi = |t: u64| (t.clamp(3000, 6000) - 3000) as f64 / 1000.0;
        let changes: Vec<StageChange> = (0..=10_000).step_by(10).filter_map(|t| d.observe(t, psi(t))).collect();
        let kinds: Vec<(u32, StageKind)> = changes.iter().map(|c| (c.index, c.kind)).collect();
        assert_eq!(kinds, [(0, StageKind::Stationary), (1, StageKind::Evolution), (2, StageKind::Stationary)]);
        // The windowed slope reaches 0.8 of the ramp's 320 steps after 3000
        // (detected at 3320, reported at 3320 − 200 = 3120); it falls below
        // 0.4 at the first sample more than 240 steps after 6000, 6250
        // (reported at 6050). Both within 0.3 windows of the true bends.
        assert_eq!((changes[1].from, changes[2].from), (3120, 6050));
        assert!((changes[1].psi - 0.12).abs() < 1e-9);
    }

    #[test]
    fn a_flat_clock_stays_in_one_stage() {
        let mut d = StageDetector::new(StageParams::default(), 10_000, 10.0);
        let n = (0..10_000).step_by(7).filter_map(|t| d.observe(t, 0.0)).count();
        assert_eq!(n, 1);
    }
}
