//! McSAGG-RIAC's maturational constraints (§3.1): an adaptive clock ψ(t) and
//! the constraints it lifts as it rises. One module per idea:
//!
//! - [`clock`]: ψ(t) from the competence progress over the whole goal space;
//! - [`period`]: time steps between control impulses (eq. 5);
//! - [`tolerance`]: the perception tolerance ε_D (eq. 6);
//! - [`ranges`]: proximo-distal joint ranges r_i (eq. 7);
//! - [`goal_space`]: goals within growing spheres around seeds (eq. 8);
//! - [`window`]: the quadruped's control-space window μ ± s·σ(ψ) (§3.1.5);
//! - [`stages`]: stationary and evolution stages of ψ (Fig. 10b).
//!
//! [`Maturation`] ties them together for a strategy: it feeds the clock with
//! each attempt's competence and tells the learner and the goal selector what
//! the constraints are now. Every constraint is switched on and off on its own
//! in the `[maturation]` section of a config.

pub mod clock;
pub mod goal_space;
pub mod period;
pub mod ranges;
pub mod stages;
pub mod tolerance;
pub mod window;

use serde::{Deserialize, Serialize};

pub use clock::{Clock, ClockParams};
pub use goal_space::{GoalSpaceParams, GoalSpheres, Seed};
pub use period::PeriodParams;
pub use ranges::RangeParams;
pub use stages::{StageChange, StageDetector, StageKind, StageParams};
pub use tolerance::ToleranceParams;
pub use window::WindowParams;

use crate::config::ConfigError;
use crate::learner::MotorConstraints;
use crate::space::Bounds;

/// The `[maturation]` section: the clock, each constraint, stage detection.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaturationConfig {
    pub clock: ClockParams,
    pub period: PeriodParams,
    pub tolerance: ToleranceParams,
    pub ranges: RangeParams,
    pub goal_space: GoalSpaceParams,
    pub window: WindowParams,
    pub stages: StageParams,
}

fn check(ok: bool, field: &str, message: impl FnOnce() -> String) -> Result<(), ConfigError> {
    if ok { Ok(()) } else { Err(ConfigError::new(field, message())) }
}

fn finite_at_least(field: &str, v: f64, min: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v >= min, field, || format!("{v} must be a finite number ≥ {min}"))
}

fn finite_above(field: &str, v: f64, min: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v > min, field, || format!("{v} must be a finite number > {min}"))
}

impl MaturationConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let c = &self.clock;
        finite_above("clock.psi_max", c.psi_max, 0.0)?;
        check(c.window >= 4 && c.window.is_multiple_of(2), "clock.window", || {
            format!("{} must be even and at least 4 (two halves, each with two halves)", c.window)
        })?;
        finite_above("clock.lambda", c.lambda, 0.0)?;
        finite_above("clock.max_evol", c.max_evol, 0.0)?;
        finite_above("clock.max_cp", c.max_cp, 0.0)?;
        let p = &self.period;
        finite_above("period.min", p.min, 0.0)?;
        finite_at_least("period.max", p.max, p.min)?;
        finite_at_least("period.quantum", p.quantum, 0.0)?;
        let t = &self.tolerance;
        finite_at_least("tolerance.min", t.min, 0.0)?;
        finite_at_least("tolerance.max", t.max, t.min)?;
        let r = &self.ranges;
        finite_at_least("ranges.k_last", r.k_last, 0.0)?;
        check(r.k_first.is_finite() && r.k_first >= r.k_last, "ranges.k_first", || {
            format!("{} must be ≥ ranges.k_last = {} (proximo-distal: k_1 ≥ … ≥ k_n)", r.k_first, r.k_last)
        })?;
        finite_at_least("ranges.initial", r.initial, 0.0)?;
        finite_above("ranges.max", r.max, 0.0)?;
        let g = &self.goal_space;
        finite_at_least("goal_space.g_const", g.g_const, 0.0)?;
        finite_at_least("goal_space.initial_radius", g.initial_radius, 0.0)?;
        let w = &self.window;
        if w.enabled {
            check(!w.mu.is_empty() && w.mu.len() == w.scale.len(), "window.mu", || {
                format!("{} seeds for {} scales: one of each per command dimension", w.mu.len(), w.scale.len())
            })?;
            for (i, v) in w.mu.iter().enumerate() {
                check(v.is_finite(), &format!("window.mu[{i}]"), || format!("{v} must be finite"))?;
            }
            for (i, v) in w.scale.iter().enumerate() {
                finite_at_least(&format!("window.scale[{i}]"), *v, 0.0)?;
            }
            finite_at_least("window.sigma_min", w.sigma_min, 0.0)?;
            finite_at_least("window.sigma_max", w.sigma_max, w.sigma_min)?;
        }
        let s = &self.stages;
        check(s.window.is_finite() && s.window > 0.0 && s.window <= 1.0, "stages.window", || {
            format!("{} must be a fraction of the budget in (0, 1]", s.window)
        })?;
        finite_at_least("stages.leave", s.leave, 0.0)?;
        finite_above("stages.enter", s.enter, s.leave)?;
        Ok(())
    }

    /// Whether any constraint acts on the control space (the learner's side).
    pub fn constrains_control(&self) -> bool {
        self.constrains_micro_actions() || self.window.enabled
    }

    /// Whether a constraint only the micro-action arm obeys is on.
    pub fn constrains_micro_actions(&self) -> bool {
        self.period.enabled || self.tolerance.enabled || self.ranges.enabled
    }
}

/// The clock with its constraints, as a strategy holds them.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Maturation {
    config: MaturationConfig,
    clock: Clock,
    spheres: Option<GoalSpheres>,
    stages: StageDetector,
    ranges: Vec<f64>,
    window: Option<Bounds>,
}

impl Maturation {
    /// For a body with `dofs` joints whose rest outcome is `rest` (the first
    /// seed), over a run of `budget` steps.
    pub fn new(config: MaturationConfig, dofs: usize, rest: Vec<f64>, budget: u64) -> Self {
        let spheres = config.goal_space.enabled.then(|| GoalSpheres::new(config.goal_space, rest));
        let mut m = Self {
            clock: Clock::new(config.clock),
            stages: StageDetector::new(config.stages, budget, config.clock.psi_max),
            spheres,
            ranges: vec![0.0; dofs],
            window: None,
            config,
        };
        m.follow();
        m
    }

    pub fn config(&self) -> &MaturationConfig {
        &self.config
    }

    pub fn psi(&self) -> f64 {
        self.clock.psi()
    }

    /// The goal-space constraint, when on.
    pub fn spheres(&self) -> Option<&GoalSpheres> {
        self.spheres.as_ref()
    }

    /// Plants a seed (a new island of exploration) if the goal space is
    /// constrained; returns whether it did.
    pub fn add_seed(&mut self, point: &[f64]) -> bool {
        self.spheres.as_mut().map(|s| s.add_seed(point.to_vec())).is_some()
    }

    /// Feeds one attempt's competence at `step`: updates ψ and the constraints,
    /// and returns the stage that begins, if one does.
    pub fn observe(&mut self, competence: f64, step: u64) -> Option<StageChange> {
        if self.clock.observe(competence) {
            self.follow();
        }
        self.stages.observe(step, self.clock.psi())
    }

    fn follow(&mut self) {
        let psi = self.clock.psi();
        if let Some(s) = &mut self.spheres {
            s.set_psi(psi);
        }
        self.config.ranges.ranges(psi, &mut self.ranges);
        let w = &self.config.window;
        self.window = w.enabled.then(|| w.window(psi, self.config.clock.psi_max));
    }

    /// σ(ψ) of the control-space window, when on.
    pub fn sigma(&self) -> Option<f64> {
        let c = &self.config;
        c.window.enabled.then(|| c.window.sigma(self.psi(), c.clock.psi_max))
    }

    /// f⁻¹(ψ) of eq. 5, when the period constraint is on.
    pub fn period(&self) -> Option<f64> {
        let c = &self.config;
        c.period.enabled.then(|| c.period.period(self.psi(), c.clock.psi_max))
    }

    /// ε_D(ψ) of eq. 6, when on.
    pub fn tolerance(&self) -> Option<f64> {
        let c = &self.config;
        c.tolerance.enabled.then(|| c.tolerance.tolerance(self.psi(), c.clock.psi_max))
    }

    /// r_i(ψ) of eq. 7, when on.
    pub fn ranges(&self) -> Option<&[f64]> {
        self.config.ranges.enabled.then_some(self.ranges.as_slice())
    }

    /// R_goal of eq. 8 (the first seed's sphere), when on.
    pub fn radius(&self) -> Option<f64> {
        self.spheres.as_ref().map(GoalSpheres::radius)
    }

    /// What the lower level must respect now.
    pub fn motor_constraints(&self) -> MotorConstraints<'_> {
        let c = &self.config;
        MotorConstraints {
            period: if c.period.enabled { c.period.steps(self.psi(), c.clock.psi_max) } else { 1 },
            tolerance: self.tolerance(),
            ranges: self.ranges(),
            window: self.window.as_ref(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_fields_are_named() {
        assert!(MaturationConfig::default().validate().is_ok());
        let bad = |f: fn(&mut MaturationConfig)| {
            let mut c = MaturationConfig::default();
            f(&mut c);
            c.validate().unwrap_err().field
        };
        assert_eq!(bad(|c| c.clock.window = 7), "clock.window");
        assert_eq!(bad(|c| c.clock.lambda = 0.0), "clock.lambda");
        assert_eq!(bad(|c| c.clock.psi_max = f64::NAN), "clock.psi_max");
        assert_eq!(bad(|c| c.period.max = 0.5), "period.max");
        assert_eq!(bad(|c| c.tolerance.min = -1.0), "tolerance.min");
        assert_eq!(bad(|c| c.ranges.k_first = 0.01), "ranges.k_first");
        assert_eq!(bad(|c| c.goal_space.g_const = f64::INFINITY), "goal_space.g_const");
        assert_eq!(bad(|c| c.stages.enter = 0.1), "stages.enter");
    }

    #[test]
    fn constraints_follow_the_clock_and_switch_off() {
        let mut m = Maturation::new(MaturationConfig::default(), 3, vec![50.0, 0.0], 15_000);
        assert_eq!((m.psi(), m.period(), m.tolerance(), m.radius()), (0.0, Some(3.0), Some(5.0), Some(10.0)));
        let c = m.motor_constraints();
        assert_eq!((c.period, c.tolerance, c.ranges), (3, Some(5.0), Some(&[0.05; 3][..])));
        // A steadily improving competence moves ψ once the window is full.
        for k in 0..200u32 {
            m.observe(-1.0 + 0.004 * f64::from(k), u64::from(k));
        }
        let psi = m.psi();
        assert!(psi > 0.0);
        assert!((m.tolerance().unwrap() - (5.0 - 0.4 * psi)).abs() < 1e-12);
        assert!((m.radius().unwrap() - (10.0 + 10.0 * psi)).abs() < 1e-12);
        let mut config = MaturationConfig::default();
        config.period.enabled = false;
        config.tolerance.enabled = false;
        config.ranges.enabled = false;
        config.goal_space.enabled = false;
        let m = Maturation::new(config, 3, vec![50.0, 0.0], 15_000);
        let c = m.motor_constraints();
        assert_eq!((c.period, c.tolerance, c.ranges, m.radius()), (1, None, None, None));
    }
}
