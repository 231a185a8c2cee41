//! The n-DOF planar arm of §2.3–§2.4.
//!
//! The base sits at the origin on a wall (the line x = 0); joint angles θ are
//! relative, θ = 0 everywhere is the straight arm along +x whose hand is at
//! (L, 0). The rest posture is an arc that turns by `rest_curl` from base to
//! hand, its hand on the +x axis (see [`PlanarArm::rest`]). The wall is why
//! the reachable set is the half disc x ≥ 0 of radius L (SPEC §4): every
//! segment's absolute direction is kept in [−π/2, π/2], so no point of the
//! arm can cross x = 0, and the points of the half disc are hands of such
//! postures — all but a strip along the wall, where every segment must be
//! nearly vertical and the hand's y is nearly a sum of ± segment lengths
//! (for the 15-DOF arm of length 50 the strip is about a unit wide; see
//! [`crate::social::teacher`]). Joint limits (relative, default [−π, π])
//! apply first; both are enforced as a mechanical stop would: the commanded
//! angle is clamped.

use std::f64::consts::{FRAC_PI_2, PI};

use serde::{Deserialize, Serialize};

use crate::space::Bounds;

/// Segment lengths, as presets write them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Segments {
    /// All segments of length L / n.
    Equal,
    /// Each segment 1/φ of the previous one (φ the golden ratio), scaled to L.
    Golden,
    /// Explicit lengths (scaled to L): the 3-DOF arm of §3.1.3 is [3, 2, 1].
    Lengths(Vec<f64>),
}

/// The arm as a preset describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmConfig {
    pub dofs: usize,
    /// Total length L of the arm.
    pub length: f64,
    pub segments: Segments,
    /// Relative joint limits `[lo, hi]` in radians, one for all joints.
    pub joint_limits: [f64; 2],
    /// Whether the base is on a wall that no segment can cross (see the module docs).
    pub wall: bool,
    /// The angle in radians, in [0, π], the micro-action arm's rest posture
    /// turns through from base to hand (0: the straight arm). See
    /// [`PlanarArm::rest`]. The episodic arm measures every experimentation
    /// from the straight arm and does not use it.
    pub rest_curl: f64,
    /// The goal space S'.
    pub goal_space: Bounds,
}

impl Default for ArmConfig {
    fn default() -> Self {
        Self {
            dofs: 15,
            length: 50.0,
            segments: Segments::Equal,
            joint_limits: [-PI, PI],
            wall: true,
            rest_curl: PI,
            goal_space: Bounds::new(vec![[0.0, 150.0], [-150.0, 150.0]]),
        }
    }
}

/// The most joints a preset may ask for: beyond it the learner's memory and
/// nearest-neighbour index would grow past what a run is meant to hold.
pub const MAX_DOFS: usize = 64;

/// The simulated arm: geometry and its mechanical stops.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlanarArm {
    lengths: Vec<f64>,
    limits: [f64; 2],
    wall: bool,
    rest: Vec<f64>,
}

impl PlanarArm {
    /// Builds the arm; the config must have been validated.
    pub fn new(config: &ArmConfig) -> Self {
        let n = config.dofs;
        let raw: Vec<f64> = match &config.segments {
            Segments::Equal => vec![1.0; n],
            Segments::Golden => {
                let phi = (1.0 + 5f64.sqrt()) / 2.0;
                (0..n).map(|i| phi.powi(-(i as i32))).collect()
            }
            Segments::Lengths(l) => l.clone(),
        };
        let total: f64 = raw.iter().sum();
        let lengths = raw.iter().map(|l| l * config.length / total).collect();
        let mut arm = Self { lengths, limits: config.joint_limits, wall: config.wall, rest: Vec::new() };
        arm.rest = arm.curled(config.rest_curl);
        arm
    }

    /// The arc that turns by `curl` in equal steps, rotated at the base so
    /// that its hand lies on the +x axis, as far as the limits and the wall
    /// allow.
    fn curled(&self, curl: f64) -> Vec<f64> {
        let n = self.dofs();
        let mut theta = vec![curl / n as f64; n];
        theta[0] = 0.0;
        let [x, y] = self.hand(&theta);
        theta[0] = -y.atan2(x);
        self.pose(&mut theta);
        theta
    }

    pub fn dofs(&self) -> usize {
        self.lengths.len()
    }

    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    pub fn total_length(&self) -> f64 {
        self.lengths.iter().sum()
    }

    /// The relative joint limits [lo, hi], one for all joints.
    pub fn limits(&self) -> [f64; 2] {
        self.limits
    }

    /// Whether the base is on a wall no segment crosses.
    pub fn has_wall(&self) -> bool {
        self.wall
    }

    /// The rest posture θ_rest: an arc turning by `rest_curl` from base to
    /// hand, which lies on the +x axis. A curled rest, not the straight arm:
    /// the straight arm is singular (to first order its hand can only move
    /// sideways), so attempts starting there cannot move the hand inwards,
    /// where every reachable goal lies (docs/results/arm.md, "The rest posture").
    pub fn rest(&self) -> &[f64] {
        &self.rest
    }

    /// The joint-angle box S of the arm.
    pub fn joint_space(&self) -> Bounds {
        Bounds::new(vec![self.limits; self.dofs()])
    }

    /// Forward kinematics: the hand position of posture θ. The body uses it to
    /// produce outcomes; the learner only ever sees its results.
    pub fn hand(&self, theta: &[f64]) -> [f64; 2] {
        let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
        for (l, t) in self.lengths.iter().zip(theta) {
            phi += t;
            x += l * phi.cos();
            y += l * phi.sin();
        }
        [x, y]
    }

    /// The base, every joint and the hand, for drawing the posture.
    pub fn joints(&self, theta: &[f64]) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(self.dofs() + 1);
        let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
        out.push([x, y]);
        for (l, t) in self.lengths.iter().zip(theta) {
            phi += t;
            x += l * phi.cos();
            y += l * phi.sin();
            out.push([x, y]);
        }
        out
    }

    /// Moves the arm from θ by the command Δθ, as far as the joint limits and the
    /// wall allow; θ is updated in place.
    pub fn actuate(&self, theta: &mut [f64], dtheta: &[f64]) {
        for (t, d) in theta.iter_mut().zip(dtheta) {
            *t = (*t + d).clamp(self.limits[0], self.limits[1]);
        }
        self.enforce_wall(theta);
    }

    /// Sets the posture θ (episodic command), clamped as [`Self::actuate`] does.
    pub fn pose(&self, theta: &mut [f64]) {
        for t in theta.iter_mut() {
            *t = t.clamp(self.limits[0], self.limits[1]);
        }
        self.enforce_wall(theta);
    }

    fn enforce_wall(&self, theta: &mut [f64]) {
        if !self.wall {
            return;
        }
        let mut phi = 0.0;
        for t in theta.iter_mut() {
            let clamped = (phi + *t).clamp(-FRAC_PI_2, FRAC_PI_2);
            *t = clamped - phi;
            phi = clamped;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(dofs: usize, segments: Segments) -> PlanarArm {
        PlanarArm::new(&ArmConfig { dofs, segments, ..ArmConfig::default() })
    }

    #[test]
    fn rest_is_an_arc_with_its_hand_on_the_axis() {
        for n in [3, 7, 15, 30] {
            let straight = PlanarArm::new(&ArmConfig { dofs: n, rest_curl: 0.0, ..ArmConfig::default() });
            assert_eq!(straight.rest(), vec![0.0; n]);
            assert!((straight.hand(straight.rest())[0] - 50.0).abs() < 1e-9);
            let a = arm(n, Segments::Equal);
            assert!((a.total_length() - 50.0).abs() < 1e-9);
            // A half circle's chord: L sin(π/2) / (n sin(π/2n)).
            let [x, y] = a.hand(a.rest());
            let chord = 50.0 / (n as f64 * (PI / (2.0 * n as f64)).sin());
            assert!((x - chord).abs() < 1e-9 && y.abs() < 1e-9, "{n}: ({x}, {y}) against {chord}");
            // Clear of the wall: every segment points to x > 0.
            let mut phi = 0.0;
            for t in a.rest() {
                phi += *t;
                assert!(phi.abs() < FRAC_PI_2, "{n}: a segment at {phi}");
            }
        }
        // By hand, 3 joints: directions −60°, 0°, 60°, hand at (50/3)(½ + 1 + ½, 0).
        let rest = arm(3, Segments::Equal).rest().to_vec();
        for (t, want) in rest.iter().zip([-PI / 3.0, PI / 3.0, PI / 3.0]) {
            assert!((t - want).abs() < 1e-12, "{rest:?}");
        }
    }

    #[test]
    fn golden_and_explicit_segments() {
        let g = arm(3, Segments::Golden);
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        let l = g.lengths();
        assert!((l[0] / l[1] - phi).abs() < 1e-12 && (l[1] / l[2] - phi).abs() < 1e-12);
        let e = arm(3, Segments::Lengths(vec![3.0, 2.0, 1.0]));
        assert_eq!(e.lengths(), &[25.0, 50.0 / 3.0, 50.0 / 6.0]);
    }

    #[test]
    fn a_right_angle_at_the_base() {
        let a = arm(2, Segments::Equal);
        // θ1 = π/2: both segments point up: hand at (0, 50).
        let [x, y] = a.hand(&[FRAC_PI_2, 0.0]);
        assert!(x.abs() < 1e-12 && (y - 50.0).abs() < 1e-12);
        // θ = (0, π/2): (25, 25).
        let [x, y] = a.hand(&[0.0, FRAC_PI_2]);
        assert!((x - 25.0).abs() < 1e-12 && (y - 25.0).abs() < 1e-12);
    }

    #[test]
    fn the_wall_keeps_every_joint_at_x_ge_0() {
        let a = arm(7, Segments::Equal);
        let mut theta = vec![0.0; 7];
        // Fold hard: every joint +1 rad would curl the arm behind the wall.
        a.actuate(&mut theta, &[1.0; 7]);
        for [x, _] in a.joints(&theta) {
            assert!(x >= -1e-9, "{theta:?}");
        }
        // The first segment stops at π/2, the rest then keep relative 0.
        assert!((theta[0] - 1.0).abs() < 1e-12);
        assert!((theta[1] - (FRAC_PI_2 - 1.0)).abs() < 1e-12);
        assert!(theta[2..].iter().all(|t| t.abs() < 1e-12));
    }
}
