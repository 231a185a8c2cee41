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
use super::experiment::{CHECKPOINT, Checkpoint, Experiment, Start, lock};
use super::live::{Progress, Status};
use crate::assets;
use crate::intervention::{self, Action, LogWriter};
use crate::recording::Recorder;
use crate::run_folder::{self, RunWriter, Summary};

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
}

pub struct State {
    pub settings: Settings,
    experiments: RwLock<BTreeMap<String, Arc<Experiment>>>,
    /// Turns true when the server is going down; streams watch it to close.
    pub closing: tokio::sync::watch::Sender<bool>,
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

pub fn check_speed(speed: Option<f64>, field: &str) -> Result<(), ApiError> {
    match speed {
        Some(s) if !(s.is_finite() && s > 0.0) => {
            Err(ApiError::invalid(field, format!("{s} must be a number > 0 (or null for no cap)")))
        }
        _ => Ok(()),
    }
}

impl State {
    pub fn new(settings: Settings) -> Self {
        Self { settings, experiments: RwLock::new(BTreeMap::new()), closing: tokio::sync::watch::Sender::new(false) }
    }

    pub fn list(&self) -> Vec<Arc<Experiment>> {
        self.experiments.read().unwrap_or_else(|p| p.into_inner()).values().cloned().collect()
    }

    pub fn get(&self, id: &str) -> Result<Arc<Experiment>, ApiError> {
        self.experiments
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()
            .ok_or_else(|| ApiError::not_found(format!("no experiment `{id}`")))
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
            assets::apply_json_overrides(&mut table, o).map_err(|e| ApiError::invalid(e.field, e.message))?;
        }
        let config = assets::to_config(table).map_err(|e| {
            let field = if req.overrides.is_some() { format!("overrides.{}", e.field) } else { e.field };
            ApiError::invalid(field, e.message)
        })?;
        let goals = assets::test_goals(a, &config.evaluation.test_goals)
            .map_err(|e| ApiError::invalid("overrides.evaluation.test_goals", format!("{e:#}")))?;
        let (id, dir) = self.new_folder(&format!("{}-s{}", req.preset, config.seed))?;
        let run = Run::new(config.clone(), goals).map_err(|e| ApiError::invalid(e.field, e.message))?;
        let writer = RunWriter::create(&dir, &config)?;
        let log = LogWriter::create(&dir.join(intervention::FILE))?;
        let recorder = Recorder::create(&dir, &id, &run, &self.settings.rerun)?;
        let exp = Arc::new(Experiment::new(id.clone(), dir, req.preset, config, Progress::new(Status::Paused)));
        exp.spawn(Start { run, writer, log, recorder, replay: None, paused: req.paused, speed: req.speed })?;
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
                std::fs::create_dir_all(&dir)
                    .with_context(|| format!("creating {}", dir.display()))
                    .map_err(ApiError::internal)?;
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
            if !valid_name(&id) || !dir.join("config.toml").is_file() {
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

    /// Continues an interrupted experiment: replays its config and log to its
    /// checkpoint (rewriting its folder as it was), then goes on live.
    pub fn resume_interrupted(&self, exp: &Arc<Experiment>) -> Result<(), ApiError> {
        self.check_room()?;
        let dir = &exp.dir;
        let log = intervention::read(&dir.join(intervention::FILE)).map_err(ApiError::internal)?;
        let mut checkpoint = read_checkpoint(dir)
            .map_err(ApiError::internal)?
            .unwrap_or(Checkpoint { round: log.last().map_or(0, |x| x.round), step: 0, paused: false });
        // A person asked to resume: it runs once it has caught up.
        checkpoint.paused = false;
        let goals = assets::test_goals(&self.settings.assets, &exp.config.evaluation.test_goals)
            .map_err(|e| ApiError::conflict(format!("cannot resume: {e:#}")))?;
        let run = Run::new(exp.config.clone(), goals).map_err(|e| ApiError::invalid(e.field, e.message))?;
        run_folder::prepare(dir, true).map_err(ApiError::internal)?;
        // The journal rebuilt from the files gives way to the replay's own events.
        lock(&exp.live).reset();
        let writer = RunWriter::create(dir, &exp.config)?;
        let log_writer = LogWriter::create(&dir.join(intervention::FILE))?;
        let recorder = Recorder::create(dir, &exp.id, &run, &self.settings.rerun)?;
        let speed = log.iter().rev().find_map(|x| match x.action {
            Action::Speed { steps_per_s } => Some(steps_per_s),
            _ => None,
        });
        exp.spawn(Start {
            run,
            writer,
            log: log_writer,
            recorder,
            replay: Some((log, checkpoint)),
            paused: checkpoint.paused,
            speed: speed.flatten(),
        })?;
        Ok(())
    }

    /// Forgets an experiment and deletes its run folder.
    pub fn delete(&self, id: &str) -> Result<(), ApiError> {
        let exp = self
            .experiments
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id)
            .ok_or_else(|| ApiError::not_found(format!("no experiment `{id}`")))?;
        exp.shut_down();
        std::fs::remove_dir_all(&exp.dir)
            .with_context(|| format!("removing {}", exp.dir.display()))
            .map_err(ApiError::internal)
    }

    /// Checkpoints every live experiment and stops its thread.
    pub fn shut_down(&self) {
        for e in self.list() {
            e.shut_down();
        }
    }
}

fn read_checkpoint(dir: &Path) -> Result<Option<Checkpoint>> {
    let path = dir.join(CHECKPOINT);
    match std::fs::read(&path) {
        Ok(bytes) => Ok(Some(serde_json::from_slice(&bytes).with_context(|| format!("reading {}", path.display()))?)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

/// An experiment as its folder left it.
fn load_folder(id: &str, dir: &Path) -> Result<Experiment> {
    let text = std::fs::read_to_string(dir.join("config.toml"))?;
    let config: Config = assets::to_config(text.parse().context("parsing config.toml")?)?;
    let log = intervention::read(&dir.join(intervention::FILE))?;
    let summary: Option<Summary> = match std::fs::read(dir.join("summary.json")) {
        Ok(b) => Some(serde_json::from_slice(&b).context("reading summary.json")?),
        Err(_) => None,
    };
    let checkpoint = read_checkpoint(dir)?;
    let mut progress = Progress::new(Status::Interrupted);
    if let Some(s) = &summary {
        progress.status =
            if log.last().is_some_and(|x| x.action == Action::Stop) { Status::Stopped } else { Status::Finished };
        progress.step = s.steps;
    } else if let Some(c) = checkpoint {
        progress.step = c.step;
        progress.rounds = c.round;
    }
    progress.modes = Some(config.modes).filter(|_| config.strategy.is_goal_babbling());
    let preset = config.name.clone();
    let goal_tree = config.strategy.is_goal_babbling();
    let exp = Experiment::new(id.to_owned(), dir.to_path_buf(), preset, config, progress);
    // What the dashboard draws; a folder it cannot read is still listed.
    if let Err(e) = super::history::load(dir, &log, goal_tree, &mut lock(&exp.live)) {
        eprintln!("babble: {}: drawing only part of it: {e:#}", dir.display());
    }
    *lock(&exp.log) = log;
    *lock(&exp.summary) = summary;
    Ok(exp)
}
