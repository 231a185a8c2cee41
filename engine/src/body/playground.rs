//! The Playground Experiment's body and play mat (§1.2, after Oudeyer &
//! Kaplan 2006 and Oudeyer, Kaplan & Hafner 2007), as a geometric model: a
//! robot sitting on a mat, able to move its head, bash with a fore leg,
//! crouch and bite, and vocalise; an elephant ear to bite, a toy hanging
//! within reach of a leg, and an "adult" robot that imitates a vocalisation
//! made while looking at it.
//!
//! **Motor vector** M (6 numbers in [−1, 1]), the four primitives used
//! concurrently:
//!
//! | index | primitive | parameter |
//! |---|---|---|
//! | 0, 1 | bash | strength ∈ [0, 1], angle ∈ [−1, 1] (right … left) |
//! | 2 | crouch-bite | amplitude ∈ [0, 1] |
//! | 3, 4 | turn-head | pan ∈ [0, 1] (right … left), tilt ∈ [−1, 1] (down … up) |
//! | 5 | vocalize | pitch ∈ [0, 1] |
//!
//! A primitive is inhibited when its first parameter is negative: the
//! chapter's (−1, −1), widened to a half-space so that a command drawn
//! uniformly switches each primitive off half of the time and a region of
//! the sensorimotor space can be "this primitive off". With turn-head
//! inhibited the head stays at rest, looking straight ahead at nothing;
//! every action starts from that rest posture (the 2007 paper's robot
//! returns to a resting state after each action), so an action's outcome
//! depends on its command alone.
//!
//! **Sensory vector** S (4 numbers in [0, 1]), read after the action:
//! movement detected in front of the nose (0/1), the object visible in the
//! narrow field of view (0 none, 1/3 the ear, 2/3 the toy, 1 the adult: the
//! visual markers' identities), mouth grabbing (0/1), auditory pitch (the
//! adult's answer, 0 when silent; a random value when an action hits an
//! object, the noise of the interaction).
//!
//! The toy's swing is not simulated: the movement sensor only needs to know
//! that the toy was hit and is in front of the nose, which geometry decides.
//! Noise is a hash of the command's bits, so that an action's outcome is a
//! function of the action (runs stay reproducible without a random stream in
//! the body) while two different commands get independent noise.

use std::f64::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::space::Bounds;

/// Dimensions of the motor vector M.
pub const MOTOR_DIMS: usize = 6;
/// Dimensions of the sensory vector S.
pub const SENSOR_DIMS: usize = 4;
/// Names of the motor vector's coordinates.
pub const MOTOR_AXES: [&str; MOTOR_DIMS] = ["bash strength", "bash angle", "bite amplitude", "head pan", "head tilt", "vocal pitch"];
/// The motor axes a 2-D view of SM(t) shows first, head pan × head tilt:
/// they decide what the robot looks at, and so which object it acts on.
pub const VIEW_AXES: [usize; 2] = [3, 4];
/// Names of the sensory vector's coordinates.
pub const SENSOR_AXES: [&str; SENSOR_DIMS] = ["movement", "object seen", "mouth", "pitch"];

/// The objects of the mat, in the order of their visual codes 1/3, 2/3, 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Object {
    Ear,
    Toy,
    Adult,
}

impl Object {
    pub const ALL: [Object; 3] = [Object::Ear, Object::Toy, Object::Adult];

    pub fn as_str(self) -> &'static str {
        match self {
            Object::Ear => "ear",
            Object::Toy => "toy",
            Object::Adult => "adult",
        }
    }

    /// The value of the object-visible sensor when this object is seen.
    pub fn code(self) -> f64 {
        match self {
            Object::Ear => 1.0 / 3.0,
            Object::Toy => 2.0 / 3.0,
            Object::Adult => 1.0,
        }
    }

    /// The object a value of the object-visible sensor stands for (the
    /// nearest code; below 1/6, none).
    pub fn from_code(v: f64) -> Option<Object> {
        match (v * 3.0).round() as i64 {
            1 => Some(Object::Ear),
            2 => Some(Object::Toy),
            3.. => Some(Object::Adult),
            _ => None,
        }
    }
}

/// The motor primitives, in the order of the motor vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Primitive {
    Bash,
    Bite,
    TurnHead,
    Vocalize,
}

impl Primitive {
    pub const ALL: [Primitive; 4] = [Primitive::Bash, Primitive::Bite, Primitive::TurnHead, Primitive::Vocalize];

    pub fn as_str(self) -> &'static str {
        match self {
            Primitive::Bash => "bash",
            Primitive::Bite => "bite",
            Primitive::TurnHead => "turn-head",
            Primitive::Vocalize => "vocalize",
        }
    }

    /// The coordinate of M whose sign switches the primitive on.
    fn switch(self) -> usize {
        match self {
            Primitive::Bash => 0,
            Primitive::Bite => 2,
            Primitive::TurnHead => 3,
            Primitive::Vocalize => 5,
        }
    }

    /// Whether `command` uses this primitive.
    pub fn used_by(self, command: &[f64]) -> bool {
        command[self.switch()] >= 0.0
    }
}

/// Where an object sits, seen from the robot's head at rest: pan (left
/// positive) and tilt (up positive) in radians, and its angular radius;
/// `distance` (a share of the mat's radius) only places it in views from above.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    pub pan: f64,
    pub tilt: f64,
    pub radius: f64,
    pub distance: f64,
}

impl Placement {
    /// Where the object is in a view of the mat from above: the robot at
    /// (0, 0) facing +y, the mat's edge at radius 1.
    pub fn from_above(&self) -> [f64; 2] {
        [-self.pan.sin() * self.distance, self.pan.cos() * self.distance]
    }

    /// Angular distance from a head direction (pan, tilt), in radians.
    fn from(&self, pan: f64, tilt: f64) -> f64 {
        ((self.pan - pan).powi(2) + (self.tilt - tilt).powi(2)).sqrt()
    }
}

/// The mat, the objects and the robot's reach; `assets/bodies/playground.toml`
/// gives the defaults with the reason for each (a test checks that it matches).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaygroundConfig {
    /// The head's pan range (rad) over turn-head's pan parameter [0, 1].
    pub pan: [f64; 2],
    /// The head's tilt range (rad) over turn-head's tilt parameter [−1, 1].
    pub tilt: [f64; 2],
    /// Half-angle of the camera's field of view (rad).
    pub field_of_view: f64,
    /// Half-angle of the cone in front of the nose the infrared movement
    /// sensor and the mouth reach (rad).
    pub nose: f64,
    pub ear: Placement,
    pub toy: Placement,
    pub adult: Placement,
    /// The crouch amplitudes that bring the open mouth down to the ear.
    pub bite_reach: [f64; 2],
    /// The least bash strength whose leg reaches the toy.
    pub bash_reach: f64,
    /// How far (rad) the bash's direction may miss the toy's pan and still hit it.
    pub bash_tolerance: f64,
    /// Standard deviation of the adult's imitation of the pitch.
    pub imitation_noise: f64,
    /// The pitch sensor reads a value uniform in [0, this] when an action
    /// hits an object (the noise of the interaction).
    pub interaction_noise: f64,
}

impl Default for PlaygroundConfig {
    fn default() -> Self {
        Self {
            pan: [-1.6, 1.6],
            tilt: [-0.8, 0.6],
            field_of_view: 0.2,
            nose: 0.12,
            ear: Placement { pan: 0.5, tilt: -0.55, radius: 0.12, distance: 0.35 },
            toy: Placement { pan: -0.7, tilt: 0.1, radius: 0.15, distance: 0.62 },
            adult: Placement { pan: 1.2, tilt: 0.15, radius: 0.15, distance: 0.9 },
            bite_reach: [0.55, 0.85],
            bash_reach: 0.35,
            bash_tolerance: 0.25,
            imitation_noise: 0.02,
            interaction_noise: 0.1,
        }
    }
}

impl PlaygroundConfig {
    /// Checks every field; the error names the first bad one, below `playground`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let finite = |field: &str, v: f64| if v.is_finite() { Ok(()) } else { Err(ConfigError::new(field, format!("{v} must be a finite number"))) };
        let range = |field: &str, [lo, hi]: [f64; 2]| {
            finite(field, lo)?;
            finite(field, hi)?;
            if lo < hi { Ok(()) } else { Err(ConfigError::new(field, format!("[{lo}, {hi}] must have lo < hi"))) }
        };
        range("pan", self.pan)?;
        range("tilt", self.tilt)?;
        range("bite_reach", self.bite_reach)?;
        for (field, v) in [("field_of_view", self.field_of_view), ("nose", self.nose), ("bash_tolerance", self.bash_tolerance)] {
            finite(field, v)?;
            if !(0.0..=std::f64::consts::PI).contains(&v) {
                return Err(ConfigError::new(field, format!("{v} must be an angle in [0, π]")));
            }
        }
        for (field, v) in [("bash_reach", self.bash_reach), ("imitation_noise", self.imitation_noise), ("interaction_noise", self.interaction_noise)] {
            finite(field, v)?;
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::new(field, format!("{v} must be in [0, 1]")));
            }
        }
        for (name, p) in [("ear", &self.ear), ("toy", &self.toy), ("adult", &self.adult)] {
            if !(p.distance.is_finite() && (0.0..=1.0).contains(&p.distance)) {
                return Err(ConfigError::new(format!("{name}.distance"), format!("{} must be in [0, 1] (a share of the mat's radius)", p.distance)));
            }
            for (f, v) in [("pan", p.pan), ("tilt", p.tilt), ("radius", p.radius)] {
                finite(&format!("{name}.{f}"), v)?;
                if v.abs() > 10.0 {
                    return Err(ConfigError::new(format!("{name}.{f}"), format!("{v} must be an angle within ±10 rad")));
                }
            }
        }
        Ok(())
    }

    pub fn placement(&self, o: Object) -> &Placement {
        match o {
            Object::Ear => &self.ear,
            Object::Toy => &self.toy,
            Object::Adult => &self.adult,
        }
    }
}

/// What one action did, for viewers: where the head looked and what each
/// primitive met.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Action {
    /// Head direction (rad).
    pub pan: f64,
    pub tilt: f64,
    pub seen: Option<Object>,
    /// The bash hit the toy.
    pub bashed: bool,
    /// The bite closed on the ear.
    pub bitten: bool,
    /// The adult answered (the pitch it answered with is the sensor's).
    pub answered: bool,
}

/// The playground: a [`PlaygroundConfig`] that maps motor vectors to sensory vectors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Playground {
    config: PlaygroundConfig,
}

impl Playground {
    pub fn new(config: PlaygroundConfig) -> Self {
        Self { config }
    }

    pub fn config(&self) -> &PlaygroundConfig {
        &self.config
    }

    /// The motor space M: [−1, 1]⁶.
    pub fn motor_space() -> Bounds {
        Bounds::symmetric(MOTOR_DIMS, 1.0)
    }

    /// The sensory space S: [0, 1]⁴.
    pub fn sensor_space() -> Bounds {
        Bounds::new(vec![[0.0, 1.0]; SENSOR_DIMS])
    }

    /// The head's direction (pan, tilt) after `command`.
    pub fn head(&self, command: &[f64]) -> (f64, f64) {
        if !Primitive::TurnHead.used_by(command) {
            return (0.0, 0.0);
        }
        let c = &self.config;
        let pan = c.pan[0] + command[3].clamp(0.0, 1.0) * (c.pan[1] - c.pan[0]);
        let tilt = c.tilt[0] + (command[4].clamp(-1.0, 1.0) + 1.0) / 2.0 * (c.tilt[1] - c.tilt[0]);
        (pan, tilt)
    }

    /// Runs `command` from rest: what happened, and the sensory vector in `out`.
    pub fn act(&self, command: &[f64], out: &mut [f64]) -> Action {
        debug_assert_eq!((command.len(), out.len()), (MOTOR_DIMS, SENSOR_DIMS));
        let c = &self.config;
        let (pan, tilt) = self.head(command);
        // The object nearest the centre of the view, if it is in the view.
        let seen = Object::ALL
            .into_iter()
            .map(|o| (o, c.placement(o).from(pan, tilt) - c.placement(o).radius))
            .filter(|&(_, d)| d <= c.field_of_view)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(o, _)| o);
        let in_front = |o: Object| c.placement(o).from(pan, tilt) <= c.placement(o).radius + c.nose;
        let bash_angle = command[1].clamp(-1.0, 1.0) * FRAC_PI_2;
        let bashed = Primitive::Bash.used_by(command) && command[0] >= c.bash_reach && (bash_angle - c.toy.pan).abs() <= c.bash_tolerance;
        let bitten = Primitive::Bite.used_by(command) && (c.bite_reach[0]..=c.bite_reach[1]).contains(&command[2]) && in_front(Object::Ear);
        let answered = Primitive::Vocalize.used_by(command) && seen == Some(Object::Adult);
        let mut noise = Noise::of(command);
        out[0] = if bashed && in_front(Object::Toy) { 1.0 } else { 0.0 };
        out[1] = seen.map_or(0.0, Object::code);
        out[2] = if bitten { 1.0 } else { 0.0 };
        out[3] = if answered {
            (command[5].clamp(0.0, 1.0) + c.imitation_noise * noise.gaussian()).clamp(0.0, 1.0)
        } else if bashed || bitten {
            c.interaction_noise * noise.uniform()
        } else {
            0.0
        };
        Action { pan, tilt, seen, bashed, bitten, answered }
    }
}

/// Reproducible noise drawn from a command's bits (splitmix64).
struct Noise(u64);

impl Noise {
    fn of(command: &[f64]) -> Self {
        Self(command.iter().fold(0x9E37_79B9_7F4A_7C15, |h, v| (h ^ v.to_bits()).wrapping_mul(0xBF58_476D_1CE4_E5B9).rotate_left(31)))
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    fn gaussian(&mut self) -> f64 {
        let (u, v) = (1.0 - self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OFF: f64 = -1.0;

    fn body() -> Playground {
        Playground::new(PlaygroundConfig::default())
    }

    /// The turn-head parameters that look at `o`.
    fn look_at(o: Object) -> (f64, f64) {
        let c = PlaygroundConfig::default();
        let p = c.placement(o);
        ((p.pan - c.pan[0]) / (c.pan[1] - c.pan[0]), (p.tilt - c.tilt[0]) / (c.tilt[1] - c.tilt[0]) * 2.0 - 1.0)
    }

    fn sense(command: [f64; 6]) -> ([f64; 4], Action) {
        let mut out = [0.0; 4];
        let a = body().act(&command, &mut out);
        (out, a)
    }

    #[test]
    fn the_assets_file_holds_the_defaults() {
        let text = include_str!("../../../assets/bodies/playground.toml");
        let parsed: PlaygroundConfig = toml::from_str(text).unwrap();
        assert_eq!(parsed, PlaygroundConfig::default());
        assert!(parsed.validate().is_ok());
    }

    #[test]
    fn with_every_primitive_off_nothing_happens() {
        let (s, a) = sense([OFF; 6]);
        assert_eq!(s, [0.0; 4]);
        assert_eq!((a.pan, a.tilt, a.seen), (0.0, 0.0, None));
    }

    #[test]
    fn the_head_sees_each_object_it_turns_to() {
        for o in Object::ALL {
            let (pan, tilt) = look_at(o);
            let (s, a) = sense([OFF, 0.0, OFF, pan, tilt, OFF]);
            assert_eq!(a.seen, Some(o));
            assert_eq!(s, [0.0, o.code(), 0.0, 0.0]);
            assert_eq!(Object::from_code(s[1]), Some(o));
        }
    }

    /// Bite reaches the ear only when the head looks at it and the crouch is
    /// deep enough, and not too deep.
    #[test]
    fn bite_grabs_the_ear_only_when_looking_at_it_within_reach() {
        let (pan, tilt) = look_at(Object::Ear);
        assert_eq!(sense([OFF, 0.0, 0.7, pan, tilt, OFF]).0[2], 1.0);
        assert_eq!(sense([OFF, 0.0, 0.3, pan, tilt, OFF]).0[2], 0.0, "too shallow");
        assert_eq!(sense([OFF, 0.0, 0.95, pan, tilt, OFF]).0[2], 0.0, "too deep");
        let (pan, tilt) = look_at(Object::Toy);
        assert_eq!(sense([OFF, 0.0, 0.7, pan, tilt, OFF]).0[2], 0.0, "the toy is not biteable");
        assert_eq!(sense([OFF, 0.0, 0.7, OFF, 0.0, OFF]).0[2], 0.0, "head at rest");
    }

    /// Bashing towards the toy hits it; the movement sensor sees it only
    /// when the head looks at the toy.
    #[test]
    fn bash_moves_the_toy_and_the_head_must_look_to_see_it() {
        let angle = PlaygroundConfig::default().toy.pan / FRAC_PI_2;
        let (pan, tilt) = look_at(Object::Toy);
        let (s, a) = sense([0.8, angle, OFF, pan, tilt, OFF]);
        assert!(a.bashed);
        assert_eq!(s[0], 1.0);
        assert!(s[3] < 0.1 + 1e-12, "the noise of the hit");
        let (s, a) = sense([0.8, angle, OFF, OFF, 0.0, OFF]);
        assert!(a.bashed);
        assert_eq!(s[0], 0.0, "hit but not seen");
        assert!(!sense([0.2, angle, OFF, pan, tilt, OFF]).1.bashed, "too weak to reach");
        assert!(!sense([0.8, -angle, OFF, pan, tilt, OFF]).1.bashed, "the other side");
    }

    /// The adult answers only a vocalisation made while looking at it, with
    /// the same pitch (imitation) up to its noise.
    #[test]
    fn the_adult_imitates_only_when_looked_at() {
        let (pan, tilt) = look_at(Object::Adult);
        for pitch in [0.1, 0.5, 0.9] {
            let (s, a) = sense([OFF, 0.0, OFF, pan, tilt, pitch]);
            assert!(a.answered);
            assert!((s[3] - pitch).abs() < 0.1, "{pitch} → {}", s[3]);
        }
        let (pan, tilt) = look_at(Object::Ear);
        let (s, a) = sense([OFF, 0.0, OFF, pan, tilt, 0.5]);
        assert!(!a.answered);
        assert_eq!(s[3], 0.0);
        assert_eq!(sense([OFF, 0.0, OFF, OFF, 0.0, 0.5]).0[3], 0.0);
    }

    #[test]
    fn the_same_command_senses_the_same_and_noise_differs_between_commands() {
        let (pan, tilt) = look_at(Object::Adult);
        let a = sense([OFF, 0.0, OFF, pan, tilt, 0.5]).0;
        assert_eq!(a, sense([OFF, 0.0, OFF, pan, tilt, 0.5]).0);
        assert_ne!(a[3], sense([OFF, 0.0, OFF, pan, tilt, 0.5 + 1e-12]).0[3]);
    }
}
