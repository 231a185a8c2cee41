//! Evaluation of the learned inverse model (Figs. 7, 11): a fixed set of test
//! goals, independent of exploration, reached with the learned model only (no
//! learning, no exploration), half of them from the rest position.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::Rng;

/// One point of the test-error curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluationPoint {
    /// The step (micro-action or experimentation) at which the model was frozen.
    pub step: u64,
    /// Mean distance between test goal and reached outcome.
    pub mean: f64,
    pub median: f64,
}

/// One evaluation: where each test goal's reaching ended, and the curve's
/// point it makes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub step: u64,
    pub mean: f64,
    pub median: f64,
    /// The outcome reached for each test goal, in the test goals' order.
    pub reached: Vec<Vec<f64>>,
    /// The distance from each test goal to its outcome.
    pub errors: Vec<f64>,
}

impl Evaluation {
    /// The evaluation at `step` that reached `reached[i]` for `goals[i]`.
    pub fn new<G: AsRef<[f64]>, R: AsRef<[f64]>>(step: u64, goals: &[G], reached: &[R]) -> Self {
        debug_assert_eq!(goals.len(), reached.len());
        let errors: Vec<f64> = goals.iter().zip(reached).map(|(g, r)| crate::space::distance(g.as_ref(), r.as_ref())).collect();
        let EvaluationPoint { mean, median, .. } = summarize(step, &errors);
        Self { step, mean, median, reached: reached.iter().map(|r| r.as_ref().to_vec()).collect(), errors }
    }

    /// Its point of the test-error curve.
    pub fn point(&self) -> EvaluationPoint {
        EvaluationPoint { step: self.step, mean: self.mean, median: self.median }
    }
}

/// When and on what to evaluate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationConfig {
    /// Evaluate every this many steps (and at step 0 and at the end); 0 = only at the end.
    pub every: u64,
    /// The test-goal file, relative to `assets/test-goals/` (the engine receives the points).
    pub test_goals: String,
    /// Micro-actions allowed per (sub-)goal when reaching a test goal. Kept
    /// apart from the learning timeout so that changing how long the learner
    /// persists does not change the yardstick it is measured with.
    pub timeout: u32,
    /// The arm: each neighbour search of an evaluation gathers this many
    /// times `reaching.neighbours` samples, and the planning steps after it
    /// take their neighbours from those while they hold the nearest within
    /// `approximation` (see [`crate::jacobian::LocalJacobian::reusing`]);
    /// 0 or 1: a search every step. The memory does not change during an
    /// evaluation, and consecutive postures share most of their
    /// neighbours, so most steps need no search.
    pub candidates: u32,
    /// The arm: ε of the neighbours those steps take from the candidates.
    /// They are taken while each is at most 1 + ε times as far as the
    /// sample of its rank can be (see
    /// [`crate::jacobian::LocalJacobian::approximate`]); 0: while they
    /// provably are the nearest. 0.5 makes about 3 times fewer searches
    /// for the same error (docs/results/performance.md#evaluations).
    pub approximation: f64,
}

impl Default for EvaluationConfig {
    fn default() -> Self {
        Self { every: 10_000, test_goals: "arm-half-disc-100.csv".into(), timeout: 100, candidates: 3, approximation: 0.5 }
    }
}

/// When evaluations fall due: at step 0, every `every` steps (0: never in
/// between) and at the last step of the budget — each step at most once.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Schedule {
    every: u64,
    budget: u64,
    last: Option<u64>,
}

impl Schedule {
    pub fn new(every: u64, budget: u64) -> Self {
        Self { every, budget, last: None }
    }

    /// Moves the budget's last step, and the evaluation due at it, `steps`
    /// later.
    pub fn extend(&mut self, steps: u64) {
        self.budget += steps;
    }

    /// Whether an evaluation is due at `step` and not yet done; marks it done.
    pub fn take(&mut self, step: u64) -> bool {
        let due = step == 0 || (self.every > 0 && step.is_multiple_of(self.every)) || step == self.budget;
        let fresh = self.last != Some(step);
        if due && fresh {
            self.last = Some(step);
        }
        due && fresh
    }
}

/// Mean and median of reaching errors.
pub fn summarize(step: u64, errors: &[f64]) -> EvaluationPoint {
    let n = errors.len();
    if n == 0 {
        return EvaluationPoint { step, mean: f64::NAN, median: f64::NAN };
    }
    let mean = errors.iter().sum::<f64>() / n as f64;
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = if n % 2 == 1 { sorted[n / 2] } else { 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]) };
    EvaluationPoint { step, mean, median }
}

/// `n` points uniform (by area) in the half disc x ≥ 0 of radius `r`: the
/// arm's reachable area. Used once to make `assets/test-goals/arm-half-disc-100.csv`.
pub fn half_disc_goals(n: usize, r: f64, rng: &mut Rng) -> Vec<[f64; 2]> {
    (0..n)
        .map(|_| {
            let rho = r * rng.random::<f64>().sqrt();
            let phi = rng.random_range(-std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2);
            [rho * phi.cos(), rho * phi.sin()]
        })
        .collect()
}

/// `n` points uniform in the box `bounds`. Used once to make
/// `assets/test-goals/quadruped-100.csv` (`babble test-goals --box …`).
pub fn box_goals(n: usize, bounds: &crate::space::Bounds, rng: &mut Rng) -> Vec<Vec<f64>> {
    (0..n).map(|_| bounds.sample(rng)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn schedule_at_zero_multiples_and_the_end_once() {
        let mut s = Schedule::new(500, 1200);
        let due: Vec<u64> = (0..=1200).chain([1200]).filter(|&t| s.take(t)).collect();
        assert_eq!(due, vec![0, 500, 1000, 1200]);
        let mut only_ends = Schedule::new(0, 10);
        assert_eq!((0..=10).filter(|&t| only_ends.take(t)).collect::<Vec<_>>(), vec![0, 10]);
    }

    #[test]
    fn an_evaluation_keeps_each_goal_s_outcome_and_error() {
        let e = Evaluation::new(9, &[[0.0, 0.0], [3.0, 0.0], [1.0, 1.0]], &[[3.0, 4.0], [3.0, 0.0], [1.0, 3.0]]);
        assert_eq!(e.errors, [5.0, 0.0, 2.0]);
        assert_eq!(e.reached, [vec![3.0, 4.0], vec![3.0, 0.0], vec![1.0, 3.0]]);
        assert_eq!(e.point(), EvaluationPoint { step: 9, mean: 7.0 / 3.0, median: 2.0 });
    }

    #[test]
    fn mean_and_median() {
        let p = summarize(7, &[4.0, 1.0, 2.0, 10.0]);
        assert_eq!((p.step, p.mean, p.median), (7, 4.25, 3.0));
        assert_eq!(summarize(0, &[3.0, 1.0, 2.0]).median, 2.0);
    }

    #[test]
    fn half_disc_points_are_inside_and_spread() {
        let g = half_disc_goals(2000, 50.0, &mut Rng::seed_from_u64(1));
        assert!(g.iter().all(|[x, y]| *x >= 0.0 && x * x + y * y <= 2500.0));
        // Uniform by area: the inner half-radius disc holds a quarter of the points.
        let inner = g.iter().filter(|[x, y]| x * x + y * y < 625.0).count() as f64 / 2000.0;
        assert!((inner - 0.25).abs() < 0.04, "{inner}");
    }
}
