//! A run's whole description. Everything a run does follows from its config
//! (seed included) and the test goals; presets are TOML files of this shape.

use serde::{Deserialize, Serialize};

use crate::body::planar_arm::MAX_DOFS;
use crate::body::{ArmConfig, PlaygroundConfig, QuadrupedConfig, Segments};
use crate::competence::CompetenceParams;
use crate::evaluation::EvaluationConfig;
use crate::goal_selection::{ModeError, ModeProbabilities};
use crate::learner::arm::ReachingParams;
use crate::learner::episodic_arm::EpisodicParams;
use crate::learner::synergy::SynergyParams;
use crate::maturation::MaturationConfig;
use crate::memory::IndexKind;
use crate::region_tree::RegionParams;
use crate::social::SocialConfig;
use crate::strategy::{IacParams, StrategyKind};

/// Which body (and lower level) the run explores.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BodyKind {
    /// The planar arm moved by micro-actions (§2.3).
    #[default]
    Arm,
    /// The planar arm commanded one posture per experimentation.
    EpisodicArm,
    /// The quadruped of §3.1.4, one motor synergy per experimentation.
    Quadruped,
    /// The Playground Experiment's robot and mat (§1.2), one action (a
    /// concurrent use of its motor primitives) per experimentation.
    Playground,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MemoryConfig {
    pub index: IndexKind,
    /// The arm's memory keeps its latest `capacity` micro-actions, each new
    /// one replacing the oldest (0, the default: it keeps them all). This
    /// bounds the memory and the cost of a neighbour search, which otherwise
    /// grows with it, but the learner forgets: 2 000 000-step runs learned
    /// worse with 200 000 or 500 000 (docs/results/performance.md, "A bounded
    /// memory"). Episodic bodies keep every sample.
    pub capacity: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// A label for the run (the preset's name by default).
    #[serde(default)]
    pub name: String,
    pub strategy: StrategyKind,
    /// Step budget: micro-actions for the arm, experimentations for episodic bodies.
    pub steps: u64,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub body: BodyKind,
    #[serde(default)]
    pub arm: ArmConfig,
    #[serde(default)]
    pub reaching: ReachingParams,
    #[serde(default)]
    pub episodic: EpisodicParams,
    /// The quadruped's body, motors and goal space (`assets/bodies/quadruped.toml`).
    #[serde(default)]
    pub quadruped: QuadrupedConfig,
    /// The Playground's mat and objects (`assets/bodies/playground.toml`).
    #[serde(default)]
    pub playground: PlaygroundConfig,
    /// The lower level of §3.1.5, for synergy-driven bodies (and the
    /// playground's inverse model).
    #[serde(default)]
    pub synergy: SynergyParams,
    #[serde(default)]
    pub competence: CompetenceParams,
    #[serde(default)]
    pub regions: RegionParams,
    #[serde(default)]
    pub modes: ModeProbabilities,
    #[serde(default)]
    pub evaluation: EvaluationConfig,
    #[serde(default)]
    pub memory: MemoryConfig,
    /// McSAGG-RIAC's clock and constraints (other strategies ignore it).
    #[serde(default)]
    pub maturation: MaturationConfig,
    /// IAC's parameters (other strategies ignore them).
    #[serde(default)]
    pub iac: IacParams,
    /// Demonstrations: their mimicry and the scripted teacher.
    #[serde(default)]
    pub social: SocialConfig,
}

/// A config value that cannot be run, with the dotted path of its field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct ConfigError {
    pub field: String,
    pub message: String,
}

impl ConfigError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { field: field.into(), message: message.into() }
    }

    /// The error of a field of `section` (a part of the config validated on
    /// its own, as `maturation`): its path from the config's top.
    pub fn within(self, section: &str) -> Self {
        Self { field: format!("{section}.{}", self.field), ..self }
    }

    /// The field's path below `section`, if it is in it (`p1` for
    /// `modes.p1` below `modes`).
    pub fn below(&self, section: &str) -> Option<&str> {
        self.field.strip_prefix(section)?.strip_prefix('.')
    }
}

fn err(field: &str, message: impl Into<String>) -> ConfigError {
    ConfigError::new(field, message)
}

/// `v` finite and > 0.
pub(crate) fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(err(field, format!("{v} must be a finite number > 0"))) }
}

/// `v` finite and ≥ 0; `zero` says what 0 means, if anything (" (0: …)").
pub(crate) fn non_negative(field: &str, v: f64, zero: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(err(field, format!("{v} must be a finite number ≥ 0{zero}"))) }
}

fn at_least(field: &str, v: u64, min: u64) -> Result<(), ConfigError> {
    if v >= min { Ok(()) } else { Err(err(field, format!("{v} must be at least {min}"))) }
}

/// Upper bounds on the counts a config may ask for: far beyond what a run
/// uses, low enough that no value can make a run allocate without limit or
/// overflow a timer (a region tree's window, a run's budget).
pub mod limits {
    /// Steps of one run: ten times the longest the chapter runs.
    pub const STEPS: u64 = 1_000_000_000;
    /// Samples a region holds before it splits (g_max), and the window ζ.
    pub const REGION_SAMPLES: usize = 100_000;
    /// Sub-goals, exploration actions and timeouts of one reaching attempt.
    pub const ATTEMPT: u64 = 1_000_000;
    /// Samples of a bounded memory.
    pub const CAPACITY: u64 = 1_000_000_000;
    /// Magnitudes of lengths, velocities and amplitudes.
    pub const MAGNITUDE: f64 = 1e9;
    /// The episodic arm's widest exploration, as a fraction of the joint
    /// range: past about 1 the perturbed posture is a random one (the stops
    /// clamp it), so larger values change nothing but the wasted draws.
    pub const EXPLORE: f64 = 10.0;
    /// The episodic arm's hand displacement per miss.
    pub const MISS_FACTOR: f64 = 1000.0;
}

fn at_most(field: &str, v: u64, max: u64) -> Result<(), ConfigError> {
    if v <= max { Ok(()) } else { Err(err(field, format!("{v} must be at most {max}"))) }
}

fn magnitude(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.abs() <= limits::MAGNITUDE { Ok(()) } else { Err(err(field, format!("{v} must be at most {:e} in size", limits::MAGNITUDE))) }
}

fn interval(field: &str, [lo, hi]: [f64; 2]) -> Result<(), ConfigError> {
    if lo.is_finite() && hi.is_finite() && lo < hi { Ok(()) } else { Err(err(field, format!("[{lo}, {hi}] must be finite with lo < hi"))) }
}

/// A config built in code, every field not set at its default (the
/// chapter's values, as a TOML file that leaves the field out):
///
/// ```
/// use babble_engine::Config;
/// use babble_engine::strategy::StrategyKind;
///
/// let c = Config::new(StrategyKind::SaggRiac, 6000).with_seed(4).with_dofs(7).with_evaluation_every(1500).with(|c| c.reaching.ridge = 1e-6);
/// assert!(c.validate().is_ok());
/// assert_eq!((c.seed, c.arm.dofs, c.evaluation.every, c.modes.p1), (4, 7, 1500, 0.7));
/// ```
impl Config {
    pub fn new(strategy: StrategyKind, steps: u64) -> Self {
        Self {
            name: String::new(),
            strategy,
            steps,
            seed: 0,
            body: BodyKind::default(),
            arm: ArmConfig::default(),
            reaching: ReachingParams::default(),
            episodic: EpisodicParams::default(),
            quadruped: QuadrupedConfig::default(),
            playground: PlaygroundConfig::default(),
            synergy: SynergyParams::default(),
            competence: CompetenceParams::default(),
            regions: RegionParams::default(),
            modes: ModeProbabilities::default(),
            evaluation: EvaluationConfig::default(),
            memory: MemoryConfig::default(),
            maturation: MaturationConfig::default(),
            iac: IacParams::default(),
            social: SocialConfig::default(),
        }
    }

    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The arm's joints (`arm.dofs`).
    pub fn with_dofs(mut self, dofs: usize) -> Self {
        self.arm.dofs = dofs;
        self
    }

    pub fn with_body(mut self, body: BodyKind) -> Self {
        self.body = body;
        self
    }

    /// Evaluations every `every` steps (`evaluation.every`; 0: at the start and the end).
    pub fn with_evaluation_every(mut self, every: u64) -> Self {
        self.evaluation.every = every;
        self
    }

    /// Any other field: `.with(|c| c.reaching.neighbours = 40)`.
    pub fn with(mut self, set: impl FnOnce(&mut Self)) -> Self {
        set(&mut self);
        self
    }
}

/// A body's command space, with names for its axes.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandSpace {
    pub bounds: crate::space::Bounds,
    pub axes: Vec<String>,
    /// The two axes a 2-D view shows first.
    pub view: [usize; 2],
}

impl Config {
    /// The goal space S' of the run's body.
    pub fn goal_space(&self) -> &crate::space::Bounds {
        match self.body {
            BodyKind::Arm | BodyKind::EpisodicArm => &self.arm.goal_space,
            BodyKind::Quadruped => &self.quadruped.goal_space,
            BodyKind::Playground => {
                static SENSORS: std::sync::LazyLock<crate::space::Bounds> = std::sync::LazyLock::new(crate::body::Playground::sensor_space);
                &SENSORS
            }
        }
    }

    /// The radius of the arm's reachable half disc x ≥ 0, for drawing and
    /// reporting only (learners never see it); None for bodies whose reach is
    /// not known beforehand (the quadruped).
    pub fn reach(&self) -> Option<f64> {
        (matches!(self.body, BodyKind::Arm | BodyKind::EpisodicArm) && self.arm.wall).then_some(self.arm.length)
    }

    /// Names of the goal space's axes.
    pub fn goal_axes(&self) -> &'static [&'static str] {
        match self.body {
            BodyKind::Arm | BodyKind::EpisodicArm => &["x", "y"],
            BodyKind::Quadruped => &["u", "v", "θ"],
            BodyKind::Playground => &crate::body::playground::SENSOR_AXES,
        }
    }

    /// The command space of the bodies that act by whole commands from rest
    /// (the quadruped's synergies, the playground's primitives): the space
    /// IAC's regions cut, SM(t). None for the arms.
    pub fn command_space(&self) -> Option<CommandSpace> {
        match self.body {
            BodyKind::Arm | BodyKind::EpisodicArm => None,
            BodyKind::Quadruped => {
                let joints = crate::body::quadruped::JOINTS;
                let names = (0..joints).map(|j| format!("phase {j}")).chain((0..joints).map(|j| format!("amplitude {j}")));
                Some(CommandSpace { bounds: crate::body::quadruped::QuadrupedConfig::synergy_space(), axes: names.collect(), view: [0, 1] })
            }
            BodyKind::Playground => Some(CommandSpace {
                bounds: crate::body::Playground::motor_space(),
                axes: crate::body::playground::MOTOR_AXES.map(str::to_owned).to_vec(),
                view: crate::body::playground::VIEW_AXES,
            }),
        }
    }

    /// The space of whole commands a demonstration gives: the arm's
    /// postures, the other bodies' command space.
    pub fn demonstration_space(&self) -> crate::space::Bounds {
        match self.command_space() {
            Some(c) => c.bounds,
            None => crate::body::PlanarArm::new(&self.arm).joint_space(),
        }
    }

    /// Degrees of freedom of the body: the arm's joints, the quadruped's 12.
    pub fn dofs(&self) -> usize {
        match self.body {
            BodyKind::Arm | BodyKind::EpisodicArm => self.arm.dofs,
            BodyKind::Quadruped => crate::body::quadruped::JOINTS,
            BodyKind::Playground => crate::body::playground::MOTOR_DIMS,
        }
    }

    /// Checks every field a run depends on; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        at_least("steps", self.steps, 1)?;
        at_most("steps", self.steps, limits::STEPS)?;
        let a = &self.arm;
        if a.dofs == 0 || a.dofs > MAX_DOFS {
            return Err(err("arm.dofs", format!("{} must be between 1 and {MAX_DOFS}", a.dofs)));
        }
        positive("arm.length", a.length)?;
        magnitude("arm.length", a.length)?;
        if let Segments::Lengths(l) = &a.segments {
            if l.len() != a.dofs {
                return Err(err("arm.segments", format!("{} lengths for {} joints", l.len(), a.dofs)));
            }
            for (i, v) in l.iter().enumerate() {
                positive(&format!("arm.segments[{i}]"), *v)?;
            }
        }
        interval("arm.joint_limits", a.joint_limits)?;
        if !(0.0..=std::f64::consts::PI).contains(&a.rest_curl) {
            return Err(err("arm.rest_curl", format!("{} must be an angle in [0, π] radians (0: the straight arm)", a.rest_curl)));
        }
        if a.goal_space.dims() != 2 {
            return Err(err("arm.goal_space", format!("{} intervals; the arm's goal space is 2-D", a.goal_space.dims())));
        }
        for (i, iv) in a.goal_space.intervals().iter().enumerate() {
            interval(&format!("arm.goal_space[{i}]"), *iv)?;
        }
        for (i, iv) in a.goal_space.intervals().iter().enumerate() {
            magnitude(&format!("arm.goal_space[{i}]"), iv[0])?;
            magnitude(&format!("arm.goal_space[{i}]"), iv[1])?;
        }
        let r = &self.reaching;
        at_least("reaching.subgoals", r.subgoals.into(), 1)?;
        for (field, v) in [
            ("reaching.subgoals", u64::from(r.subgoals)),
            ("reaching.explore_actions", r.explore_actions.into()),
            ("reaching.timeout", r.timeout.into()),
            ("reaching.rest_every", r.rest_every.into()),
            ("evaluation.timeout", self.evaluation.timeout.into()),
        ] {
            at_most(field, v, limits::ATTEMPT)?;
        }
        for (field, v) in [
            ("reaching.velocity", r.velocity),
            ("reaching.explore_amplitude", r.explore_amplitude),
            ("reaching.error_threshold", r.error_threshold),
            ("reaching.tolerance", r.tolerance),
            ("reaching.approximation", r.approximation),
            ("reaching.ridge", r.ridge),
            ("reaching.max_joint_step", r.max_joint_step),
        ] {
            magnitude(field, v)?;
        }
        positive("reaching.velocity", r.velocity)?;
        at_least("reaching.explore_actions", r.explore_actions.into(), 1)?;
        positive("reaching.explore_amplitude", r.explore_amplitude)?;
        positive("reaching.error_threshold", r.error_threshold)?;
        at_least("reaching.timeout", r.timeout.into(), 1)?;
        non_negative("reaching.tolerance", r.tolerance, "")?;
        non_negative("reaching.approximation", r.approximation, " (0: exact neighbours)")?;
        non_negative("evaluation.approximation", self.evaluation.approximation, " (0: provably the nearest)")?;
        magnitude("evaluation.approximation", self.evaluation.approximation)?;
        non_negative("reaching.ridge", r.ridge, " (0: plain least squares)")?;
        at_least("reaching.rest_every", r.rest_every.into(), 1)?;
        if r.neighbours > 1000 {
            return Err(err("reaching.neighbours", format!("{} must be between 1 and 1000 (0: chosen from the number of joints)", r.neighbours)));
        }
        positive("reaching.max_joint_step", r.max_joint_step)?;
        at_least("reaching.babble_rest_every", r.babble_rest_every, 1)?;
        let e = &self.episodic;
        at_most("episodic.bootstrap", e.bootstrap, limits::STEPS)?;
        if !(e.explore.is_finite() && (0.0..=limits::EXPLORE).contains(&e.explore)) {
            return Err(err("episodic.explore", format!("{} must be a fraction of the joint range in [0, {}]", e.explore, limits::EXPLORE)));
        }
        if !(e.miss_factor.is_finite() && (0.0..=limits::MISS_FACTOR).contains(&e.miss_factor)) {
            return Err(err("episodic.miss_factor", format!("{} must be a number in [0, {}] (0: noise always explore)", e.miss_factor, limits::MISS_FACTOR)));
        }
        let c = &self.competence;
        if !(c.epsilon.is_finite() && c.epsilon < 0.0) {
            return Err(err("competence.epsilon", format!("{} must be a finite number < 0", c.epsilon)));
        }
        if !(c.min.is_finite() && c.min < c.epsilon) {
            return Err(err("competence.min", format!("{} must be finite and below competence.epsilon", c.min)));
        }
        let m = &self.memory;
        if m.capacity > 0 {
            if self.body != BodyKind::Arm {
                return Err(err("memory.capacity", format!("{}: only the arm's memory can be bounded (0 keeps every sample)", m.capacity)));
            }
            if m.index == IndexKind::KdtreeCrate {
                return Err(err("memory.capacity", "a bounded memory needs index \"kd-tree\" or \"brute-force\"".to_owned()));
            }
            // Fewer samples than a Jacobian fit needs would never give a model.
            at_least("memory.capacity", m.capacity, 1000)?;
            at_most("memory.capacity", m.capacity, limits::CAPACITY)?;
        }
        at_least("evaluation.timeout", self.evaluation.timeout.into(), 1)?;
        // A search of candidates × k neighbours: beyond a few times k the leaf cap binds and they are not the nearest.
        at_most("evaluation.candidates", self.evaluation.candidates.into(), 100)?;
        at_most("reaching.candidates", self.reaching.candidates.into(), 100)?;
        at_least("regions.g_max", self.regions.g_max as u64, 2)?;
        at_least("regions.zeta", self.regions.zeta as u64, 2)?;
        at_most("regions.g_max", self.regions.g_max as u64, limits::REGION_SAMPLES as u64)?;
        at_most("regions.zeta", self.regions.zeta as u64, limits::REGION_SAMPLES as u64)?;
        let w = self.regions.mean_weight;
        if !(w.is_finite() && (0.0..=1000.0).contains(&w)) {
            return Err(err("regions.mean_weight", format!("{w} must be a number in [0, 1000] (0: the chapter's split)")));
        }
        // A split scores every cut against every goal of the region: past a
        // thousand cuts a split stalls the run for nothing it could resolve.
        if self.regions.candidate_cuts > 1000 {
            return Err(err("regions.candidate_cuts", format!("{} must be at most 1000 (0: every cut between samples)", self.regions.candidate_cuts)));
        }
        self.modes.validate().map_err(|e| match e {
            ModeError::OutOfRange { field, .. } => err(&format!("modes.{field}"), e.to_string()),
            ModeError::Sum { .. } => err("modes", e.to_string()),
        })?;
        if self.body == BodyKind::Quadruped {
            self.quadruped.validate().map_err(|e| e.within("quadruped"))?;
        }
        if self.body == BodyKind::Playground {
            self.playground.validate().map_err(|e| e.within("playground"))?;
        }
        if matches!(self.body, BodyKind::Quadruped | BodyKind::Playground) {
            self.synergy.validate().map_err(|e| e.within("synergy"))?;
        }
        if self.strategy == StrategyKind::Iac {
            self.iac.validate().map_err(|e| e.within("iac"))?;
            // IAC draws whole commands: a body whose context is its state (the arm's θ) does not fit.
            if !matches!(self.body, BodyKind::Playground | BodyKind::Quadruped) {
                return Err(err("strategy", "IAC needs a body commanded one whole action at a time (body = \"playground\" or \"quadruped\")"));
            }
        }
        self.social.validate().map_err(|e| e.within("social"))?;
        if self.social.teacher.every > 0 && self.social.teacher.gives == crate::social::TeacherGives::Island && !self.strategy.is_goal_babbling() {
            return Err(err("social.teacher.gives", "\"island\" needs a goal-babbling strategy (sagg-riac, sagg-random or mcsagg-riac)"));
        }
        if self.social.teacher.every > 0 && !matches!(self.body, BodyKind::Arm | BodyKind::EpisodicArm) {
            return Err(err("social.teacher.every", "the scripted teacher is the arm's inverse kinematics: it needs body = \"arm\" or \"episodic-arm\""));
        }
        if let Some(p) = self.social.teacher.point
            && matches!(self.body, BodyKind::Arm | BodyKind::EpisodicArm)
            && !self.goal_space().contains(&p)
        {
            return Err(err("social.teacher.point", format!("{p:?} is outside the goal space {:?}", self.goal_space().intervals())));
        }
        let m = &self.maturation;
        m.validate().map_err(|e| e.within("maturation"))?;
        if self.strategy == StrategyKind::McsaggRiac && self.body != BodyKind::Arm && m.constrains_micro_actions() {
            let which = if m.period.enabled {
                "period"
            } else if m.tolerance.enabled {
                "tolerance"
            } else {
                "ranges"
            };
            return Err(err(&format!("maturation.{which}.enabled"), "this constraint needs the micro-action arm (body = \"arm\"); switch it off"));
        }
        if self.strategy == StrategyKind::McsaggRiac && m.window.enabled {
            if self.body != BodyKind::Quadruped {
                return Err(err("maturation.window.enabled", "the control-space window is for synergy bodies (body = \"quadruped\")"));
            }
            let n = QuadrupedConfig::synergy_space().dims();
            if m.window.mu.len() != n {
                return Err(err("maturation.window.mu", format!("{} values; a synergy has {n}", m.window.mu.len())));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Config {
        Config::new(StrategyKind::SaggRiac, 1000)
    }

    /// A config built in code is the one a TOML file that sets only the
    /// same fields reads as.
    #[test]
    fn a_built_config_is_the_toml_one() {
        let text = "strategy = \"mcsagg-riac\"\nsteps = 6000\nseed = 4\n[arm]\ndofs = 7\n[evaluation]\nevery = 1500\n";
        let built = Config::new(StrategyKind::McsaggRiac, 6000).with_seed(4).with_dofs(7).with_evaluation_every(1500);
        assert_eq!(built, toml::from_str::<Config>(text).unwrap());
        assert_eq!(Config::new(StrategyKind::SaggRiac, 1), toml::from_str::<Config>("strategy = \"sagg-riac\"\nsteps = 1\n").unwrap());
    }

    #[test]
    fn defaults_are_the_chapters() {
        let c = base();
        assert!(c.validate().is_ok());
        assert_eq!((c.reaching.subgoals, c.reaching.velocity, c.reaching.explore_actions), (5, 0.5, 20));
        assert_eq!((c.reaching.rest_every, c.regions.g_max), (2, 50));
        assert_eq!((c.modes.p1, c.modes.p2, c.modes.p3), (0.7, 0.2, 0.1));
        assert_eq!(c.arm.goal_space.intervals(), &[[0.0, 150.0], [-150.0, 150.0]]);
    }

    #[test]
    fn errors_name_the_field() {
        let mut c = base();
        c.modes.p3 = 0.2;
        assert_eq!(c.validate().unwrap_err().field, "modes");
        let mut c = base();
        c.modes.p2 = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "modes.p2");
        let mut c = base();
        c.reaching.velocity = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "reaching.velocity");
        let mut c = base();
        c.arm.dofs = 1000;
        assert_eq!(c.validate().unwrap_err().field, "arm.dofs");
        for curl in [f64::NAN, -0.1, 3.2, f64::INFINITY] {
            let mut c = base();
            c.arm.rest_curl = curl;
            assert_eq!(c.validate().unwrap_err().field, "arm.rest_curl", "{curl}");
        }
        let mut c = base();
        c.steps = 0;
        assert_eq!(c.validate().unwrap_err().field, "steps");
        let mut c = base();
        c.regions.mean_weight = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "regions.mean_weight");
        c.regions.mean_weight = -1.0;
        assert_eq!(c.validate().unwrap_err().field, "regions.mean_weight");
        let mut c = base();
        c.regions.candidate_cuts = 1001;
        assert_eq!(c.validate().unwrap_err().field, "regions.candidate_cuts");
        c.regions.candidate_cuts = 1000;
        assert!(c.validate().is_ok());
        for (zeta, ok) in [(limits::REGION_SAMPLES, true), (limits::REGION_SAMPLES + 1, false), (35_184_372_088_832, false)] {
            let mut c = base();
            c.regions.zeta = zeta;
            assert_eq!(c.validate().is_ok(), ok, "zeta {zeta}");
            if !ok {
                assert_eq!(c.validate().unwrap_err().field, "regions.zeta");
            }
        }
        let mut c = base();
        c.regions.g_max = usize::MAX;
        assert_eq!(c.validate().unwrap_err().field, "regions.g_max");
        let mut c = base();
        c.steps = u64::MAX;
        assert_eq!(c.validate().unwrap_err().field, "steps");
        let mut c = base();
        c.reaching.velocity = 1e300;
        assert_eq!(c.validate().unwrap_err().field, "reaching.velocity");
        for (explore, miss_factor, ok, field) in [
            (2.0, 1.5, true, ""),
            (0.0, 0.0, true, ""),
            (limits::EXPLORE, limits::MISS_FACTOR, true, ""),
            (f64::NAN, 1.5, false, "episodic.explore"),
            (-0.1, 1.5, false, "episodic.explore"),
            (limits::EXPLORE * 1.01, 1.5, false, "episodic.explore"),
            (2.0, -1.0, false, "episodic.miss_factor"),
            (2.0, f64::INFINITY, false, "episodic.miss_factor"),
        ] {
            let mut c = base();
            (c.episodic.explore, c.episodic.miss_factor) = (explore, miss_factor);
            assert_eq!(c.validate().map_err(|e| e.field), if ok { Ok(()) } else { Err(field.to_owned()) }, "{explore} {miss_factor}");
        }
        for (approximation, ok) in [(0.0, true), (0.5, true), (f64::NAN, false), (-0.1, false), (f64::INFINITY, false), (1e300, false)] {
            let mut c = base();
            c.evaluation.approximation = approximation;
            assert_eq!(c.validate().map_err(|e| e.field), if ok { Ok(()) } else { Err("evaluation.approximation".to_owned()) }, "{approximation}");
        }
        let mut c = base();
        c.episodic.bootstrap = limits::STEPS + 1;
        assert_eq!(c.validate().unwrap_err().field, "episodic.bootstrap");
        let unknown = toml::from_str::<Config>("strategy = \"sagg-riac\"\nsteps = 1\nstepz = 3\n");
        assert!(unknown.unwrap_err().to_string().contains("stepz"));
        let negative = toml::from_str::<Config>("strategy = \"sagg-riac\"\nsteps = -5\n");
        assert!(negative.is_err());
        let mut c = base();
        c.maturation.clock.max_cp = -1.0;
        assert_eq!(c.validate().unwrap_err().field, "maturation.clock.max_cp");
        let mut c = base();
        c.strategy = StrategyKind::McsaggRiac;
        c.body = BodyKind::EpisodicArm;
        assert_eq!(c.validate().unwrap_err().field, "maturation.period.enabled");
        c.maturation.period.enabled = false;
        c.maturation.tolerance.enabled = false;
        c.maturation.ranges.enabled = false;
        assert!(c.validate().is_ok(), "the goal-space constraint alone suits any body");
        let unknown = toml::from_str::<Config>("strategy = \"mcsagg-riac\"\nsteps = 1\n[maturation.clock]\nzeta = 3\n");
        assert!(unknown.unwrap_err().to_string().contains("zeta"));
    }

    #[test]
    fn a_bounded_memory_is_the_arms_only() {
        let mut c = base();
        c.memory.capacity = 200_000;
        assert!(c.validate().is_ok());
        c.memory.capacity = 999;
        let e = c.validate().unwrap_err();
        assert_eq!((e.field.as_str(), e.message.as_str()), ("memory.capacity", "999 must be at least 1000"));
        c.memory.capacity = 5000;
        c.memory.index = IndexKind::KdtreeCrate;
        assert_eq!(c.validate().unwrap_err().field, "memory.capacity");
        c.memory.index = IndexKind::BruteForce;
        assert!(c.validate().is_ok());
        c.body = BodyKind::Quadruped;
        assert_eq!(c.validate().unwrap_err().field, "memory.capacity");
        c.memory.capacity = 0;
        assert!(c.validate().is_ok());
    }
}
