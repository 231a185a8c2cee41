//! One hosted experiment: a run on its own thread, steered through a channel,
//! seen through a shared [`Live`].
//!
//! The thread owns the [`Run`] and its folder. Between two rounds it takes the
//! requests waiting in its channel, lands each at that round (and logs it),
//! then runs the next round unless paused or ahead of its pace. It never
//! waits on a viewer: it only appends to the journal, under a lock it holds
//! for microseconds.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use babble_engine::space::Bounds;
use babble_engine::{Config, Event, Run};
use serde::{Deserialize, Serialize};
use tokio::sync::oneshot;
use utoipa::ToSchema;

use super::error::ApiError;
use super::live::{Leaf, Live, Progress, Status};
use crate::intervention::{self, Action, End, Intervention, LogWriter};
use crate::recording::Recorder;
use crate::run_folder::{RunWriter, Summary};

/// How often the thread writes `checkpoint.json` (and flushes its CSVs) while running.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(2);
/// How often the leaves (with their interest) and the posture are refreshed for viewers.
const VIEW_EVERY: Duration = Duration::from_millis(50);
const LEAVES_EVERY: Duration = Duration::from_millis(250);

/// `checkpoint.json`: where an unfinished run had got to. With config.toml and
/// the intervention log it is enough to continue the run after a restart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub round: u64,
    pub step: u64,
    pub paused: bool,
}

pub const CHECKPOINT: &str = "checkpoint.json";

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
pub struct Start {
    pub run: Run,
    pub writer: RunWriter,
    pub log: LogWriter,
    pub recorder: Recorder,
    /// For a resumed run: the old log and the checkpoint to fast-forward to.
    pub replay: Option<(Vec<Intervention>, Checkpoint)>,
    pub paused: bool,
    pub speed: Option<f64>,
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
        let status = if start.replay.is_some() {
            Status::Resuming
        } else if start.paused {
            Status::Paused
        } else {
            Status::Running
        };
        {
            let mut live = lock(&self.live);
            live.progress.status = status;
            live.progress.speed = start.speed;
            live.progress.modes = start.run.strategy().modes();
            live.progress.regions = start.run.strategy().regions().map(|t| t.params());
            live.version += 1;
        }
        let handle = std::thread::Builder::new()
            .name(format!("experiment {}", self.id))
            .spawn(move || Worker::new(exp, start, rx).main())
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

struct Worker {
    exp: Arc<Experiment>,
    run: Run,
    writer: Option<RunWriter>,
    log: LogWriter,
    recorder: Option<Recorder>,
    rx: Receiver<Request>,
    replay: Option<(Vec<Intervention>, Checkpoint)>,
    paused: bool,
    stepping: Option<u64>,
    speed: Option<f64>,
    /// Origin of the pace: the cap allows `speed · (now − t)` steps past `steps`.
    pace: (Instant, u64),
    rate: (Instant, u64),
    checkpointed: Instant,
    viewed: Instant,
    leaves_drawn: Instant,
    events: Vec<Event>,
    stop: bool,
    shutdown: bool,
}


impl Worker {
    fn new(exp: Arc<Experiment>, s: Start, rx: Receiver<Request>) -> Self {
        let now = Instant::now();
        let steps = s.run.steps();
        Self {
            exp,
            run: s.run,
            writer: Some(s.writer),
            log: s.log,
            recorder: Some(s.recorder),
            rx,
            replay: s.replay,
            paused: s.paused,
            stepping: None,
            speed: s.speed,
            pace: (now, steps),
            rate: (now, steps),
            checkpointed: now,
            viewed: now - VIEW_EVERY,
            leaves_drawn: now - LEAVES_EVERY,
            events: Vec::new(),
            stop: false,
            shutdown: false,
        }
    }

    fn main(mut self) {
        let end = self.fast_forward().and_then(|over| match over {
            Some(status) => Ok(status),
            None => self.steer(),
        });
        let exp = Arc::clone(&self.exp);
        let outcome = end.and_then(|status| {
            if let Some(r) = self.recorder.take() {
                r.finish()?;
            }
            if status.is_over() {
                let summary = self.writer.take().expect("finished once").finish(&self.run)?;
                let _ = std::fs::remove_file(exp.dir.join(CHECKPOINT));
                *lock(&exp.summary) = Some(summary);
            } else {
                self.checkpoint()?;
            }
            Ok(status)
        });
        let mut live = lock(&exp.live);
        match outcome {
            Ok(status) => live.progress.status = status,
            Err(e) => {
                live.progress.status = Status::Failed;
                live.progress.error = Some(format!("{e:#}"));
            }
        }
        self.refresh(&mut live, true);
        let json = status_json(&live.progress);
        live.push_json(json);
        drop(live);
        // Requests sent from now on fail at once rather than wait.
        lock(&exp.control).take();
    }

    /// For a resumed run: replays config + log to the checkpoint, rewriting
    /// the folder exactly as it was. Returns the status if the run ended there.
    fn fast_forward(&mut self) -> Result<Option<Status>> {
        let Some((log, at)) = self.replay.take() else { return Ok(None) };
        let writer = self.writer.as_mut().expect("writer until finished");
        // Both callbacks record; they never run at the same time.
        let recorder = std::cell::RefCell::new(self.recorder.as_mut().expect("recorder until finished"));
        let live = Arc::clone(&self.exp.live);
        let end = intervention::drive(
            &mut self.run,
            &log,
            Some(at.round),
            &mut self.log,
            |run, events| {
                let mut l = lock(&live);
                for e in events {
                    writer.record(e)?;
                    l.push_event(e);
                }
                drop(l);
                recorder.borrow_mut().round(run, events)
            },
            |x| recorder.borrow().intervention(x),
        )?;
        let applied: Vec<Intervention> = log.into_iter().take_while(|x| x.round <= self.run.rounds()).collect();
        *lock(&self.exp.log) = applied;
        self.paused = at.paused;
        self.pace = (Instant::now(), self.run.steps());
        Ok(match end {
            End::Reached => None,
            End::Stopped => Some(Status::Stopped),
            End::Finished => Some(Status::Finished),
        })
    }

    /// The live loop; returns the status the experiment ends in.
    fn steer(&mut self) -> Result<Status> {
        {
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            live.progress.status = if self.paused { Status::Paused } else { Status::Running };
            self.refresh(&mut live, true);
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
            self.events.clear();
            if !self.run.round(&mut self.events) {
                return Ok(Status::Finished);
            }
            let writer = self.writer.as_mut().expect("writer until finished");
            for e in &self.events {
                writer.record(e)?;
            }
            if let Some(r) = self.recorder.as_mut() {
                r.round(&self.run, &self.events)?;
            }
            let shared = Arc::clone(&self.exp.live);
            let mut live = lock(&shared);
            for e in &self.events {
                live.push_event(e);
            }
            live.progress.step = self.run.steps();
            live.progress.rounds = self.run.rounds();
            live.version += 1;
            if let Some(n) = self.stepping.as_mut() {
                *n -= 1;
                live.progress.stepping = Some(*n);
                if *n == 0 {
                    self.stepping = None;
                    self.paused = true;
                    live.progress.stepping = None;
                    live.progress.status = Status::Paused;
                    let json = status_json(&live.progress);
                    live.push_json(json);
                    drop(live);
                    // Paused: the folder on disk shows everything so far.
                    self.checkpoint()?;
                }
            }
        }
    }

    /// Seconds to wait before the pace cap allows the next round.
    fn ahead_of_pace(&self) -> Option<Duration> {
        let cap = self.speed?;
        let allowed = self.pace.1 as f64 + cap * self.pace.0.elapsed().as_secs_f64();
        let ahead = self.run.steps() as f64 - allowed;
        (ahead > 0.0).then(|| Duration::from_secs_f64(ahead / cap))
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
                let _ = reply.send(self.run.learner().gait());
                return Ok(());
            }
        };
        if let Err(e) = intervention::apply(&mut self.run, &action) {
            let _ = reply.send(Err(format!("{e:#}")));
            return Ok(());
        }
        let now = Instant::now();
        match &action {
            Action::Pause => {
                self.paused = true;
                self.stepping = None;
            }
            Action::Resume => {
                self.paused = false;
                self.stepping = None;
                self.pace = (now, self.run.steps());
            }
            Action::Step { rounds } => {
                self.paused = *rounds == 0;
                self.stepping = (*rounds > 0).then_some(*rounds);
                self.pace = (now, self.run.steps());
            }
            Action::Stop => self.stop = true,
            Action::Speed { steps_per_s } => {
                self.speed = *steps_per_s;
                self.pace = (now, self.run.steps());
            }
            Action::Modes { .. } | Action::Regions { .. } | Action::Goals { .. } => {}
        }
        let x = Intervention { round: self.run.rounds(), step: self.run.steps(), action };
        self.log.append(&x)?;
        if let Some(r) = self.recorder.as_ref() {
            r.intervention(&x)?;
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
            p.modes = self.run.strategy().modes();
            p.regions = self.run.strategy().regions().map(|t| t.params());
            let mut entry = serde_json::to_value(&x)?;
            entry["type"] = "intervention".into();
            live.push_json(entry.to_string());
            let json = status_json(&live.progress);
            live.push_json(json);
            // New parameters change the leaves' interest window; redraw now.
            self.refresh(&mut live, true);
        }
        lock(&self.exp.log).push(x.clone());
        if matches!(x.action, Action::Pause) {
            self.checkpoint()?;
        }
        let _ = reply.send(Ok(Landed { round: x.round, step: x.step, status }));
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
        if self.checkpointed.elapsed() >= CHECKPOINT_EVERY {
            self.checkpoint()?;
        }
        Ok(())
    }

    /// Refreshes the posture, the rate and (with `leaves`) the region leaves.
    fn refresh(&mut self, live: &mut Live, leaves: bool) {
        let now = Instant::now();
        self.viewed = now;
        live.pose = Arc::from(serde_json::to_string(&self.run.learner().posture()).expect("finite posture"));
        let dt = now.duration_since(self.rate.0).as_secs_f64();
        if dt >= 0.5 {
            let steps = self.run.steps();
            live.progress.steps_per_s = (steps - self.rate.1) as f64 / dt;
            self.rate = (now, steps);
        } else if self.paused {
            live.progress.steps_per_s = 0.0;
        }
        live.progress.step = self.run.steps();
        live.progress.rounds = self.run.rounds();
        live.progress.modes = self.run.strategy().modes();
        live.progress.regions = self.run.strategy().regions().map(|t| t.params());
        if leaves {
            self.leaves_drawn = now;
            live.set_leaves(leaves_json(&self.run));
        } else {
            live.version += 1;
        }
    }

    fn checkpoint(&mut self) -> Result<()> {
        self.checkpointed = Instant::now();
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        let c = Checkpoint { round: self.run.rounds(), step: self.run.steps(), paused: self.paused };
        write_atomic(&self.exp.dir.join(CHECKPOINT), &serde_json::to_vec_pretty(&c)?)
    }
}

/// The leaves of the goal-space tree with their interest, as the engine
/// computes it. Motor-space trees (ACTUATOR-RIAC) are not drawn in S'.
fn leaves_json(run: &Run) -> String {
    let Some(tree) = run.strategy().regions().filter(|_| run.config().strategy.is_goal_babbling()) else {
        return "[]".to_owned();
    };
    let leaves: Vec<Leaf> = tree
        .leaves()
        .iter()
        .map(|&id| {
            let r = tree.region(id);
            Leaf {
                id,
                bounds: r.bounds.intervals().to_vec(),
                interest: r.interest(),
                samples: r.len(),
                created_at: r.created_at,
            }
        })
        .collect();
    serde_json::to_string(&leaves).expect("leaves serialise")
}

pub fn status_json(p: &Progress) -> String {
    let mut v = serde_json::to_value(p).expect("progress serialises");
    v["type"] = "status".into();
    v.to_string()
}

/// Writes through a temporary file and a rename, so a crash leaves the old
/// file or the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {}", tmp.display()))
}
