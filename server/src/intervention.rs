//! The intervention log (`interventions.jsonl`): every change a person made to
//! an experiment while it ran, with the round it landed at.
//!
//! The engine's [`Run`] is decided by its config and seed; changes from
//! outside (new p1/p2/p3, a social-guidance goal) land between two rounds
//! ([`Run::round`]). So config + seed + this log decide a run exactly, and
//! a [`crate::session::Session`] can replay it: `babble replay` and a server
//! resuming after a restart both go through it.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};
use babble_engine::Run;
use babble_engine::goal_selection::ModeProbabilities;
use babble_engine::region_tree::RegionParams;
use babble_engine::strategy::IacParams;
use serde::{Deserialize, Serialize};

/// The log's file name in a run folder.
pub const FILE: &str = "interventions.jsonl";

/// One line of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intervention {
    /// Rounds done when the change landed: it acts from round `round + 1` on.
    pub round: u64,
    /// The learner's step count at that moment.
    pub step: u64,
    #[serde(flatten)]
    pub action: Action,
}

/// What a person did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "kebab-case")]
pub enum Action {
    Pause,
    Resume,
    /// Run this many rounds, then pause.
    Step {
        rounds: u64,
    },
    /// End the run here; its folder is finished as if the budget were spent.
    Stop,
    /// Raise the step budget by `steps`: a running run goes on longer, a
    /// finished one is continued from where it ended.
    Extend {
        steps: u64,
    },
    /// Cap the pace (micro-actions or experimentations per second); `None` = as fast as possible.
    Speed {
        steps_per_s: Option<f64>,
    },
    /// New goal-selection probabilities.
    Modes {
        modes: ModeProbabilities,
    },
    /// New region-tree parameters (g_max, ζ, candidate cuts).
    Regions {
        params: RegionParams,
    },
    /// New IAC parameters (ε, C1, τ, θ, candidates, split).
    Iac {
        params: IacParams,
    },
    /// Social-guidance goals, attempted next in this order; with `island`
    /// each opens an island of exploration around itself.
    Goals {
        goals: Vec<Vec<f64>>,
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        island: bool,
    },
    /// Close an island of exploration.
    RemoveIsland {
        island: u32,
    },
    /// Demonstrations: whole commands of the body (the arm's postures),
    /// done and mimicked next, in this order.
    Demonstrations {
        commands: Vec<Vec<f64>>,
    },
}

impl Action {
    /// Whether the action changes what the run computes. Pause, resume, step
    /// and speed only change *when* it computes, so a replay skips them.
    pub fn shapes_the_run(&self) -> bool {
        matches!(
            self,
            Action::Stop
                | Action::Extend { .. }
                | Action::Modes { .. }
                | Action::Regions { .. }
                | Action::Iac { .. }
                | Action::Goals { .. }
                | Action::RemoveIsland { .. }
                | Action::Demonstrations { .. }
        )
    }

    pub fn name(&self) -> &'static str {
        match self {
            Action::Pause => "pause",
            Action::Resume => "resume",
            Action::Step { .. } => "step",
            Action::Stop => "stop",
            Action::Extend { .. } => "extend",
            Action::Speed { .. } => "speed",
            Action::Modes { .. } => "modes",
            Action::Regions { .. } => "regions",
            Action::Iac { .. } => "iac",
            Action::Goals { .. } => "goals",
            Action::RemoveIsland { .. } => "remove-island",
            Action::Demonstrations { .. } => "demonstrations",
        }
    }
}

/// Whether `run` can take `action` now; the reason if not. [`apply`]
/// succeeds after it, so an action can be logged before it is applied.
pub fn check(run: &Run, action: &Action) -> Result<(), String> {
    let strategy = run.config().strategy.as_str();
    match action {
        Action::Modes { modes } => {
            if run.strategy().modes().is_none() {
                return Err(format!("{strategy} has no p1/p2/p3"));
            }
            modes.validate().map_err(|e| e.to_string())
        }
        Action::Regions { .. } if run.strategy().regions().is_none() => Err(format!("{strategy} has no region tree")),
        Action::Iac { .. } if run.strategy().iac().is_none() => Err(format!("{strategy} has no IAC parameters")),
        Action::Iac { params } => params.validate().map_err(|e| e.to_string()),
        Action::Goals { goals, island: false } => goals
            .iter()
            .enumerate()
            .try_for_each(|(i, g)| babble_engine::run::check_goal(run.learner().goal_space(), g).map_err(|e| format!("goals[{i}]: {e}"))),
        Action::Goals { goals, island: true } => {
            run.check_islands(goals.len()).map_err(|e| e.to_string())?;
            goals.iter().enumerate().try_for_each(|(i, g)| run.check_island(g).map_err(|e| format!("goals[{i}]: {e}")))
        }
        Action::RemoveIsland { island } => run.check_remove_island(*island).map_err(|e| e.to_string()),
        Action::Extend { steps } => run.check_extend(*steps).map_err(|e| e.to_string()),
        Action::Demonstrations { commands } => commands.iter().enumerate().try_for_each(|(i, c)| {
            babble_engine::run::check_goal(&run.learner().demonstration_space(), c)
                .map_err(|e| format!("commands[{i}]: {}", babble_engine::run::DemonstrationError::Command(e)))
        }),
        _ => Ok(()),
    }
}

/// Applies the part of `action` that belongs to the run itself (see
/// [`Action::shapes_the_run`]); the caller handles pause, stop and speed.
pub fn apply(run: &mut Run, action: &Action) -> Result<()> {
    match action {
        Action::Modes { modes } => run.set_modes(*modes)?,
        Action::Regions { params } => run.set_region_params(*params)?,
        Action::Iac { params } => run.set_iac_params(*params)?,
        Action::Goals { goals, island: false } => {
            for g in goals {
                run.inject_goal(g.clone())?;
            }
        }
        Action::Goals { goals, island: true } => {
            for g in goals {
                run.inject_island(g.clone())?;
            }
        }
        Action::RemoveIsland { island } => run.remove_island(*island)?,
        Action::Extend { steps } => run.extend(*steps)?,
        Action::Demonstrations { commands } => {
            for c in commands {
                run.demonstrate(c.clone())?;
            }
        }
        Action::Pause | Action::Resume | Action::Step { .. } | Action::Stop | Action::Speed { .. } => {}
    }
    Ok(())
}

/// The step budget of a run whose config gives `steps` and whose log is
/// `log`: the config's, raised by every extension landed.
pub fn budget(steps: u64, log: &[Intervention]) -> u64 {
    log.iter().fold(steps, |b, x| match x.action {
        Action::Extend { steps } => b.saturating_add(steps),
        _ => b,
    })
}

/// Reads a log; a missing file is an empty log. A torn last line (the writer
/// was killed mid-line) is dropped, any other bad line is an error.
pub fn read(path: &Path) -> Result<Vec<Intervention>> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("opening {}", path.display())),
    };
    let lines: Vec<String> = BufReader::new(file).lines().collect::<std::io::Result<_>>()?;
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Intervention>(line) {
            Ok(x) => out.push(x),
            Err(_) if i + 1 == lines.len() => break,
            Err(e) => bail!("{} line {}: {e}", path.display(), i + 1),
        }
    }
    if let Some(w) = out.windows(2).find(|w| w[1].round < w[0].round) {
        bail!("{}: rounds go back from {} to {}", path.display(), w[0].round, w[1].round);
    }
    Ok(out)
}

/// Appends to a log, one synced line per intervention: they are rare, and
/// each must survive a crash right after it is acknowledged.
pub struct LogWriter {
    file: File,
}

impl LogWriter {
    /// Starts an empty log at `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let file = OpenOptions::new().create(true).write(true).truncate(true).open(path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self { file })
    }

    /// Goes on appending to the log at `path` (created if missing); what it
    /// holds is kept as it is.
    pub fn append(path: &Path) -> Result<Self> {
        let file = OpenOptions::new().create(true).append(true).open(path).with_context(|| format!("opening {}", path.display()))?;
        Ok(Self { file })
    }

    /// Appends `x` and syncs it to disk. On failure the log is cut back to
    /// what it held, so that no torn line is left between two whole ones.
    pub fn append_entry(&mut self, x: &Intervention) -> Result<()> {
        let mut line = serde_json::to_vec(x)?;
        line.push(b'\n');
        let before = self.file.metadata().context("reading the log's length")?.len();
        let written = self.file.write_all(&line).and_then(|()| self.file.sync_data());
        if let Err(e) = written {
            let _ = self.file.set_len(before);
            return Err(e).context("appending to interventions.jsonl");
        }
        Ok(())
    }
}

/// How a replay ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The budget is spent.
    Finished,
    /// A logged stop.
    Stopped,
    /// The round asked for was reached with the run still going.
    Reached,
}
