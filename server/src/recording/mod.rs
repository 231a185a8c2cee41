//! Rerun recordings of runs (`recording.rrd` in the run folder), from the
//! same events the dashboard draws.
//!
//! The file is written by babble itself, as a sequence of Rerun streams of
//! one recording (Rerun reads concatenated streams as one), so that a run
//! resumed from a snapshot cuts the file back to what the snapshot saw and
//! goes on appending to it: the recording has no gap and no duplicate.
//!
//! Each recording carries the layout a viewer opens it in (`layout.rs`).
//!
//! Entities, on the timelines `step` (the learner's steps) and `attempt`
//! (rounds: goals, or motor commands):
//! - `goal_space/regions`: `Boxes2D` of the region tree's leaves, labelled by
//!   interest, once at the start and once after each split (so the number of
//!   rows is 1 + the number of splits);
//! - `goal_space/goals`: `Points2D`, one row per goal the learner chose,
//!   coloured by competence (set the view's visible time range to see a window
//!   of goals, as the chapter's Fig. 6 does); `goal_space/social` for goals
//!   given by people;
//! - `arm/pose`: `LineStrips2D`, the body's posture after each round (for
//!   the quadruped `body/pose`: its trunk seen from above, in goal-space units);
//! - for 3-D goal spaces (the quadruped's (u, v, θ)) also `goal_space/goals_3d`,
//!   `Points3D`; the 2-D entities show (u, v);
//! - `body/parts` (quadruped): `Boxes3D` of the trunk, head and leg links with
//!   their poses, on the timeline `sim_time` (seconds of simulated time), for
//!   the last experimentation before each evaluation and at the end: the gait;
//! - `curves/test_error`, `curves/competence`, `curves/interest`: `Scalars`
//!   (test error at each evaluation, competence of each goal, the largest
//!   interest among the leaves);
//! - `interventions`: `TextLog`, one line per intervention;
//! - `goal_space/demonstrations` (`Points2D`, where each demonstration took
//!   the hand) and `arm/demonstration` (`LineStrips2D`, the demonstrated
//!   posture, translucent; `body/demonstration` for other bodies), one row
//!   per demonstration, labelled with who gave it;
//! - for McSAGG-RIAC: `curves/psi` (ψ after each attempt),
//!   `maturation/stages` (`TextLog`, one line per stage) and
//!   `goal_space/seeds` (the goal-space seeds of eq. 8);
//! - for the playground: the mat from above, `playground/objects` (static
//!   `Points2D`, labelled) and `playground/edge`, then `playground/gaze`
//!   (`LineStrips2D`, one row per action, labelled with the primitives it
//!   used and what it saw); `curves/prediction_error` (each action's),
//!   `behaviour/primitives/*` and `behaviour/looking/*` (Fig. 2, every 100
//!   actions) and `playground/stages` (`TextLog`, one line per stage);
//! - for IAC: SM(t) projected on two axes (the playground's head pan × head
//!   tilt, the quadruped's first two): `sensorimotor/bounds` (static,
//!   labelled with the axes), `sensorimotor/actions` (`Points2D`, one row per
//!   action, coloured by prediction error) and `sensorimotor/regions`
//!   (`Boxes2D` of the leaves, labelled by learning progress, at the start
//!   and after each split).

use std::fs::File;
use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use babble_engine::body::Playground;
use babble_engine::body::playground::{Object, Primitive};
use babble_engine::goal_selection::Mode;
use babble_engine::{Event, Run};
use rerun::sink::{BinaryStreamSink, BinaryStreamStorage, LogSink};
use rerun::{RecordingStream, RecordingStreamBuilder};
use serde::{Deserialize, Serialize};

mod layout;

use crate::intervention::Intervention;
use crate::run_folder::{RunFolder, file};

/// How often buffered rows are written to the file while a run goes on.
const WRITE_EVERY: Duration = Duration::from_secs(1);

/// Where recordings go besides their file.
#[derive(Clone, Debug, Default)]
pub struct Sinks {
    /// A Rerun viewer or gRPC proxy to stream to as well
    /// (`rerun+http://127.0.0.1:9876/proxy`).
    pub connect: Option<String>,
}

/// What a recorder needs to go on after a restart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecorderState {
    recording_id: String,
    /// Bytes of `recording.rrd` written so far.
    length: u64,
    split_seen: bool,
}

pub struct Recorder {
    rec: RecordingStream,
    storage: BinaryStreamStorage,
    file: File,
    recording_id: String,
    written: Instant,
    goal_dims: usize,
    /// Entity of the posture: `arm/pose`, or `body/pose` for other bodies.
    pose: &'static str,
    tree_in_goal_space: bool,
    /// IAC's SM(t): the two axes its 2-D entities show.
    sensorimotor: Option<[usize; 2]>,
    split_seen: bool,
}

/// Boxes projected on the dimensions `[a, b]`, each labelled by its value.
fn projected_boxes<'a>(boxes: impl Iterator<Item = (&'a babble_engine::space::Bounds, f64)>, [a, b]: [usize; 2]) -> rerun::Boxes2D {
    let (mut mins, mut sizes, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for (bounds, value) in boxes {
        let [x, y] = [a, b].map(|d| bounds.intervals()[d]);
        mins.push((x[0] as f32, y[0] as f32));
        sizes.push(((x[1] - x[0]) as f32, (y[1] - y[0]) as f32));
        labels.push(format!("{value:.3}"));
    }
    rerun::Boxes2D::from_mins_and_sizes(mins, sizes).with_labels(labels)
}

/// Colour of a competence in [−1, 0]: red (poor) to green (reached).
fn competence_colour(c: f64) -> rerun::Color {
    let t = (1.0 + c).clamp(0.0, 1.0) as f32;
    let lerp = |a: f32, b: f32| (a + (b - a) * t).round() as u8;
    rerun::Color::from_rgb(lerp(200.0, 40.0), lerp(40.0, 160.0), lerp(40.0, 60.0))
}

impl Recorder {
    /// Starts `recording.rrd` in `folder` for `run` (and streams to `sinks.connect` if set).
    pub fn create(folder: &RunFolder, id: &str, run: &Run, sinks: &Sinks) -> Result<Self> {
        let path = folder.path(file::RECORDING);
        let file = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        // Unique per recording, so that two runs opened together stay apart.
        let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let recording_id = format!("{id}-{nanos:x}");
        let mut me = Self::open(file, id, recording_id, true, run, sinks)?;
        me.split_seen = true;
        layout::send(&me.rec, run)?;
        me.header(id, run)?;
        me.time(run);
        me.leaves(run)?;
        Ok(me)
    }

    /// Goes on with the recording a recorder left in `state`: the file is cut
    /// back to what it held then and appended to, under the same recording id.
    pub fn reopen(folder: &RunFolder, id: &str, run: &Run, sinks: &Sinks, state: RecorderState) -> Result<Self> {
        let path = folder.path(file::RECORDING);
        let f = std::fs::OpenOptions::new().write(true).open(&path).with_context(|| format!("opening {}", path.display()))?;
        if f.metadata()?.len() < state.length {
            anyhow::bail!("{} is shorter than its snapshot saw ({} bytes)", path.display(), state.length);
        }
        f.set_len(state.length)?;
        drop(f);
        let file = std::fs::OpenOptions::new().append(true).open(&path)?;
        let mut me = Self::open(file, id, state.recording_id, false, run, sinks)?;
        me.split_seen = state.split_seen;
        Ok(me)
    }

    fn open(file: File, id: &str, recording_id: String, first: bool, run: &Run, sinks: &Sinks) -> Result<Self> {
        let rec = RecordingStreamBuilder::new("babble").recording_name(id.to_owned()).recording_id(recording_id.clone()).send_properties(first).buffered()?;
        let (sink, storage) = BinaryStreamSink::new(rec.clone());
        let mut all: Vec<Box<dyn LogSink>> = vec![Box::new(sink)];
        if let Some(url) = &sinks.connect {
            let uri = url.parse().with_context(|| format!("`{url}` is not a Rerun proxy URL"))?;
            all.push(Box::new(rerun::sink::GrpcSink::new(uri)));
        }
        rec.set_sinks(all);
        let config = run.config();
        Ok(Self {
            rec,
            storage,
            file,
            recording_id,
            written: Instant::now(),
            goal_dims: run.learner().goal_space().dims(),
            pose: if config.body == babble_engine::config::BodyKind::Quadruped { "body/pose" } else { "arm/pose" },
            tree_in_goal_space: config.strategy.is_goal_babbling(),
            sensorimotor: config.command_space().filter(|_| run.strategy().iac().is_some()).map(|c| c.view),
            split_seen: false,
        })
    }

    /// What does not change over the run: its description and the goal space.
    fn header(&mut self, id: &str, run: &Run) -> Result<()> {
        let config = run.config();
        self.rec.log_static(
            "description",
            &rerun::TextDocument::new(format!(
                "{id}: {} on the {}-DOF {}, seed {}, {} steps",
                config.strategy.as_str(),
                config.dofs(),
                serde_json::to_value(config.body)?.as_str().unwrap_or_default(),
                config.seed,
                config.steps
            )),
        )?;
        if self.goal_dims == 2 {
            let [x, y] = [0, 1].map(|d| run.learner().goal_space().intervals()[d]);
            self.rec.log_static(
                "goal_space/bounds",
                &rerun::Boxes2D::from_mins_and_sizes([(x[0] as f32, y[0] as f32)], [((x[1] - x[0]) as f32, (y[1] - y[0]) as f32)])
                    .with_colors([rerun::Color::from_rgb(120, 120, 120)]),
            )?;
            if let Some(r) = config.reach() {
                // The reachable half disc x ≥ 0 of radius L, for reference only.
                let arc: Vec<[f32; 2]> = (0..=64)
                    .map(|i| {
                        let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 64.0;
                        [(r * a.cos()) as f32, (r * a.sin()) as f32]
                    })
                    .collect();
                self.rec.log_static("goal_space/reachable", &rerun::LineStrips2D::new([arc]).with_colors([rerun::Color::from_rgb(46, 125, 50)]))?;
            }
        }
        if config.body == babble_engine::config::BodyKind::Playground {
            self.mat(run)?;
        }
        if let (Some([a, b]), Some(space)) = (self.sensorimotor, config.command_space()) {
            let [x, y] = [a, b].map(|d| space.bounds.intervals()[d]);
            self.rec.log_static(
                "sensorimotor/bounds",
                &rerun::Boxes2D::from_mins_and_sizes([(x[0] as f32, y[0] as f32)], [((x[1] - x[0]) as f32, (y[1] - y[0]) as f32)])
                    .with_colors([rerun::Color::from_rgb(120, 120, 120)])
                    .with_labels([format!("{} × {}", space.axes[a], space.axes[b])]),
            )?;
        }
        Ok(())
    }

    /// The playground's mat from above, the robot at (0, 0) facing +y: its
    /// objects (static) and the mat's edge.
    fn mat(&mut self, run: &Run) -> Result<()> {
        let c = &run.config().playground;
        let points: Vec<(f32, f32)> = Object::ALL.iter().map(|&o| c.placement(o).from_above()).map(|[x, y]| (x as f32, y as f32)).collect();
        let colours = [rerun::Color::from_rgb(198, 40, 40), rerun::Color::from_rgb(46, 125, 50), rerun::Color::from_rgb(239, 108, 0)];
        let radii: Vec<f32> = Object::ALL.iter().map(|&o| (c.placement(o).radius * c.placement(o).distance).max(0.03) as f32).collect();
        self.rec.log_static(
            "playground/objects",
            &rerun::Points2D::new(points).with_colors(colours).with_radii(radii).with_labels(Object::ALL.map(Object::as_str)),
        )?;
        let edge: Vec<[f32; 2]> = (0..=64).map(|i| std::f64::consts::PI * i as f64 / 64.0).map(|a| [a.cos() as f32, a.sin() as f32]).collect();
        self.rec.log_static("playground/edge", &rerun::LineStrips2D::new([edge]).with_colors([rerun::Color::from_rgb(200, 200, 200)]))?;
        Ok(())
    }

    /// One action on the mat: the gaze after it, labelled with the primitives
    /// it used and what it sensed.
    fn mat_action(&mut self, run: &Run, command: &[f64], outcome: &[f64]) -> Result<()> {
        let body = Playground::new(run.config().playground.clone());
        let (pan, _) = body.head(command);
        let used: Vec<&str> = Primitive::ALL.iter().filter(|p| p.used_by(command)).map(|p| p.as_str()).collect();
        let seen = Object::from_code(outcome[1]).map_or("nothing", Object::as_str);
        let label = format!("{} · sees {seen}", if used.is_empty() { "nothing".to_owned() } else { used.join(", ") });
        let gaze = [[0.0, 0.0], [-pan.sin() as f32, pan.cos() as f32]];
        self.rec.log("playground/gaze", &rerun::LineStrips2D::new([gaze]).with_colors([rerun::Color::from_rgb(35, 100, 170)]).with_labels([label]))?;
        Ok(())
    }

    /// Writes what was logged so far to the file.
    pub fn write(&mut self) -> Result<()> {
        self.written = Instant::now();
        self.storage.flush(Duration::from_secs(10)).map_err(|e| anyhow::anyhow!("flushing the recording: {e}"))?;
        if let Some(bytes) = self.storage.read() {
            self.file.write_all(&bytes).context("writing recording.rrd")?;
        }
        Ok(())
    }

    /// Writes and syncs the file, and returns what [`Self::reopen`] needs.
    pub fn state(&mut self) -> Result<RecorderState> {
        self.write()?;
        self.file.sync_data().context("syncing recording.rrd")?;
        Ok(RecorderState { recording_id: self.recording_id.clone(), length: self.file.metadata()?.len(), split_seen: self.split_seen })
    }

    fn time(&self, run: &Run) {
        self.rec.set_time_sequence("step", run.steps() as i64);
        self.rec.set_time_sequence("attempt", run.rounds() as i64);
    }

    /// Records one round's events and the state after it.
    pub fn round(&mut self, run: &Run, events: &[Event]) -> Result<()> {
        let gait = self.events(run, events)?;
        self.time(run);
        let pose: Vec<[f32; 2]> = run.learner().posture().iter().map(|&[x, y]| [x as f32, y as f32]).collect();
        self.rec.log(self.pose, &rerun::LineStrips2D::new([pose]))?;
        if gait || run.is_finished() {
            self.gait(run)?;
        }
        if let Some(tree) = run.strategy().regions() {
            let top = tree.leaves().iter().map(|&l| tree.region(l).interest()).fold(0.0, f64::max);
            self.rec.log("curves/interest", &rerun::Scalars::new([top]))?;
        }
        self.leaves(run)?;
        self.islands(run, events)?;
        if self.written.elapsed() >= WRITE_EVERY {
            self.write()?;
        }
        Ok(())
    }

    /// Records events that came between rounds (an evaluation completed
    /// apart from its round); returns whether one was an evaluation.
    pub fn events(&mut self, run: &Run, events: &[Event]) -> Result<bool> {
        let mut gait = false;
        for e in events {
            self.rec.set_time_sequence("step", e.step() as i64);
            self.rec.set_time_sequence("attempt", run.rounds() as i64);
            match e {
                Event::AttemptFinished { goal, competence, subgoal: None, mode, .. } if self.goal_dims >= 2 => {
                    let p = [(goal[0] as f32, goal[1] as f32)];
                    if self.goal_dims == 3 {
                        let q = [(goal[0] as f32, goal[1] as f32, goal[2] as f32)];
                        let c = if *mode == Mode::Social { rerun::Color::from_rgb(194, 24, 91) } else { competence_colour(*competence) };
                        self.rec.log("goal_space/goals_3d", &rerun::Points3D::new(q).with_colors([c]).with_radii([0.15]))?;
                    }
                    if *mode == Mode::Social {
                        self.rec.log("goal_space/social", &rerun::Points2D::new(p).with_colors([rerun::Color::from_rgb(194, 24, 91)]).with_radii([1.5]))?;
                    } else {
                        self.rec.log("goal_space/goals", &rerun::Points2D::new(p).with_colors([competence_colour(*competence)]).with_radii([0.8]))?;
                    }
                    self.rec.log("curves/competence", &rerun::Scalars::new([*competence]))?;
                }
                Event::RegionSplit { .. } => self.split_seen = true,
                Event::Action { error, command, outcome, .. } => {
                    self.rec.log("curves/prediction_error", &rerun::Scalars::new([*error]))?;
                    if let Some([a, b]) = self.sensorimotor {
                        let p = [(command[a] as f32, command[b] as f32)];
                        self.rec.log("sensorimotor/actions", &rerun::Points2D::new(p).with_colors([competence_colour(-error.min(1.0))]).with_radii([0.01]))?;
                    }
                    if run.config().body == babble_engine::config::BodyKind::Playground {
                        self.mat_action(run, command, outcome)?;
                    }
                }
                Event::Behaviour(f) => {
                    for (name, v) in ["bash", "bite", "turn_head", "vocalize"].iter().zip(f.primitives) {
                        self.rec.log(format!("behaviour/primitives/{name}"), &rerun::Scalars::new([v]))?;
                    }
                    for (name, v) in ["nothing", "ear", "toy", "adult"].iter().zip(f.looking) {
                        self.rec.log(format!("behaviour/looking/{name}"), &rerun::Scalars::new([v]))?;
                    }
                }
                Event::Demonstration { reached, posture, by, mimicry, .. } => {
                    let by = serde_json::to_value(by)?;
                    let label = format!("{} · {} repetitions", by.as_str().unwrap_or_default(), mimicry.len());
                    if self.goal_dims >= 2 {
                        let p = [(reached[0] as f32, reached[1] as f32)];
                        let c = rerun::Color::from_rgb(0, 137, 123);
                        self.rec.log("goal_space/demonstrations", &rerun::Points2D::new(p).with_colors([c]).with_radii([1.5]).with_labels([label.clone()]))?;
                    }
                    let ghost: Vec<[f32; 2]> = posture.iter().map(|&[x, y]| [x as f32, y as f32]).collect();
                    let entity = if self.pose == "arm/pose" { "arm/demonstration" } else { "body/demonstration" };
                    self.rec.log(
                        entity,
                        &rerun::LineStrips2D::new([ghost]).with_colors([rerun::Color::from_unmultiplied_rgba(0, 137, 123, 110)]).with_labels([label]),
                    )?;
                }
                Event::DevelopmentalStage(s) => {
                    let text = format!("stage {} ({}) from action {}, detected at {}", s.stage, s.pattern.as_str(), s.from, s.step);
                    self.rec.log("playground/stages", &rerun::TextLog::new(text))?;
                }
                Event::Evaluation(p) => {
                    self.rec.log("curves/test_error", &rerun::Scalars::new([p.mean]))?;
                    gait = true;
                }
                Event::Maturation { psi, .. } => {
                    self.rec.log("curves/psi", &rerun::Scalars::new([*psi]))?;
                }
                Event::Stage { from, index, kind, psi, .. } => {
                    let kind = serde_json::to_value(kind)?;
                    let text = format!("stage {index} ({}) from step {from}, ψ = {psi:.3}", kind.as_str().unwrap_or_default());
                    self.rec.log("maturation/stages", &rerun::TextLog::new(text))?;
                }
                Event::SeedAdded { point, radius, social, .. } if point.len() >= 2 => {
                    let p = [(point[0] as f32, point[1] as f32)];
                    let c = if *social { rerun::Color::from_rgb(194, 24, 91) } else { rerun::Color::from_rgb(106, 27, 154) };
                    self.rec.log("goal_space/seeds", &rerun::Points2D::new(p).with_colors([c]).with_radii([2.0]).with_labels([format!("R {radius:.1}")]))?;
                }
                _ => {}
            }
        }
        Ok(gait)
    }

    /// The last experimentation's motion, part by part, on `sim_time`: a
    /// replay (the body is deterministic), so it costs one experimentation.
    fn gait(&self, run: &Run) -> Result<()> {
        let Some(gait) = run.learner().gait() else { return Ok(()) };
        let labels: Vec<&str> = gait.parts.iter().map(|p| p.name.as_str()).collect();
        let halves: Vec<[f32; 3]> = gait.parts.iter().map(|p| p.half_extents).collect();
        for f in &gait.frames {
            self.rec.set_duration_secs("sim_time", f.time);
            let boxes = rerun::Boxes3D::from_centers_and_half_sizes(f.poses.iter().map(|p| p.0), halves.iter().copied())
                .with_quaternions(f.poses.iter().map(|p| rerun::Quaternion::from_xyzw(p.1)))
                .with_labels(labels.iter().copied());
            self.rec.log("body/parts", &boxes)?;
        }
        self.rec.disable_timeline("sim_time");
        Ok(())
    }

    /// The open islands of exploration as circles of their current radius,
    /// labelled by id and share left; logged while any is open (they
    /// grow) and once more when one closes.
    fn islands(&mut self, run: &Run, events: &[Event]) -> Result<()> {
        let Some(islands) = run.strategy().islands() else { return Ok(()) };
        let changed = events.iter().any(|e| matches!(e, Event::IslandOpened { .. } | Event::IslandRemoved { .. }));
        if islands.is_empty() && !changed {
            return Ok(());
        }
        let zeta = run.strategy().regions().map_or(20, |t| t.params().zeta);
        let views: Vec<_> = islands.views(zeta).into_iter().filter(|i| i.center.len() >= 2).collect();
        let circles = views.iter().map(|i| {
            (0..=48).map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                [(i.center[0] + i.radius * a.cos()) as f32, (i.center[1] + i.radius * a.sin()) as f32]
            })
        });
        let labels = views.iter().map(|i| format!("island {} · share {:.3}", i.id, i.share));
        let strips = rerun::LineStrips2D::new(circles).with_labels(labels).with_colors([rerun::Color::from_rgb(0, 137, 123)]);
        self.rec.log("goal_space/islands", &strips)?;
        Ok(())
    }

    /// The leaves as boxes labelled by interest, if they changed: the goal
    /// space's, or IAC's regions of SM(t) projected on its two view axes and
    /// labelled by learning progress.
    fn leaves(&mut self, run: &Run) -> Result<()> {
        if !std::mem::take(&mut self.split_seen) {
            return Ok(());
        }
        if let (Some(view), Some(iac)) = (self.sensorimotor, run.strategy().iac()) {
            let boxes = projected_boxes(iac.leaves().map(|(id, r)| (&r.bounds, iac.progress(id))), view);
            self.rec.log("sensorimotor/regions", &boxes)?;
            return Ok(());
        }
        if !self.tree_in_goal_space || self.goal_dims < 2 {
            return Ok(());
        }
        let Some(tree) = run.strategy().regions() else { return Ok(()) };
        let boxes = projected_boxes(tree.leaves().iter().map(|&l| (&tree.region(l).bounds, tree.region(l).interest())), [0, 1]);
        self.rec.log("goal_space/regions", &boxes)?;
        Ok(())
    }

    pub fn intervention(&self, x: &Intervention) -> Result<()> {
        let text = serde_json::to_string(&x.action)?;
        self.rec.log("interventions", &rerun::TextLog::new(format!("round {} step {}: {text}", x.round, x.step)))?;
        Ok(())
    }

    /// Writes everything to the file (and the viewer).
    pub fn finish(mut self) -> Result<()> {
        self.write()?;
        self.rec.flush_blocking().context("flushing the recording")?;
        self.file.sync_data().context("syncing recording.rrd")?;
        Ok(())
    }
}
