//! The server's shared state, in one place: the experiments it hosts and the
//! settings it was started with.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};

use anyhow::{Context, Result};
use axum::http::StatusCode;
use babble_engine::{Config, Run};
use serde::Deserialize;
use utoipa::ToSchema;

use super::error::ApiError;
use super::experiment::{Experiment, Landed, Start, lock};
use super::live::{Progress, Status};
use crate::assets;
use crate::intervention::{self, Action};
use crate::run_folder::{RunFolder, file};
use crate::session::{self, Options, Session};

pub struct Settings {
    pub assets: PathBuf,
    /// Where run folders go (and are found again after a restart).
    pub runs: PathBuf,
    /// Required on state-changing requests when set (see `--bind`).
    pub token: Option<String>,
    /// Experiments that may run (or be paused) at once.
    pub max_live: usize,
    /// Where recordings stream besides their files.
    pub rerun: crate::recording::Sinks,
    /// The Rerun web viewer's URL, connected to the recordings, if served.
    pub rerun_viewer: Option<String>,
    /// The host names requests may be addressed to.
    pub hosts: super::Hosts,
    /// Reads of run data need the token too (a non-loopback bind).
    pub guard_reads: bool,
}

pub struct State {
    pub settings: Settings,
    experiments: RwLock<BTreeMap<String, Arc<Experiment>>>,
    /// Turns true when the server is going down; streams watch it to close.
    pub closing: tokio::sync::watch::Sender<bool>,
    /// The quadruped's teacher, read from the assets at its first use.
    quadruped_teacher: std::sync::OnceLock<Result<Arc<babble_engine::social::teacher::SynergyLibrary>, String>>,
}

pub type AppState = Arc<State>;

/// `POST /api/experiments`.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateRequest {
    /// A preset name from `GET /api/presets`.
    pub preset: String,
    /// Random seed (default 1).
    pub seed: Option<u64>,
    /// Config fields to override: dotted keys or nested objects,
    /// e.g. `{"steps": 50000, "modes": {"p1": 0.5, "p2": 0.3, "p3": 0.2}}`.
    #[schema(value_type = Option<Object>)]
    pub overrides: Option<serde_json::Map<String, serde_json::Value>>,
    /// Pace cap in steps per second; absent or null: as fast as possible.
    pub speed: Option<f64>,
    /// Create it paused.
    #[serde(default)]
    pub paused: bool,
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && s.len() <= 100 && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

/// The slowest and fastest pace caps, in steps per second: below one step
/// in ten seconds a run looks dead; above a billion the cap caps nothing.
pub const SPEED_RANGE: (f64, f64) = (0.1, 1e9);

pub fn check_speed(speed: Option<f64>, field: &str) -> Result<(), ApiError> {
    let (lo, hi) = SPEED_RANGE;
    match speed {
        Some(s) if !(s.is_finite() && (lo..=hi).contains(&s)) => {
            Err(ApiError::invalid(field, format!("{s} must be a number in [{lo}, {hi}] (or null for no cap)")))
        }
        _ => Ok(()),
    }
}

impl State {
    pub fn new(settings: Settings) -> Self {
        Self { settings, experiments: RwLock::new(BTreeMap::new()), closing: tokio::sync::watch::Sender::new(false), quadruped_teacher: Default::default() }
    }

    /// The quadruped's teacher library, or why there is none.
    pub fn quadruped_teacher(&self) -> Result<Arc<babble_engine::social::teacher::SynergyLibrary>, String> {
        self.quadruped_teacher.get_or_init(|| assets::quadruped_library(&self.settings.assets).map(Arc::new).map_err(|e| format!("{e:#}"))).clone()
    }

    pub fn list(&self) -> Vec<Arc<Experiment>> {
        self.experiments.read().unwrap_or_else(|p| p.into_inner()).values().cloned().collect()
    }

    pub fn get(&self, id: &str) -> Result<Arc<Experiment>, ApiError> {
        self.experiments.read().unwrap_or_else(|p| p.into_inner()).get(id).cloned().ok_or_else(|| ApiError::not_found(format!("no experiment `{id}`")))
    }

    fn live_count(&self) -> usize {
        self.list().iter().filter(|e| e.status().is_live()).count()
    }

    fn check_room(&self) -> Result<(), ApiError> {
        let max = self.settings.max_live;
        if self.live_count() >= max {
            return Err(ApiError::field(
                StatusCode::TOO_MANY_REQUESTS,
                "experiments",
                format!("{max} experiments are running or paused already (the server's --max-experiments); stop one first"),
            ));
        }
        Ok(())
    }

    /// Creates an experiment from a preset and starts it.
    pub fn create(&self, req: CreateRequest) -> Result<Arc<Experiment>, ApiError> {
        if !valid_name(&req.preset) {
            return Err(ApiError::invalid("preset", "a preset name is letters, digits, - and _"));
        }
        check_speed(req.speed, "speed")?;
        self.check_room()?;
        let a = &self.settings.assets;
        let mut table = assets::preset_table(a, &req.preset).map_err(|e| ApiError::invalid("preset", format!("{e:#}")))?;
        table.insert("seed".into(), toml::Value::Integer(req.seed.unwrap_or(1).min(i64::MAX as u64) as i64));
        if let Some(o) = &req.overrides {
            assets::apply_json_overrides(&mut table, o)?;
        }
        let config = assets::to_config(table).map_err(|e| if req.overrides.is_some() { e.within("overrides") } else { e })?;
        let goals = assets::test_goals(a, &config.evaluation.test_goals).map_err(|e| ApiError::invalid("overrides.evaluation.test_goals", format!("{e:#}")))?;
        // Checked before a folder is made for it.
        Run::new(config.clone(), goals.clone())?;
        let (id, dir) = self.new_folder(&format!("{}-s{}", req.preset, config.seed))?;
        let options = Options { id: id.clone(), recording: Some(self.settings.rerun.clone()) };
        // The checkpoint holds the pause and the pace cap asked for: on disk
        // before the answer, so that a run killed before its first periodic
        // checkpoint resumes as it was created, not at full speed.
        let session = Session::create(RunFolder::new(&dir), config.clone(), goals, &options)
            .and_then(|mut s| s.checkpoint(req.paused, req.speed).map(|()| s))
            .map_err(|e| {
                let _ = std::fs::remove_dir_all(&dir);
                ApiError::internal(e)
            })?;
        let progress = Progress::new(Status::Paused, config.steps);
        let exp = Arc::new(Experiment::new(id.clone(), dir, req.preset, config, progress));
        exp.spawn(Start::New { session: Box::new(session), paused: req.paused, speed: req.speed })?;
        self.experiments.write().unwrap_or_else(|p| p.into_inner()).insert(id, Arc::clone(&exp));
        Ok(exp)
    }

    /// A new run folder under `runs/`: `base`, or `base-2`, `base-3`… if taken.
    fn new_folder(&self, base: &str) -> Result<(String, PathBuf), ApiError> {
        let map = self.experiments.read().unwrap_or_else(|p| p.into_inner());
        for n in 1.. {
            let id = if n == 1 { base.to_owned() } else { format!("{base}-{n}") };
            let dir = self.settings.runs.join(&id);
            if !map.contains_key(&id) && !dir.exists() {
                std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display())).map_err(ApiError::internal)?;
                return Ok((id, dir));
            }
        }
        unreachable!("some suffix is free")
    }

    /// Finds the run folders of earlier sessions: finished ones are listed as
    /// they ended, unfinished ones as interrupted (resumable).
    pub fn restore(&self) -> Result<usize> {
        let runs = &self.settings.runs;
        if !runs.is_dir() {
            return Ok(0);
        }
        let mut found = 0;
        let mut entries: Vec<_> = std::fs::read_dir(runs)?.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        entries.sort();
        for dir in entries {
            let Some(id) = dir.file_name().and_then(|n| n.to_str()).map(str::to_owned) else { continue };
            if !valid_name(&id) || !RunFolder::new(&dir).holds_run() {
                continue;
            }
            match load_folder(&id, &dir) {
                Ok(exp) => {
                    self.experiments.write().unwrap_or_else(|p| p.into_inner()).insert(id, Arc::new(exp));
                    found += 1;
                }
                Err(e) => eprintln!("babble: skipping {}: {e:#}", dir.display()),
            }
        }
        Ok(found)
    }

    /// Continues an unfinished experiment (interrupted by a restart, or
    /// failed) from its folder, on its thread: it runs once it has caught up.
    pub fn resume_interrupted(&self, exp: &Arc<Experiment>) -> Result<(), ApiError> {
        self.check_room()?;
        if lock(&exp.summary).is_some() {
            return Err(ApiError::conflict(format!("experiment {} is finished: its folder is complete", exp.id)));
        }
        let goals =
            assets::test_goals(&self.settings.assets, &exp.config.evaluation.test_goals).map_err(|e| ApiError::conflict(format!("cannot resume: {e:#}")))?;
        // A person asked to resume: it runs once it has caught up, whatever
        // the checkpoint says.
        let path = RunFolder::new(&exp.dir).path(file::CHECKPOINT);
        if let Some(mut c) = session::read_checkpoint(&path).map_err(|e| ApiError::conflict(format!("cannot resume: {e:#}")))?
            && c.paused
        {
            c.paused = false;
            session::write_atomic(&path, &serde_json::to_vec_pretty(&c).map_err(ApiError::internal)?)
                .map_err(|e| ApiError::conflict(format!("cannot resume: {e:#}")))?;
        }
        let options = Options { id: exp.id.clone(), recording: Some(self.settings.rerun.clone()) };
        exp.spawn(Start::Resume { goals, options })?;
        Ok(())
    }

    /// Gives `steps` more steps to an experiment that finished its budget:
    /// its thread replays it to its end (from the snapshot it kept) and
    /// lands the extension, then runs on (or waits, `paused`). Answers once
    /// the extension is on disk.
    pub async fn continue_finished(&self, exp: &Arc<Experiment>, steps: u64, paused: bool) -> Result<Landed, ApiError> {
        self.check_room()?;
        babble_engine::run::check_extend(exp.progress().budget, steps).map_err(|e| ApiError::invalid("steps", e.to_string()))?;
        let goals =
            assets::test_goals(&self.settings.assets, &exp.config.evaluation.test_goals).map_err(|e| ApiError::conflict(format!("cannot continue: {e:#}")))?;
        let options = Options { id: exp.id.clone(), recording: Some(self.settings.rerun.clone()) };
        let (reply, answer) = tokio::sync::oneshot::channel();
        {
            // Checked and claimed at once: of two continuations sent together, one runs.
            let mut live = lock(&exp.live);
            if live.progress.status != Status::Finished {
                return Err(ApiError::conflict(format!("experiment {} is {}, no longer finished", exp.id, super::api::enum_str(&live.progress.status))));
            }
            live.progress.status = Status::Resuming;
        }
        let summary = lock(&exp.summary).take();
        if let Err(e) = exp.spawn(Start::Continue { goals, options, steps, paused, reply }) {
            *lock(&exp.summary) = summary;
            lock(&exp.live).progress.status = Status::Finished;
            return Err(e.into());
        }
        match answer.await {
            Ok(Ok(landed)) => Ok(landed),
            Ok(Err(why)) => Err(ApiError::internal(anyhow::anyhow!("not continued: {why}"))),
            Err(_) => Err(ApiError::internal(anyhow::anyhow!("experiment {} ended before it was continued", exp.id))),
        }
    }

    /// Forgets an experiment and deletes its run folder.
    pub fn delete(&self, id: &str) -> Result<(), ApiError> {
        let exp = self.experiments.write().unwrap_or_else(|p| p.into_inner()).remove(id).ok_or_else(|| ApiError::not_found(format!("no experiment `{id}`")))?;
        exp.shut_down();
        std::fs::remove_dir_all(&exp.dir).with_context(|| format!("removing {}", exp.dir.display())).map_err(ApiError::internal)
    }

    /// Checkpoints every live experiment and stops its thread.
    pub fn shut_down(&self) {
        for e in self.list() {
            e.shut_down();
        }
    }
}

/// An experiment as its folder left it.
fn load_folder(id: &str, dir: &Path) -> Result<Experiment> {
    let folder = RunFolder::new(dir);
    let config: Config = folder.read_config()?;
    let log = intervention::read(&folder.path(file::INTERVENTIONS))?;
    let summary = folder.read_summary()?;
    let checkpoint = session::read_checkpoint(&folder.path(file::CHECKPOINT))?;
    let mut progress = Progress::new(Status::Interrupted, intervention::budget(config.steps, &log));
    if let Some(s) = &summary {
        progress.status = if log.last().is_some_and(|x| x.action == Action::Stop) { Status::Stopped } else { Status::Finished };
        progress.step = s.steps;
    } else if let Some(c) = checkpoint {
        progress.step = c.step;
        progress.rounds = c.round;
        progress.speed = c.speed;
    }
    progress.modes = Some(config.modes).filter(|_| config.strategy.is_goal_babbling());
    let preset = config.name.clone();
    let exp = Experiment::new(id.to_owned(), dir.to_path_buf(), preset, config, progress);
    // What the dashboard draws; a folder it cannot read is still listed.
    if let Err(e) = super::history::load(dir, &log, Some(&exp.config), &mut lock(&exp.live)) {
        eprintln!("babble: {}: drawing only part of it: {e:#}", dir.display());
    }
    *lock(&exp.log) = log;
    *lock(&exp.summary) = summary;
    Ok(exp)
}
