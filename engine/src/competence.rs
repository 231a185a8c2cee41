//! Competence of one reaching attempt (§2.2.4, §2.3.1, eq. 4).

use serde::{Deserialize, Serialize};

use crate::space::distance;

/// The two constants of the competence measure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompetenceParams {
    /// ε_C < 0: a similarity above it counts as "goal reached" and gives γ = 0.
    /// Default −0.05: ending within 5 % of the starting distance is a success.
    pub epsilon: f64,
    /// min_C < 0: the floor of C, also used when the start already was the goal
    /// but the attempt left it (D(start, goal) = 0, D(goal, reached) ≠ 0).
    /// Default −1: ending as far from the goal as one started.
    pub min: f64,
}

impl Default for CompetenceParams {
    fn default() -> Self {
        Self { epsilon: -0.05, min: -1.0 }
    }
}

/// C(x_g, x_f, x_start) = −D(x_g, x_f) / D(x_start, x_g), clipped to [min_C, 0] (eq. 4).
pub fn similarity(goal: &[f64], reached: &[f64], start: &[f64], min_c: f64) -> f64 {
    let miss = distance(goal, reached);
    let span = distance(start, goal);
    if miss == 0.0 {
        0.0
    } else if span == 0.0 {
        min_c
    } else {
        (-miss / span).max(min_c)
    }
}

/// γ: the similarity C when C ≤ ε_C, and 0 (reached) otherwise (§2.2.4).
pub fn competence(goal: &[f64], reached: &[f64], start: &[f64], params: &CompetenceParams) -> f64 {
    let c = similarity(goal, reached, start, params.min);
    if c <= params.epsilon { c } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: CompetenceParams = CompetenceParams { epsilon: -0.05, min: -1.0 };

    #[test]
    fn half_way_is_minus_one_half() {
        // start (0,0), goal (10,0), reached (5,0): C = -5/10.
        assert_eq!(competence(&[10.0, 0.0], &[5.0, 0.0], &[0.0, 0.0], &P), -0.5);
    }

    #[test]
    fn within_tolerance_counts_as_reached() {
        // miss 0.3 over a span of 10: C = -0.03 > ε_C = -0.05, so γ = 0.
        assert_eq!(similarity(&[10.0, 0.0], &[10.0, 0.3], &[0.0, 0.0], -1.0), -0.03);
        assert_eq!(competence(&[10.0, 0.0], &[10.0, 0.3], &[0.0, 0.0], &P), 0.0);
        // exactly at ε_C is still a failure: C ≤ ε_C keeps C.
        assert_eq!(competence(&[10.0, 0.0], &[10.0, 0.5], &[0.0, 0.0], &P), -0.05);
    }

    #[test]
    fn moving_away_is_clipped_to_min() {
        // start (0,0), goal (3,4) (span 5), reached (-3,-4): miss 10, C = -2 → min_C.
        assert_eq!(competence(&[3.0, 4.0], &[-3.0, -4.0], &[0.0, 0.0], &P), -1.0);
        let q = CompetenceParams { epsilon: -0.05, min: -3.0 };
        assert_eq!(competence(&[3.0, 4.0], &[-3.0, -4.0], &[0.0, 0.0], &q), -2.0);
    }

    #[test]
    fn zero_span() {
        // D(start, goal) = 0 and D(goal, reached) ≠ 0: C = min_C.
        assert_eq!(competence(&[1.0, 1.0], &[2.0, 1.0], &[1.0, 1.0], &P), -1.0);
        // D(start, goal) = 0 and the arm stayed: reached.
        assert_eq!(competence(&[1.0, 1.0], &[1.0, 1.0], &[1.0, 1.0], &P), 0.0);
    }
}
