//! Teachers: solvers outside the learner that know the body and produce a
//! demonstration for a point of the goal space. The learner never calls
//! them; the scripted teacher of a run and the server's "demonstrate" do.
//!
//! **The planar arm** ([`arm_posture`]): an exact inverse kinematics, from
//! the hand back to the base. Each segment's absolute direction is chosen
//! (on a grid of 4 001 directions) so that the point the segments before it
//! must reach lies at 0.6 of their length, and, under the wall, so that it
//! uses no more than its share of the x still to cover (the first two
//! segments get a larger share; every segment
//! faces away from the wall, so x only shrinks towards the base); the
//! first two segments then reach their point exactly by the law of
//! cosines. The hand is within 1e-9 of its point, or the teacher says it
//! cannot reach it: points beyond the arm's length or behind the wall,
//! points the joint limits put out of reach, and points beside the wall
//! that no posture reaches: there every segment must be nearly vertical, so
//! the hand's y is nearly a sum of ± segment lengths (a point 1 unit from
//! the wall between two such sums is out of reach of the 15-DOF arm). The
//! choice is greedy, so it also gives up on a few points a full search
//! would reach: of 300 points drawn away from the wall, none for the 15-DOF
//! arm, 5 for the 7-DOF arm, more near the base for arms whose first
//! segments carry most of the length (the golden arm).
//!
//! **The quadruped** ([`SynergyLibrary`]): no closed form maps a
//! displacement to a synergy, so the teacher knows a large library of
//! random synergies (uniform in S, each regenerated from the library's seed
//! and its index) and the outcome each one had, computed once, offline, by
//! the physics itself; it demonstrates the synergy whose outcome is nearest
//! the point, in goal-space units scaled by each axis's range. The library
//! is only as good as its coverage: its synergy lands within the distance
//! [`SynergyLibrary::best`] returns of the point. babble ships one
//! for the default quadruped (`assets/teachers/quadruped.toml`, made by
//! `cargo run --release -p babble-engine --example quadruped_library`).

use std::f64::consts::{FRAC_PI_2, PI};

use rand::SeedableRng as _;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::body::PlanarArm;
use crate::body::quadruped::{Quadruped, QuadrupedConfig};
use crate::space::Bounds;

/// How close a solution reaches its point.
pub const ARM_TOLERANCE: f64 = 1e-9;

/// A posture of `arm` whose hand is within [`ARM_TOLERANCE`] of `target`
/// and which respects the joint limits and the wall, or None.
pub fn arm_posture(arm: &PlanarArm, target: [f64; 2]) -> Option<Vec<f64>> {
    // Last, no shares of x at all (for arms whose first segment is long).
    [1.0, 2.0, 4.0, f64::INFINITY].iter().find_map(|&spare| COMFORT.iter().find_map(|&c| posture_at(arm, target, c, spare)))
}

/// [`arm_posture`] keeping the point still to reach at `comfort` of the
/// remaining segments' length, the two at the base with `spare` times their
/// share of x.
fn posture_at(arm: &PlanarArm, target: [f64; 2], comfort: f64, spare: f64) -> Option<Vec<f64>> {
    let lengths = arm.lengths();
    let n = lengths.len();
    let r = target[0].hypot(target[1]);
    if !r.is_finite() || r > arm.total_length() || (arm.has_wall() && target[0] <= 0.0) {
        return None;
    }
    if n == 1 {
        let theta = vec![target[1].atan2(target[0])];
        return ((arm.hand(&theta)[0] - target[0]).hypot(arm.hand(&theta)[1] - target[1]) < ARM_TOLERANCE).then_some(theta).filter(|t| within(arm, t));
    }
    let half = if arm.has_wall() { FRAC_PI_2 } else { PI };
    let mut phi = vec![0.0; n];
    let mut p = target;
    let mut rest: f64 = lengths.iter().sum();
    // Shares of x: the two segments at the base, solved exactly last, get
    // `spare` times their length's (under the wall two segments reach
    // points far to the side only when they have some x to spare).
    let weight = |i: usize| if i < 2 { spare * lengths[i] } else { lengths[i] };
    let mut rest_weight: f64 = (0..n).map(weight).sum();
    // From the hand back to the base: each segment's direction chosen on a
    // fine grid so that what the segments before it must reach lies at a
    // comfortable share of their length, and (under the wall) keeps its
    // share of the x still to cover; the first two are solved exactly.
    for i in (2..n).rev() {
        let l = lengths[i];
        let before = rest - l;
        let x_share = if spare.is_finite() { p[0] * (rest_weight - weight(i)) / rest_weight } else { 0.0 };
        let mut best: Option<(f64, f64)> = None;
        if i == 2 {
            // The third segment puts what the first two must reach at a
            // stretch of theirs, exactly (two circles' crossing), the
            // stretches tried from full (which points far to the side
            // need) to folded.
            let (l0, l1) = (lengths[0], lengths[1]);
            let stretches = [0.999_999, 0.9999].into_iter().chain((1..GRID).map(|k| 1.0 - k as f64 / GRID as f64));
            let found = stretches.into_iter().find_map(|st| {
                let radius = (l0 - l1).abs() + st * (l0 + l1 - (l0 - l1).abs());
                crossings(p, l, radius).into_iter().flatten().find_map(|q| {
                    let a = (p[1] - q[1]).atan2(p[0] - q[0]);
                    if a.abs() > half || (arm.has_wall() && q[0] <= 0.0) {
                        return None;
                    }
                    phi[i] = a;
                    finish(arm, target, &mut phi, q, half)
                })
            });
            if found.is_some() {
                return found;
            }
        }
        for k in 0..=GRID {
            let a = -half + 2.0 * half * k as f64 / GRID as f64;
            let q = [p[0] - l * a.cos(), p[1] - l * a.sin()];
            let rq = q[0].hypot(q[1]);
            if rq >= before || (arm.has_wall() && q[0] < x_share.min(p[0]) * (1.0 - 1e-9)) {
                continue;
            }
            if i == 2 && two_link(lengths[0], lengths[1], q, half).iter().all(Option::is_none) {
                continue;
            }
            let score = (rq / before - comfort).abs();
            if best.is_none_or(|(s, _)| score < s) {
                best = Some((score, a));
            }
        }
        let (_, a) = best?;
        phi[i] = a;
        p = [p[0] - l * a.cos(), p[1] - l * a.sin()];
        rest = before;
        rest_weight -= weight(i);
    }
    finish(arm, target, &mut phi, p, half)
}

/// Solves the first two segments for `p` (either elbow) and gives the
/// posture if it reaches `target` within the limits.
fn finish(arm: &PlanarArm, target: [f64; 2], phi: &mut [f64], p: [f64; 2], half: f64) -> Option<Vec<f64>> {
    let lengths = arm.lengths();
    two_link(lengths[0], lengths[1], p, half).into_iter().flatten().find_map(|(a, b)| {
        (phi[0], phi[1]) = (a, b);
        let theta: Vec<f64> = (0..phi.len()).map(|i| phi[i] - if i == 0 { 0.0 } else { phi[i - 1] }).collect();
        let hand = arm.hand(&theta);
        ((hand[0] - target[0]).hypot(hand[1] - target[1]) < ARM_TOLERANCE && within(arm, &theta)).then_some(theta)
    })
}

/// Directions on the grid each segment's is chosen from.
const GRID: usize = 4000;
/// The shares of their length at which the segments left should have their
/// point, tried in turn: away from full stretch and from the base first,
/// where the last two segments have room either way; nearer full stretch
/// for points far to the side, which two segments under the wall only
/// reach nearly straight.
const COMFORT: [f64; 7] = [0.6, 0.8, 0.9, 0.95, 0.98, 0.4, 0.995];

fn within(arm: &PlanarArm, theta: &[f64]) -> bool {
    let [lo, hi] = arm.limits();
    theta.iter().all(|t| (lo..=hi).contains(t))
}

/// Where the circle of radius `l` about `p` crosses the circle of radius
/// `radius` about the origin.
fn crossings(p: [f64; 2], l: f64, radius: f64) -> [Option<[f64; 2]>; 2] {
    let d = p[0].hypot(p[1]);
    if d == 0.0 || d > l + radius || d < (l - radius).abs() {
        return [None, None];
    }
    // Along p from the origin by t, then ± h across it.
    let t = (radius * radius - l * l + d * d) / (2.0 * d);
    let h = (radius * radius - t * t).max(0.0).sqrt();
    let (ux, uy) = (p[0] / d, p[1] / d);
    [1.0, -1.0].map(|s| Some([t * ux - s * h * uy, t * uy + s * h * ux]))
}

/// The directions (a, b) of two segments of lengths l1, l2 from the origin
/// whose end is `p`, both within ±`half`, if any: the law of cosines, the
/// elbow on either side.
fn two_link(l1: f64, l2: f64, p: [f64; 2], half: f64) -> [Option<(f64, f64)>; 2] {
    let r = p[0].hypot(p[1]);
    if r > l1 + l2 || r < (l1 - l2).abs() || r == 0.0 {
        return [None, None];
    }
    let alpha = ((l1 * l1 + r * r - l2 * l2) / (2.0 * l1 * r)).clamp(-1.0, 1.0).acos();
    let heading = p[1].atan2(p[0]);
    [1.0, -1.0].map(|side| {
        let a = heading + side * alpha;
        let b = (p[1] - l1 * a.sin()).atan2(p[0] - l1 * a.cos());
        (a.abs() <= half && b.abs() <= half).then_some((a, b))
    })
}

/// The quadruped's teacher: random synergies and the outcome each had.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynergyLibrary {
    /// Synergy i is drawn uniformly in S from a stream seeded by this and i.
    pub seed: u64,
    /// The outcome (u, v, θ) of each synergy, in order.
    pub outcomes: Vec<[f64; 3]>,
    /// The body the outcomes were computed with.
    pub quadruped: QuadrupedConfig,
}

impl SynergyLibrary {
    /// Runs `size` random synergies on `quadruped`, on every core.
    pub fn build(quadruped: &QuadrupedConfig, size: usize, seed: u64) -> Self {
        let body = Quadruped::new(quadruped.clone());
        let outcomes = (0..size).into_par_iter().map(|i| body.experiment(&synergy(seed, i)).to_array()).collect();
        Self { seed, outcomes, quadruped: quadruped.clone() }
    }

    pub fn len(&self) -> usize {
        self.outcomes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.outcomes.is_empty()
    }

    /// Synergy `i` of the library.
    pub fn synergy(&self, i: usize) -> Vec<f64> {
        synergy(self.seed, i)
    }

    /// The index of the synergy whose outcome is nearest `point`, distances
    /// scaled by each axis's range in `space`, with that scaled distance
    /// (0 at the point, 1 a whole range away); None for an empty library.
    pub fn best(&self, point: &[f64], space: &Bounds) -> Option<(usize, f64)> {
        let scaled = |o: &[f64; 3]| o.iter().zip(point).zip(space.intervals()).map(|((a, b), [lo, hi])| ((a - b) / (hi - lo)).powi(2)).sum::<f64>();
        self.outcomes.iter().map(scaled).enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, d2)| (i, d2.sqrt()))
    }
}

/// Synergy `i` of the library of `seed`: uniform in S.
fn synergy(seed: u64, i: usize) -> Vec<f64> {
    let mut rng = crate::Rng::seed_from_u64(seed ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    QuadrupedConfig::synergy_space().sample(&mut rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{ArmConfig, Segments};
    use rand::{Rng as _, SeedableRng};

    /// Points all over the half disc away from the wall are reached to 1e-9
    /// (the test asks 1e-6) with postures inside the limits and the wall.
    #[test]
    fn the_arm_teacher_reaches_its_points_within_the_limits() {
        // (arm, points of 300 solved at least): the greedy choice misses 5
        // of the 7-DOF arm's; the 3-DOF arm's wall and limits put many
        // points out of reach (its first segment, half its length, must
        // face away from the wall, and x only grows from there).
        for (dofs, segments, limits, least) in [
            (15, Segments::Equal, [-std::f64::consts::PI, std::f64::consts::PI], 300),
            (7, Segments::Equal, [-std::f64::consts::PI, std::f64::consts::PI], 290),
            (3, Segments::Lengths(vec![3.0, 2.0, 1.0]), [-2.0, 2.0], 200),
        ] {
            let config = ArmConfig { dofs, segments, joint_limits: limits, ..ArmConfig::default() };
            let arm = PlanarArm::new(&config);
            let reach = arm.total_length();
            let mut rng = crate::Rng::seed_from_u64(dofs as u64);
            let mut solved = 0;
            for _ in 0..300 {
                // Away from the wall: beside it every segment must be nearly
                // vertical, and the hand's y nearly a sum of ± lengths.
                let (r, a) = (reach * (0.05 + 0.949 * rng.random::<f64>().sqrt()), (rng.random::<f64>() - 0.5) * std::f64::consts::PI * 0.8);
                let target = [r * a.cos(), r * a.sin()];
                let Some(theta) = arm_posture(&arm, target) else { continue };
                solved += 1;
                let hand = arm.hand(&theta);
                assert!((hand[0] - target[0]).hypot(hand[1] - target[1]) < 1e-6, "{dofs} DOF: {target:?} → {hand:?}");
                assert!(theta.iter().all(|t| (limits[0]..=limits[1]).contains(t)), "{theta:?}");
                let mut walled = theta.clone();
                arm.pose(&mut walled);
                let moved = walled.iter().zip(&theta).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(moved < 1e-12, "the stops move the posture by {moved}");
            }
            // The greedy choice from the hand back misses a few points an
            // exact search would reach (295 of these 300 for 7 DOF).
            assert!(solved >= least, "{dofs} DOF: {solved}/300 points solved");
        }
    }

    #[test]
    fn points_out_of_reach_have_no_posture() {
        let arm = PlanarArm::new(&ArmConfig { dofs: 5, ..ArmConfig::default() });
        assert_eq!(arm_posture(&arm, [50.1, 0.0]), None);
        assert_eq!(arm_posture(&arm, [-10.0, 0.0]), None);
        assert_eq!(arm_posture(&arm, [f64::NAN, 0.0]), None);
        assert!(arm_posture(&arm, [49.0, 0.0]).is_some());
    }

    /// The quadruped's library: each synergy, regenerated from the seed,
    /// does what the library says it does; the teacher picks the outcome
    /// nearest a point; the library reads back from its TOML as it was.
    #[test]
    fn the_quadruped_teacher_knows_what_its_synergies_do() {
        let config = QuadrupedConfig::default();
        let library = SynergyLibrary::build(&config, 8, 3);
        let body = Quadruped::new(config.clone());
        for i in [0, 5] {
            assert_eq!(body.experiment(&library.synergy(i)).to_array(), library.outcomes[i]);
        }
        assert_ne!(library.synergy(0), library.synergy(1));
        let space = &config.goal_space;
        for (i, o) in library.outcomes.iter().enumerate() {
            let (best, d) = library.best(o, space).unwrap();
            assert!(d == 0.0 && library.outcomes[best] == library.outcomes[i]);
        }
        // A point a tenth of the u range past an outcome, off every other one.
        let mut far = library.outcomes[2];
        far[0] += 9.0;
        let nearest = library
            .outcomes
            .iter()
            .map(|o| ((o[0] - far[0]) / 90.0).hypot((o[1] - far[1]) / 90.0).hypot((o[2] - far[2]) / (4.0 * PI)))
            .fold(f64::INFINITY, f64::min);
        assert!((library.best(&far, space).unwrap().1 - nearest).abs() < 1e-12);
        let text = toml::to_string(&library).unwrap();
        assert_eq!(toml::from_str::<SynergyLibrary>(&text).unwrap(), library);
        assert_eq!(SynergyLibrary { outcomes: Vec::new(), ..library }.best(&far, space), None);
    }
}
