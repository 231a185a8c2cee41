//! One hosted experiment: a run on its own thread, steered through a channel,
//! seen through a shared [`Live`].
//!
//! The thread owns the experiment's [`Session`] (its run, folder, log and
//! recording) and adds only what hosting needs: pacing, the channel requests
//! arrive by, and the live journal. Between two rounds it takes the requests
//! waiting in its channel, lands each through the session, then runs the
//! next round unless paused or ahead of its pace. It never waits on a
//! viewer: it only appends to the journal, under a lock it holds for
//! microseconds. A panic in the thread marks the experiment failed, with the
//! message, and a failed experiment can be resumed from its folder.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use babble_engine::run::Work;
use babble_engine::social::island::IslandView;
use babble_engine::space::Bounds;
use babble_engine::{Config, Event, Run};
use serde::Serialize;
use tokio::sync::oneshot;
use utoipa::ToSchema;

use super::error::ApiError;
use super::live::{Leaf, Live, Progress, Status};
use crate::intervention::{Action, End, Intervention};
use crate::run_folder::{RunFolder, Summary};
use crate::session::{LandError, Options, Session, Sink};

/// How often the thread writes `checkpoint.json` (and flushes its files) while running.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(2);
/// How often it writes `snapshot.bin` while running (also at each pause and
/// at shutdown): a resume after a crash replays at most this much.
const SNAPSHOT_EVERY: Duration = Duration::from_secs(30);
/// How often the leaves (with their interest) and the posture are refreshed for viewers.
const VIEW_EVERY: Duration = Duration::from_millis(50);
const LEAVES_EVERY: Duration = Duration::from_millis(250);

/// Where a request landed.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct Landed {
    /// Rounds done when it landed; it acts from the next round on.
    pub round: u64,
    pub step: u64,
    pub status: Status,
}

enum Request {
    Act(Action, oneshot::Sender<Result<Landed, String>>),
    /// The last experimentation's motion (a replay: bodies are deterministic).
    Gait(oneshot::Sender<Option<babble_engine::body::quadruped::Gait>>),
    /// The server is going down: checkpoint and leave.
    Shutdown,
}

/// An experiment the server knows: live, or found on disk.
pub struct Experiment {
    pub id: String,
    pub dir: PathBuf,
    pub preset: String,
    /// The config it started with (live changes are in the log).
    pub config: Config,
    pub goal_space: Bounds,
    /// Radius of the arm's reachable half disc, for drawing its outline.
    pub reach: Option<f64>,
    pub live: Arc<Mutex<Live>>,
    /// Every intervention so far, as logged.
    pub log: Arc<Mutex<Vec<Intervention>>>,
    pub summary: Mutex<Option<Summary>>,
    /// Held by a parameter change from reading the current values to their
    /// landing, so that two changes sent together both count: each builds on
    /// the other's result, not on the values both read.
    pub retuning: tokio::sync::Mutex<()>,
    control: Mutex<Option<Sender<Request>>>,
    thread: Mutex<Option<JoinHandle<()>>>,
}

/// Locks, shrugging off poisoning: the data under these locks stays consistent
/// at every await-free step, and a panicked experiment thread must not take the
/// server's view of it down too.
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// What a new thread starts from.
pub enum Start {
    /// A new run.
    New { session: Box<Session>, paused: bool, speed: Option<f64> },
    /// An unfinished folder, continued by [`Session::resume`] on the thread.
    Resume { goals: Vec<Vec<f64>>, options: Options },
    /// A finished folder, given `steps` more by [`Session::continue_finished`]
    /// on the thread; `reply` hears where the extension landed.
    Continue { goals: Vec<Vec<f64>>, options: Options, steps: u64, paused: bool, reply: oneshot::Sender<Result<Landed, String>> },
}

impl Experiment {
    pub fn new(id: String, dir: PathBuf, preset: String, config: Config, progress: Progress) -> Self {
        let goal_space = config.goal_space().clone();
        let reach = config.reach();
        Self {
            id,
            dir,
            preset,
            config,
            goal_space,
            reach,
            live: Arc::new(Mutex::new(Live::new(progress))),
            log: Arc::new(Mutex::new(Vec::new())),
            summary: Mutex::new(None),
            retuning: tokio::sync::Mutex::new(()),
            control: Mutex::new(None),
            thread: Mutex::new(None),
        }
    }

    pub fn progress(&self) -> Progress {
        lock(&self.live).progress.clone()
    }

    pub fn status(&self) -> Status {
        lock(&self.live).progress.status
    }

    /// Starts the experiment's thread.
    pub fn spawn(self: &Arc<Self>, start: Start) -> Result<()> {
        let (tx, rx) = mpsc::channel();
        let exp = Arc::clone(self);
        {
            let mut live = lock(&self.live);
            live.progress.error = None;
            match &start {
                Start::New { session, paused, speed } => {
                    live.progress.status = if *paused { Status::Paused } else { Status::Running };
                    live.progress.speed = *speed;
                    live.progress.modes = session.run().strategy().modes();
                    live.progress.regions = session.run().strategy().regions().map(|t| t.params());
                    live.progress.iac = session.run().strategy().iac().map(|i| i.params());
                    live.progress.islands = island_views(session.run());
                }
                Start::Resume { .. } | Start::Continue { .. } => live.progress.status = Status::Resuming,
            }
            live.version += 1;
        }
        let handle = std::thread::Builder::new()
            .name(format!("experiment {}", self.id))
            .spawn(move || host(exp, start, rx))
            .context("starting the experiment's thread")?;
        *lock(&self.control) = Some(tx);
        *lock(&self.thread) = Some(handle);
        Ok(())
    }

    /// Sends `action` to the experiment's thread and waits until it landed.
    pub async fn act(&self, action: Action) -> Result<Landed, ApiError> {
        let (reply, answer) = oneshot::channel();
        let sent = lock(&self.control).as_ref().is_some_and(|tx| tx.send(Request::Act(action, reply)).is_ok());
        if !sent {
            return Err(ApiError::conflict(format!(
                "experiment {} is {}: it takes no more requests",
                self.id,
                serde_json::to_value(self.status()).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
            )));
        }
        // An evaluation (a few seconds late in a long run) can hold the thread
        // between two rounds; past a minute something is wrong.
        match tokio::time::timeout(Duration::from_secs(60), answer).await {
            Ok(Ok(Ok(landed))) => Ok(landed),
            Ok(Ok(Err(why))) => Err(ApiError::conflict(why)),
            Ok(Err(_)) => Err(ApiError::conflict(format!("experiment {} ended before the request landed", self.id))),
            Err(_) => Err(ApiError::internal("the experiment did not answer within 60 s")),
        }
    }

    /// The motion of the experiment's last experimentation, for bodies that have one.
    pub async fn gait(&self) -> Result<babble_engine::body::quadruped::Gait, ApiError> {
        let (reply, answer) = oneshot::channel();
        let sent = lock(&self.control).as_ref().is_some_and(|tx| tx.send(Request::Gait(reply)).is_ok());
        if !sent {
            return Err(ApiError::conflict(format!("experiment {} is not running: its last gait is in recording.rrd", self.id)));
        }
        match tokio::time::timeout(Duration::from_secs(60), answer).await {
            Ok(Ok(Some(gait))) => Ok(gait),
            Ok(Ok(None)) => Err(ApiError::not_found(format!("experiment {} has no gait to show (its body has none, or nothing ran yet)", self.id))),
            Ok(Err(_)) => Err(ApiError::conflict(format!("experiment {} ended before answering", self.id))),
            Err(_) => Err(ApiError::internal("the experiment did not answer within 60 s")),
        }
    }

    /// Asks the thread to checkpoint and leave, and waits for it.
    pub fn shut_down(&self) {
        if let Some(tx) = lock(&self.control).take() {
            let _ = tx.send(Request::Shutdown);
        }
        if let Some(h) = lock(&self.thread).take() {
            let _ = h.join();
        }
    }
}

/// The experiment's thread: starts (or resumes) the session, steers it, and
/// records how it ended — a panic included, as a failure with its message.
fn host(exp: Arc<Experiment>, start: Start, rx: Receiver<Request>) {
    let shared = Arc::clone(&exp);
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || Worker::start(shared, start, rx)));
    let outcome = match outcome {
        Ok(o) => o,
        Err(panic) => {
            let why = panic.downcast_ref::<String>().map(String::as_str).or_else(|| panic.downcast_ref::<&str>().copied()).unwrap_or("unknown cause");
            Err(anyhow::anyhow!("the experiment's thread panicked: {why}"))
        }
    };
    // Requests sent from now on fail at once rather than wait. Taken before
    // the status says the run is over: a continuation or resume that sees
    // that status gives the experiment a new thread and channel, which must
    // stay.
    lock(&exp.control).take();
    let mut live = lock(&exp.live);
    match outcome {
        Ok(status) => live.progress.status = status,
        Err(e) => {
            live.progress.status = Status::Failed;
            live.progress.error = Some(format!("{e:#}"));
            eprintln!("babble: experiment {} failed: {e:#}", exp.id);
        }
    }
    live.progress.stepping = None;
    live.progress.evaluating = None;
    live.progress.steps_per_s = 0.0;
    live.version += 1;
    let json = status_json(&live.progress);
    live.push_json(json);
}

/// What viewers see of a session: its events in the journal, its
/// interventions in the journal and the experiment's log.
struct LiveView {
    live: Arc<Mutex<Live>>,
    log: Arc<Mutex<Vec<Intervention>>>,
}

impl Sink for LiveView {
    fn round(&mut self, run: &Run, events: &[Event]) {
        let mut live = lock(&self.live);
        for e in events {
            live.push_event(e);
        }
        live.progress.step = run.steps();
        live.progress.budget = run.config().steps;
        live.progress.rounds = run.rounds();
        live.version += 1;
    }

    fn intervention(&mut self, _run: &Run, x: &Intervention) {
        let mut entry = serde_json::to_value(x).expect("interventions serialise");
        entry["type"] = "intervention".into();
        lock(&self.live).push_json(entry.to_string());
        lock(&self.log).push(x.clone());
    }

    fn restored(&mut self, folder: &RunFolder, landed: &[Intervention]) {
        // What the snapshot saw is drawn from the files, as for a run found on disk.
        let config = folder.read_config().ok();
        let mut live = lock(&self.live);
        live.reset();
        if let Err(e) = super::history::load(folder.dir(), landed, config.as_ref(), &mut live) {
            eprintln!("babble: {}: drawing only part of it: {e:#}", folder.dir().display());
        }
        *lock(&self.log) = landed.to_vec();
    }
}

/// Seconds of steps a run may fall behind its pace cap and make up at once.
const PACE_SLACK: f64 = 0.25;

struct Worker {
    exp: Arc<Experiment>,
    session: Session,
    rx: Receiver<Request>,
    paused: bool,
    stepping: Option<u64>,
    speed: Option<f64>,
    /// Origin of the pace: the cap allows `speed · (now − t)` steps past `steps`.
    pace: (Instant, u64),
    /// When the evaluation under way began: the pace's clock stops while it runs.
    evaluating_since: Option<Instant>,
    /// The most steps one round has taken since this worker started: the
    /// grain of the pace, which the rate shown is measured over enough of.
    longest_round: u64,
    rate: (Instant, u64),
    checkpointed: Instant,
    snapshotted: Instant,
    viewed: Instant,
    leaves_drawn: Instant,
    stop: bool,
    shutdown: bool,
}

impl Worker {
    /// Sets the session up (a resume replays to its checkpoint here) and runs
    /// it to its end; returns the status it ends in.
    fn start(exp: Arc<Experiment>, start: Start, rx: Receiver<Request>) -> Result<Status> {
        let view = || Box::new(LiveView { live: Arc::clone(&exp.live), log: Arc::clone(&exp.log) });
        let (session, paused, speed, over) = match start {
            Start::New { mut session, paused, speed } => {
                session.add_viewer(view());
                (*session, paused, speed, None)
            }
            Start::Resume { goals, options } => {
                let r = Session::resume(RunFolder::new(&exp.dir), goals, &options, vec![view()])?;
                (r.session, r.paused, r.speed, r.end)
            }
            Start::Continue { goals, options, steps, paused, reply } => {
                match Session::continue_finished(RunFolder::new(&exp.dir), goals, &options, vec![view()], steps) {
                    Ok(r) => {
                        let run = r.session.run();
                        let status = if paused { Status::Paused } else { Status::Running };
                        let _ = reply.send(Ok(Landed { round: run.rounds(), step: run.steps(), status }));
                        // The pace it had: a finished folder keeps no checkpoint.
                        let speed =
                            r.session.landed().iter().rev().find_map(|x| if let Action::Speed { steps_per_s } = x.action { Some(steps_per_s) } else { None });
                        (r.session, paused, speed.flatten(), None)
                    }
                    Err(e) => {
                        let _ = reply.send(Err(format!("{e:#}")));
                        return Err(e);
                    }
                }
            }
        };
        let now = Instant::now();
        let steps = session.run().steps();
        let mut w = Self {
            exp,
            session,
            rx,
            paused,
            stepping: None,
            speed,
            pace: (now, steps),
            evaluating_since: None,
            longest_round: 0,
            rate: (now, steps),
            checkpointed: now,
            snapshotted: now,
            viewed: now - VIEW_EVERY,
            leaves_drawn: now - LEAVES_EVERY,
            stop: false,
            shutdown: false,
        };
        let status = match over {
            Some(End::Stopped) => Status::Stopped,
            Some(_) => Status::Finished,
            None => w.steer()?,
        };
        w.end(status)
    }

    /// Finishes the folder of a run that is over, or checkpoints one that is not.
    fn end(mut self, status: Status) -> Result<Status> {
        {
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            self.refresh(&mut live, true);
        }
        if status.is_over() {
            if status == Status::Finished {
                // A served run that spent its budget keeps its last state, to be continued from.
                self.snapshot()?;
                self.session.keep_snapshot_when_finished();
            }
            let summary = self.session.finish()?;
            *lock(&self.exp.summary) = Some(summary);
        } else {
            self.snapshot()?;
        }
        Ok(status)
    }

    /// The live loop; returns the status the experiment ends in.
    fn steer(&mut self) -> Result<Status> {
        {
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            live.progress.status = if self.paused { Status::Paused } else { Status::Running };
            live.progress.speed = self.speed;
            self.refresh(&mut live, true);
            let json = status_json(&live.progress);
            live.push_json(json);
        }
        loop {
            self.take_requests()?;
            if self.shutdown {
                return Ok(if self.paused { Status::Paused } else { Status::Running });
            }
            if self.stop {
                return Ok(Status::Stopped);
            }
            self.housekeeping()?;
            if self.paused || self.ahead_of_pace().is_some() {
                continue;
            }
            let before = self.session.run().steps();
            match self.session.work()? {
                Work::Finished => return Ok(Status::Finished),
                Work::Evaluating { done, total } => {
                    let mut live = lock(&self.exp.live);
                    live.progress.evaluating = (done < total).then_some([done, total]);
                    live.version += 1;
                    continue;
                }
                Work::Round => self.longest_round = self.longest_round.max(self.session.run().steps() - before),
            }
            if let Some(n) = self.stepping.as_mut() {
                *n -= 1;
                let left = *n;
                let shared = Arc::clone(&self.exp.live);
                let mut live = lock(&shared);
                live.progress.stepping = Some(left);
                if left == 0 {
                    self.stepping = None;
                    self.paused = true;
                    live.progress.stepping = None;
                    live.progress.status = Status::Paused;
                    let json = status_json(&live.progress);
                    live.push_json(json);
                    drop(live);
                    // Paused: the folder on disk shows everything so far.
                    self.snapshot()?;
                }
            }
        }
    }

    /// Seconds to wait before the pace cap allows the next round (none
    /// during an evaluation: it takes no step).
    fn ahead_of_pace(&mut self) -> Option<Duration> {
        let cap = self.speed?;
        let steps = self.session.run().steps();
        if self.session.run().evaluating().is_some() {
            // The pace's clock stops while an evaluation runs: the seconds it
            // takes are not owed as a burst of steps above the cap, and the
            // round it fell due in is still paid for.
            self.evaluating_since.get_or_insert_with(Instant::now);
            return None;
        }
        if let Some(t) = self.evaluating_since.take() {
            self.pace.0 = (self.pace.0 + t.elapsed()).min(Instant::now());
        }
        let allowed = self.pace.1 as f64 + cap * self.pace.0.elapsed().as_secs_f64();
        let ahead = steps as f64 - allowed;
        if ahead < -PACE_SLACK * cap {
            // Behind by more than the slack (a long round): no catching up
            // either, so that the rate shown never runs above the cap.
            self.pace = (Instant::now(), steps);
        }
        // Never more than a second: the caller waits on its channel meanwhile.
        (ahead > 0.0).then(|| Duration::from_secs_f64((ahead / cap).min(1.0)))
    }
    /// Handles the waiting requests; blocks a little when there is nothing to
    /// do (paused, or ahead of the pace) so an idle experiment costs nothing.
    fn take_requests(&mut self) -> Result<()> {
        let wait = if self.paused { Some(Duration::from_millis(200)) } else { self.ahead_of_pace() };
        let first = match wait {
            Some(d) => match self.rx.recv_timeout(d.min(Duration::from_millis(200))) {
                Ok(r) => Some(r),
                Err(RecvTimeoutError::Timeout) => None,
                Err(RecvTimeoutError::Disconnected) => Some(Request::Shutdown),
            },
            None => match self.rx.try_recv() {
                Ok(r) => Some(r),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => Some(Request::Shutdown),
            },
        };
        let mut next = first;
        while let Some(r) = next {
            self.handle(r)?;
            if self.shutdown || self.stop {
                break;
            }
            next = match self.rx.try_recv() {
                Ok(r) => Some(r),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => Some(Request::Shutdown),
            };
        }
        Ok(())
    }

    fn handle(&mut self, request: Request) -> Result<()> {
        let (action, reply) = match request {
            Request::Shutdown => {
                self.shutdown = true;
                return Ok(());
            }
            Request::Act(action, reply) => (action, reply),
            Request::Gait(reply) => {
                let _ = reply.send(self.session.run().learner().gait());
                return Ok(());
            }
        };
        let run = self.session.run();
        // A pause of a paused run (or a resume of a running one) changes
        // nothing, so it is answered but not logged.
        let idle = match &action {
            Action::Pause => self.paused && self.stepping.is_none(),
            Action::Resume => !self.paused && self.stepping.is_none(),
            _ => false,
        };
        if idle {
            let status = if self.paused { Status::Paused } else { Status::Running };
            let _ = reply.send(Ok(Landed { round: run.rounds(), step: run.steps(), status }));
            return Ok(());
        }
        let x = match self.session.land(action) {
            Ok(x) => x,
            Err(LandError::Refused(why)) => {
                let _ = reply.send(Err(why));
                return Ok(());
            }
            Err(LandError::Io(e)) => {
                let _ = reply.send(Err(format!("not landed: {e:#}")));
                return Ok(());
            }
        };
        let now = Instant::now();
        let steps = self.session.run().steps();
        match &x.action {
            Action::Pause => {
                self.paused = true;
                self.stepping = None;
            }
            Action::Resume => {
                self.paused = false;
                self.stepping = None;
                self.pace = (now, steps);
            }
            Action::Step { rounds } => {
                self.paused = *rounds == 0;
                self.stepping = (*rounds > 0).then_some(*rounds);
                self.pace = (now, steps);
            }
            Action::Stop => self.stop = true,
            Action::Speed { steps_per_s } => {
                self.speed = *steps_per_s;
                self.pace = (now, steps);
            }
            Action::Extend { .. }
            | Action::Modes { .. }
            | Action::Regions { .. }
            | Action::Iac { .. }
            | Action::Goals { .. }
            | Action::RemoveIsland { .. }
            | Action::Demonstrations { .. } => {}
        }
        let status = if self.stop {
            Status::Stopped
        } else if self.paused {
            Status::Paused
        } else {
            Status::Running
        };
        {
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            let p = &mut live.progress;
            p.status = status;
            p.speed = self.speed;
            p.stepping = self.stepping;
            let json = status_json(&live.progress);
            live.push_json(json);
            // New parameters change the leaves' interest window; redraw now.
            self.refresh(&mut live, true);
        }
        // The entry is on disk: answer, then save what a restart restores
        // (the pause, with the state it holds, and the pace).
        let _ = reply.send(Ok(Landed { round: x.round, step: x.step, status }));
        let saved = match x.action {
            Action::Pause => self.snapshot(),
            Action::Speed { .. } => self.session.checkpoint(self.paused, self.speed),
            _ => Ok(()),
        };
        if let Err(e) = saved {
            eprintln!("babble: experiment {}: checkpoint not written: {e:#}", self.exp.id);
        }
        Ok(())
    }

    /// Periodic work between rounds: the view, the rate, the checkpoint.
    fn housekeeping(&mut self) -> Result<()> {
        if self.viewed.elapsed() >= VIEW_EVERY {
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            let leaves = self.leaves_drawn.elapsed() >= LEAVES_EVERY;
            self.refresh(&mut live, leaves);
        }
        if self.snapshotted.elapsed() >= SNAPSHOT_EVERY {
            self.snapshot()?;
        } else if self.checkpointed.elapsed() >= CHECKPOINT_EVERY {
            self.checkpointed = Instant::now();
            self.session.checkpoint(self.paused, self.speed)?;
        }
        Ok(())
    }

    /// Writes a snapshot if the run moved since the last one, else the
    /// checkpoint (which writes nothing if nothing changed either).
    fn snapshot(&mut self) -> Result<()> {
        self.snapshotted = Instant::now();
        self.checkpointed = self.snapshotted;
        if self.session.changed_since_snapshot() {
            self.session.snapshot(self.paused, self.speed)?;
            Ok(())
        } else {
            self.session.checkpoint(self.paused, self.speed)
        }
    }

    /// Seconds the rate shown is measured over: half a second, or under a cap
    /// long enough for four of the longest rounds at the cap (at most 5 s).
    /// A round is taken at full speed and the pace then waits, so a shorter
    /// window could read a whole round's steps as a burst above the cap.
    fn rate_window(&self) -> f64 {
        match self.speed {
            Some(cap) => (4.0 * self.longest_round as f64 / cap).clamp(0.5, 5.0),
            None => 0.5,
        }
    }

    /// Refreshes the posture, the rate and (with `leaves`) the region leaves.
    fn refresh(&mut self, live: &mut Live, leaves: bool) {
        let now = Instant::now();
        self.viewed = now;
        let run = self.session.run();
        live.pose = Arc::from(serde_json::to_string(&run.learner().posture()).expect("finite posture"));
        let dt = now.duration_since(self.rate.0).as_secs_f64();
        if self.paused {
            live.progress.steps_per_s = 0.0;
            self.rate = (now, run.steps());
        } else if dt >= self.rate_window() {
            let steps = run.steps();
            live.progress.steps_per_s = (steps - self.rate.1) as f64 / dt;
            self.rate = (now, steps);
        }
        live.progress.step = run.steps();
        live.progress.budget = run.config().steps;
        live.progress.rounds = run.rounds();
        live.progress.evaluating = run.evaluating().map(|(done, total)| [done, total]);
        live.progress.modes = run.strategy().modes();
        live.progress.regions = run.strategy().regions().map(|t| t.params());
        live.progress.iac = run.strategy().iac().map(|i| i.params());
        live.progress.islands = island_views(run);
        if leaves {
            self.leaves_drawn = now;
            live.set_leaves(leaves_json(run));
        } else {
            live.version += 1;
        }
    }
}

/// The leaves the dashboard draws, with their interest as the engine
/// computes it: the goal-space tree's, or IAC's regions of SM(t) with their
/// learning progress. Motor-space trees (ACTUATOR-RIAC) are not drawn.
fn leaves_json(run: &Run) -> String {
    let leaves: Vec<Leaf> = if let Some(iac) = run.strategy().iac() {
        iac.leaves()
            .map(|(id, r)| Leaf { id, bounds: r.bounds.intervals().to_vec(), interest: iac.progress(id), samples: r.len(), created_at: r.created_at })
            .collect()
    } else if let Some(tree) = run.strategy().regions().filter(|_| run.config().strategy.is_goal_babbling()) {
        let leaf = |id| {
            let r = tree.region(id);
            Leaf { id, bounds: r.bounds.intervals().to_vec(), interest: r.interest(), samples: r.len(), created_at: r.created_at }
        };
        tree.leaves().iter().map(|&id| leaf(id)).collect()
    } else {
        Vec::new()
    };
    serde_json::to_string(&leaves).expect("leaves serialise")
}

/// The islands open now, for strategies that open them.
fn island_views(run: &Run) -> Option<Vec<IslandView>> {
    let zeta = run.strategy().regions().map_or(20, |t| t.params().zeta);
    run.strategy().islands().map(|i| i.views(zeta))
}

pub fn status_json(p: &Progress) -> String {
    let mut v = serde_json::to_value(p).expect("progress serialises");
    v["type"] = "status".into();
    v.to_string()
}
