//! The quadruped of §3.1.4, simulated with rapier3d: a box trunk with an
//! off-centre head, four legs of a 2-DOF hip (swing, then abduction) and a
//! 1-DOF knee — 12 joints, each a position motor (PD) tracking a sinusoid.
//!
//! A motor synergy 𝒴 is 24 numbers: the phases ph_1..12 ∈ [−2π, 2π], then
//! the amplitudes am_1..12 ∈ [0, 1]. Joint j follows
//!
//! ```text
//! q_j(t) = am_j · A_k · sin(2π f t + ph_j)
//! ```
//!
//! where A_k is the amplitude limit of its kind (hip swing, hip abduction,
//! knee) and f the gait frequency. One experimentation builds the world
//! afresh at the rest pose (legs straight down, feet on the ground), runs 𝒴
//! for a fixed simulated duration and returns the trunk's displacement
//! (u, v, θ) in the starting body frame: u forward, v to the left, θ the yaw
//! turned (counter-clockwise seen from above, unwrapped, so it can pass ±π).
//!
//! World axes: x forward at rest, y up, z to the right; so v = −Δz.
//! Every experimentation starts from a fresh world, so the outcome depends on
//! 𝒴 alone; with rapier's `enhanced-determinism` it is the same bit for bit
//! across runs and machines.

use std::f64::consts::{PI, TAU};

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, non_negative, positive};
use crate::space::Bounds;

/// Joints per leg: hip swing (about the lateral axis), hip abduction (about
/// the forward axis), knee (about the lateral axis).
pub const JOINTS_PER_LEG: usize = 3;
/// Legs in the order front-left, front-right, hind-left, hind-right.
pub const LEGS: usize = 4;
pub const JOINTS: usize = LEGS * JOINTS_PER_LEG;
/// Dimensions of a synergy: a phase and an amplitude per joint.
pub const SYNERGY_DIMS: usize = 2 * JOINTS;

/// A leg segment: a capsule `length` long between its joints.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub length: f64,
    pub radius: f64,
}

/// The body, its motors and the experimentation protocol. Lengths in metres,
/// masses from densities in kg/m³; `assets/bodies/quadruped.toml` gives the
/// defaults with the reason for each (a test checks that it matches).
///
/// The links are one rapier multibody (reduced coordinates): with impulse
/// joints the light legs could not hold the trunk (it sagged to the ground
/// within a second whatever the gains), a known weakness of iterative
/// solvers with chains of unequal masses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadrupedConfig {
    /// Trunk half extents: forward, up, lateral.
    pub trunk: [f64; 3],
    pub trunk_density: f64,
    /// Head half extents.
    pub head: [f64; 3],
    /// Head centre relative to the trunk centre (forward, up, right); a
    /// non-zero lateral part is what makes the robot drift sideways.
    pub head_offset: [f64; 3],
    pub head_density: f64,
    pub thigh: Segment,
    pub shin: Segment,
    pub leg_density: f64,
    /// A_k: amplitude limit (rad) of hip swing, hip abduction, knee.
    pub amplitude: [f64; 3],
    /// Gait frequency f (Hz), the same for every joint.
    pub frequency: f64,
    /// Simulated time of one experimentation (s).
    pub duration: f64,
    /// Physics time step (s).
    pub timestep: f64,
    /// PD gains of the joint motors (rapier's acceleration-based model: they
    /// scale with the links' masses) and their torque limit.
    pub stiffness: f64,
    pub damping: f64,
    pub max_torque: f64,
    /// Coulomb friction of the feet and the ground (combined by average).
    pub friction: f64,
    /// Outcome units per metre: (u, v) are reported in these units.
    pub units_per_metre: f64,
    /// The goal space S' over (u, v, θ): the chapter's, far larger than reachable.
    pub goal_space: Bounds,
}

impl Default for QuadrupedConfig {
    fn default() -> Self {
        Self {
            trunk: [0.25, 0.05, 0.12],
            trunk_density: 200.0,
            head: [0.06, 0.05, 0.05],
            head_offset: [0.3, 0.04, -0.04],
            head_density: 200.0,
            thigh: Segment { length: 0.14, radius: 0.025 },
            shin: Segment { length: 0.14, radius: 0.02 },
            leg_density: 2000.0,
            amplitude: [0.6, 0.3, 0.6],
            frequency: 1.0,
            duration: 2.0,
            timestep: 1.0 / 30.0,
            stiffness: 2000.0,
            damping: 100.0,
            max_torque: 1000.0,
            friction: 1.0,
            units_per_metre: 10.0,
            goal_space: Bounds::new(vec![[-45.0, 45.0], [-45.0, 45.0], [-TAU, TAU]]),
        }
    }
}

impl QuadrupedConfig {
    /// The synergy space S = [−2π, 2π]^12 × [0, 1]^12.
    pub fn synergy_space() -> Bounds {
        let mut b = vec![[-TAU, TAU]; JOINTS];
        b.extend(std::iter::repeat_n([0.0, 1.0], JOINTS));
        Bounds::new(b)
    }

    /// Physics steps in one experimentation.
    pub fn steps(&self) -> usize {
        (self.duration / self.timestep).round() as usize
    }

    /// Checks every field; the error names the first bad one, below `quadruped`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (i, v) in self.trunk.iter().enumerate() {
            positive(&format!("trunk[{i}]"), *v)?;
        }
        for (i, v) in self.head.iter().enumerate() {
            positive(&format!("head[{i}]"), *v)?;
        }
        for (i, v) in self.head_offset.iter().enumerate() {
            if !v.is_finite() {
                return Err(ConfigError::new(format!("head_offset[{i}]"), format!("{v} must be finite")));
            }
        }
        for (name, v) in [
            ("trunk_density", self.trunk_density),
            ("head_density", self.head_density),
            ("leg_density", self.leg_density),
            ("thigh.length", self.thigh.length),
            ("thigh.radius", self.thigh.radius),
            ("shin.length", self.shin.length),
            ("shin.radius", self.shin.radius),
            ("frequency", self.frequency),
            ("duration", self.duration),
            ("timestep", self.timestep),
            ("stiffness", self.stiffness),
            ("max_torque", self.max_torque),
            ("units_per_metre", self.units_per_metre),
        ] {
            positive(name, v)?;
        }
        for (i, v) in self.amplitude.iter().enumerate() {
            if !(v.is_finite() && (0.0..=PI).contains(v)) {
                return Err(ConfigError::new(format!("amplitude[{i}]"), format!("{v} must be in [0, π]")));
            }
        }
        non_negative("damping", self.damping, "")?;
        non_negative("friction", self.friction, "")?;
        // A body too large or a run too long would stall a run for minutes per
        // experimentation: refuse it rather than hang.
        let size = self.trunk.iter().chain(&self.head).chain([&self.thigh.length, &self.shin.length]).fold(0.0f64, |a, b| a.max(*b));
        if size > 10.0 {
            return Err(ConfigError::new("trunk", format!("a part of {size} m: the body must fit in 10 m")));
        }
        if self.goal_space.dims() != 3 || self.goal_space.intervals().iter().any(|[lo, hi]| !(lo.is_finite() && hi.is_finite() && lo < hi)) {
            return Err(ConfigError::new("goal_space", "three finite intervals [lo, hi] with lo < hi, over (u, v, θ)"));
        }
        if self.steps() > 100_000 || self.steps() == 0 {
            return Err(ConfigError::new("duration", format!("{} physics steps per experimentation: between 1 and 100 000", self.steps())));
        }
        Ok(())
    }

    /// The target angle of joint `j` at time `t` under `synergy` (module doc).
    pub fn target(&self, synergy: &[f64], j: usize, t: f64) -> f64 {
        let (phase, amplitude) = (synergy[j], synergy[JOINTS + j]);
        amplitude * self.amplitude[j % JOINTS_PER_LEG] * (TAU * self.frequency * t + phase).sin()
    }
}

/// The displacement of one experimentation, in the starting body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Displacement {
    /// Forward, in outcome units.
    pub u: f64,
    /// To the left, in outcome units.
    pub v: f64,
    /// Yaw turned, counter-clockwise seen from above (rad).
    pub theta: f64,
}

impl Displacement {
    pub fn to_array(self) -> [f64; 3] {
        [self.u, self.v, self.theta]
    }
}

/// What a part looks like, for drawing: a box of these half extents (capsules
/// are drawn as their bounding boxes).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Part {
    pub name: String,
    pub half_extents: [f32; 3],
}

/// The pose of every part at one instant: (translation, rotation as x, y, z, w).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frame {
    pub time: f64,
    pub poses: Vec<([f32; 3], [f32; 4])>,
}

/// An experimentation watched: the parts, and their poses over time.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Gait {
    pub parts: Vec<Part>,
    pub frames: Vec<Frame>,
}

/// Its config is all its state: each experimentation builds its own world.
#[derive(Serialize, Deserialize)]
pub struct Quadruped {
    config: QuadrupedConfig,
}

/// The world of one experimentation, with handles to what the controller drives.
struct World {
    physics: PhysicsWorld,
    trunk: RigidBodyHandle,
    /// Every part in [`Quadruped::parts`] order (trunk first).
    parts: Vec<RigidBodyHandle>,
    /// In synergy order: per leg, hip swing, hip abduction, knee.
    joints: Vec<MultibodyJointHandle>,
    head_offset: Vector,
}

impl Quadruped {
    pub fn new(config: QuadrupedConfig) -> Self {
        Self { config }
    }

    pub fn config(&self) -> &QuadrupedConfig {
        &self.config
    }

    /// The outcome at rest (no motion): the origin of the goal space.
    pub fn rest_outcome() -> [f64; 3] {
        [0.0, 0.0, 0.0]
    }

    /// Runs `synergy` (24 values, clamped into S) from the rest pose.
    pub fn experiment(&self, synergy: &[f64]) -> Displacement {
        self.simulate(synergy, None)
    }

    /// Like [`experiment`](Self::experiment), also recording the parts' poses
    /// every `every` physics steps (and at the end).
    pub fn watch(&self, synergy: &[f64], every: usize) -> (Displacement, Gait) {
        let mut gait = Gait { parts: self.parts(), frames: Vec::new() };
        let d = self.simulate(synergy, Some((every.max(1), &mut gait.frames)));
        (d, gait)
    }

    /// The parts in the order of [`Frame::poses`].
    pub fn parts(&self) -> Vec<Part> {
        let c = &self.config;
        let f = |v: [f64; 3]| v.map(|x| x as f32);
        let mut parts = vec![Part { name: "trunk".into(), half_extents: f(c.trunk) }];
        parts.push(Part { name: "head".into(), half_extents: f(c.head) });
        for leg in ["front_left", "front_right", "hind_left", "hind_right"] {
            parts.push(Part { name: format!("{leg}/hip"), half_extents: [c.thigh.radius as f32; 3] });
            for (name, s) in [("thigh", c.thigh), ("shin", c.shin)] {
                let r = s.radius as f32;
                parts.push(Part { name: format!("{leg}/{name}"), half_extents: [r, (s.length / 2.0) as f32 + r, r] });
            }
        }
        parts
    }

    fn simulate(&self, synergy: &[f64], mut watch: Option<(usize, &mut Vec<Frame>)>) -> Displacement {
        assert_eq!(synergy.len(), SYNERGY_DIMS, "a synergy has {SYNERGY_DIMS} values");
        let mut y = synergy.to_vec();
        QuadrupedConfig::synergy_space().clamp(&mut y);
        let c = &self.config;
        let mut w = self.build();
        let (kp, kd) = (c.stiffness as Real, c.damping as Real);
        let mut yaw = 0.0f64;
        let mut last = heading(w.physics.bodies[w.trunk].rotation());
        let steps = c.steps();
        for step in 0..steps {
            let t = step as f64 * c.timestep;
            for (j, &h) in w.joints.iter().enumerate() {
                let target = c.target(&y, j, t) as Real;
                let (body, link) = w.physics.multibody_joints.get_mut(h).expect("joint of this world");
                let joint = &mut body.link_mut(link).expect("link of this world").joint;
                joint.data.set_motor_position(JointAxis::AngX, target, kp, kd);
            }
            if let Some((every, frames)) = watch.as_mut()
                && step % *every == 0
            {
                frames.push(snapshot(&w, t));
            }
            w.physics.step();
            let now = heading(w.physics.bodies[w.trunk].rotation());
            yaw += wrap(now - last);
            last = now;
        }
        if let Some((_, frames)) = watch {
            frames.push(snapshot(&w, steps as f64 * c.timestep));
        }
        let p = w.physics.bodies[w.trunk].translation();
        let s = c.units_per_metre;
        Displacement { u: p.x as f64 * s, v: -(p.z as f64) * s, theta: yaw }
    }

    /// The world at the rest pose: legs straight down, feet just on the ground.
    fn build(&self) -> World {
        let c = &self.config;
        let v = |x: f64, y: f64, z: f64| Vector::new(x as Real, y as Real, z as Real);
        let mut physics = PhysicsWorld::default();
        physics.integration_parameters.dt = c.timestep as Real;
        let robot = InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let ground = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        physics.insert(
            RigidBodyBuilder::fixed().translation(v(0.0, -0.5, 0.0)),
            ColliderBuilder::cuboid(200.0, 0.5, 200.0).friction(c.friction as Real).collision_groups(ground),
        );
        let [hx, hy, hz] = c.trunk;
        let height = hy + c.thigh.length + c.shin.length + c.shin.radius;
        let trunk = physics.insert_body(RigidBodyBuilder::dynamic().translation(v(0.0, height, 0.0)).can_sleep(false));
        let collider = |b: ColliderBuilder, density: f64| b.density(density as Real).friction(c.friction as Real).collision_groups(robot);
        physics.insert_collider(collider(ColliderBuilder::cuboid(hx as Real, hy as Real, hz as Real), c.trunk_density), Some(trunk));
        let [ox, oy, oz] = c.head_offset;
        let head = ColliderBuilder::cuboid(c.head[0] as Real, c.head[1] as Real, c.head[2] as Real).translation(v(ox, oy, oz));
        physics.insert_collider(collider(head, c.head_density), Some(trunk));
        let mut parts = vec![trunk, trunk];
        let mut joints = Vec::with_capacity(JOINTS);
        let motor = |axis: Vector, anchor1: Vector, anchor2: Vector, limit: f64| {
            RevoluteJointBuilder::new(axis)
                .local_anchor1(anchor1)
                .local_anchor2(anchor2)
                .motor_position(0.0, c.stiffness as Real, c.damping as Real)
                .motor_max_force(c.max_torque as Real)
                .limits([-(limit as Real) - 0.2, limit as Real + 0.2])
                .contacts_enabled(false)
        };
        for (fx, sz) in [(1.0, -1.0), (1.0, 1.0), (-1.0, -1.0), (-1.0, 1.0)] {
            // Hip pivot beside the trunk's corner (left legs at −z): a stance wider than the trunk.
            let hip_local = v(fx * (hx - c.thigh.radius), -hy, sz * (hz + c.thigh.radius));
            let hip_at = v(0.0, height, 0.0) + hip_local;
            let hip = physics.insert_body(RigidBodyBuilder::dynamic().translation(hip_at).can_sleep(false));
            // The hip link is a small mass between its two joints, touching nothing.
            let link = collider(ColliderBuilder::ball(c.thigh.radius as Real), c.leg_density).collision_groups(InteractionGroups::none());
            physics.insert_collider(link, Some(hip));
            let thigh_at = hip_at - v(0.0, c.thigh.length / 2.0, 0.0);
            let thigh = physics.insert_body(RigidBodyBuilder::dynamic().translation(thigh_at).can_sleep(false));
            physics.insert_collider(collider(ColliderBuilder::capsule_y((c.thigh.length / 2.0) as Real, c.thigh.radius as Real), c.leg_density), Some(thigh));
            let shin_at = thigh_at - v(0.0, (c.thigh.length + c.shin.length) / 2.0, 0.0);
            let shin = physics.insert_body(RigidBodyBuilder::dynamic().translation(shin_at).can_sleep(false));
            physics.insert_collider(collider(ColliderBuilder::capsule_y((c.shin.length / 2.0) as Real, c.shin.radius as Real), c.leg_density), Some(shin));
            let up = v(0.0, c.thigh.length / 2.0, 0.0);
            let [a_swing, a_abd, a_knee] = c.amplitude;
            let knee = motor(Vector::Z, -up, v(0.0, c.shin.length / 2.0, 0.0), a_knee);
            let mut joint =
                |a: RigidBodyHandle, b: RigidBodyHandle, j: RevoluteJointBuilder| physics.insert_multibody_joint(a, b, j).expect("a tree of links: no cycle");
            joints.push(joint(trunk, hip, motor(Vector::Z, hip_local, Vector::ZERO, a_swing)));
            joints.push(joint(hip, thigh, motor(Vector::X, Vector::ZERO, up, a_abd)));
            joints.push(joint(thigh, shin, knee));
            parts.extend([hip, thigh, shin]);
        }
        World { physics, trunk, parts, joints, head_offset: v(ox, oy, oz) }
    }
}

/// The yaw of a rotation: the angle of its forward axis seen from above,
/// counter-clockwise (towards −z) positive.
fn heading(r: &Rotation) -> f64 {
    let f = *r * Vector::X;
    (-(f.z as f64)).atan2(f.x as f64)
}

/// An angle difference brought into (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w == -PI { PI } else { w }
}

fn snapshot(w: &World, time: f64) -> Frame {
    let poses = w
        .parts
        .iter()
        .enumerate()
        .map(|(i, &h)| {
            let b = &w.physics.bodies[h];
            let r = *b.rotation();
            // The head is a collider of the trunk: place it at its offset, turned with the trunk.
            let t = if i == 1 { b.position().transform_point(w.head_offset) } else { b.translation() };
            ([t.x, t.y, t.z], [r.x, r.y, r.z, r.w])
        })
        .collect();
    Frame { time, poses }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// A trot: diagonal legs in phase, the other pair half a cycle later,
    /// each knee a quarter cycle behind its hip.
    pub(crate) fn trot(knee_lag: f64, knee_amplitude: f64) -> Vec<f64> {
        let mut y = vec![0.0; SYNERGY_DIMS];
        for leg in 0..LEGS {
            let base = if leg == 0 || leg == 3 { 0.0 } else { PI };
            y[leg * 3] = base;
            y[leg * 3 + 2] = base + knee_lag;
            y[JOINTS + leg * 3] = 1.0;
            y[JOINTS + leg * 3 + 2] = knee_amplitude;
        }
        y
    }

    #[test]
    fn synergy_to_joint_target() {
        let c = QuadrupedConfig::default();
        let mut y = vec![0.0; SYNERGY_DIMS];
        // Joint 4 is the front-right hip abduction (kind 1, A = 0.3 rad).
        y[4] = FRAC_PI_2;
        y[JOINTS + 4] = 0.5;
        // q = 0.5 · 0.3 · sin(2π · 1 Hz · t + π/2) = 0.15 cos(2πt).
        assert!((c.target(&y, 4, 0.0) - 0.15).abs() < 1e-12);
        assert!((c.target(&y, 4, 0.25) - 0.0).abs() < 1e-12);
        assert!((c.target(&y, 4, 0.5) + 0.15).abs() < 1e-12);
        // Joint 5 is a knee (A = 0.6): amplitude 1, phase 0: 0.6 sin(2πt).
        y[JOINTS + 5] = 1.0;
        assert!((c.target(&y, 5, 0.25) - 0.6).abs() < 1e-12);
        // A joint of amplitude 0 stays at its rest angle.
        assert_eq!(c.target(&y, 0, 0.3), 0.0);
    }

    #[test]
    fn standing_still_goes_nowhere() {
        let d = Quadruped::new(QuadrupedConfig::default()).experiment(&[0.0; SYNERGY_DIMS]);
        assert!(d.u.abs() < 0.01 && d.v.abs() < 0.01 && d.theta.abs() < 0.01, "{d:?}");
    }

    #[test]
    fn a_trot_walks_forward_in_the_body_frame() {
        let d = Quadruped::new(QuadrupedConfig::default()).experiment(&trot(FRAC_PI_2, 0.5));
        assert!(d.u > 2.0, "{d:?}");
        assert!(d.v.abs() < 0.2 * d.u && d.theta.abs() < 0.2, "{d:?}");
    }

    #[test]
    fn the_same_synergy_gives_the_same_outcome_bit_for_bit() {
        let q = Quadruped::new(QuadrupedConfig::default());
        let y: Vec<f64> = (0..SYNERGY_DIMS).map(|i| if i < JOINTS { (i as f64 * 1.7).sin() * 6.0 } else { 0.3 + 0.05 * i as f64 % 0.7 }).collect();
        let a = q.experiment(&y);
        let (b, gait) = q.watch(&y, 10);
        let c = Quadruped::new(QuadrupedConfig::default()).experiment(&y);
        assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        assert_eq!(a.to_array().map(f64::to_bits), c.to_array().map(f64::to_bits));
        assert_eq!(gait.parts.len(), 2 + 3 * LEGS);
        assert_eq!(gait.frames.len(), QuadrupedConfig::default().steps() / 10 + 1);
        assert!(gait.frames.iter().all(|f| f.poses.len() == gait.parts.len()));
    }

    #[test]
    fn yaw_unwraps_past_a_half_turn() {
        assert!((wrap(3.0 * PI / 2.0) + FRAC_PI_2).abs() < 1e-12);
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(-0.1) + 0.1).abs() < 1e-12);
    }

    #[test]
    fn bad_bodies_are_refused() {
        let mut c = QuadrupedConfig::default();
        c.trunk[0] = 50.0;
        assert_eq!(c.validate().unwrap_err().field, "trunk");
        let c = QuadrupedConfig { timestep: f64::NAN, ..QuadrupedConfig::default() };
        assert_eq!(c.validate().unwrap_err().field, "timestep");
        let c = QuadrupedConfig { duration: 1e6, ..QuadrupedConfig::default() };
        assert_eq!(c.validate().unwrap_err().field, "duration");
        assert!(QuadrupedConfig::default().validate().is_ok());
    }
}

#[cfg(test)]
mod asset {
    use super::*;

    /// The body file in `assets/` is this type's defaults, written out with
    /// reasons: keep them equal.
    #[test]
    fn the_body_file_is_the_default() {
        let text = include_str!("../../../assets/bodies/quadruped.toml");
        let parsed: QuadrupedConfig = toml::from_str(text).unwrap();
        assert_eq!(parsed, QuadrupedConfig::default());
    }
}
