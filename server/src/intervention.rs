//! The intervention log (`interventions.jsonl`): every change a person made to
//! an experiment while it ran, with the round it landed at.
//!
//! The engine's [`Run`] is decided by its config and seed; changes from
//! outside (new p1/p2/p3, a social-guidance goal) land between two rounds
//! ([`Run::round`]). So config + seed + this log decide a run exactly, and
//! [`drive`] can replay it: `babble replay` and a server resuming after a
//! restart both go through it.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use anyhow::{Context, Result, bail};
use babble_engine::goal_selection::ModeProbabilities;
use babble_engine::region_tree::RegionParams;
use babble_engine::{Event, Run};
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
    Step { rounds: u64 },
    /// End the run here; its folder is finished as if the budget were spent.
    Stop,
    /// Cap the pace (micro-actions or experimentations per second); `None` = as fast as possible.
    Speed { steps_per_s: Option<f64> },
    /// New goal-selection probabilities.
    Modes { modes: ModeProbabilities },
    /// New region-tree parameters (g_max, ζ, candidate cuts).
    Regions { params: RegionParams },
    /// Social-guidance goals, attempted next in this order.
    Goals { goals: Vec<Vec<f64>> },
}

impl Action {
    /// Whether the action changes what the run computes. Pause, resume, step
    /// and speed only change *when* it computes, so a replay skips them.
    pub fn shapes_the_run(&self) -> bool {
        matches!(self, Action::Stop | Action::Modes { .. } | Action::Regions { .. } | Action::Goals { .. })
    }

    pub fn name(&self) -> &'static str {
        match self {
            Action::Pause => "pause",
            Action::Resume => "resume",
            Action::Step { .. } => "step",
            Action::Stop => "stop",
            Action::Speed { .. } => "speed",
            Action::Modes { .. } => "modes",
            Action::Regions { .. } => "regions",
            Action::Goals { .. } => "goals",
        }
    }
}

/// Applies the part of `action` that belongs to the run itself (see
/// [`Action::shapes_the_run`]); the caller handles pause, stop and speed.
pub fn apply(run: &mut Run, action: &Action) -> Result<()> {
    match action {
        Action::Modes { modes } => run.set_modes(*modes)?,
        Action::Regions { params } => run.set_region_params(*params)?,
        Action::Goals { goals } => {
            for g in goals {
                run.inject_goal(g.clone())?;
            }
        }
        Action::Pause | Action::Resume | Action::Step { .. } | Action::Stop | Action::Speed { .. } => {}
    }
    Ok(())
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

/// Appends to a log, one flushed line per intervention: they are rare, and
/// each must survive a crash right after it.
pub struct LogWriter {
    file: File,
}

impl LogWriter {
    /// Starts an empty log at `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(true)
            .open(path)
            .with_context(|| format!("creating {}", path.display()))?;
        Ok(Self { file })
    }

    pub fn append(&mut self, x: &Intervention) -> Result<()> {
        let mut line = serde_json::to_vec(x)?;
        line.push(b'\n');
        self.file.write_all(&line)?;
        self.file.flush()?;
        Ok(())
    }
}

/// How [`drive`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The budget is spent.
    Finished,
    /// A logged stop.
    Stopped,
    /// `until_round` was reached with the run still going.
    Reached,
}

/// Runs `run` round by round, landing each logged intervention where the log
/// says (and writing it again through `log_out`), until the budget is spent,
/// a logged stop, or `until_round` rounds. `on_event` sees every event, in order.
pub fn drive(
    run: &mut Run,
    log: &[Intervention],
    until_round: Option<u64>,
    log_out: &mut LogWriter,
    mut on_event: impl FnMut(&Event) -> Result<()>,
) -> Result<End> {
    let mut next = 0;
    let mut events = Vec::new();
    loop {
        while let Some(x) = log.get(next).filter(|x| x.round <= run.rounds()) {
            if x.round < run.rounds() {
                bail!("the log's entry at round {} comes after round {} ran", x.round, run.rounds());
            }
            apply(run, &x.action).with_context(|| format!("replaying {} at round {}", x.action.name(), x.round))?;
            log_out.append(x)?;
            next += 1;
            if x.action == Action::Stop {
                return Ok(End::Stopped);
            }
        }
        if until_round.is_some_and(|r| run.rounds() >= r) {
            return Ok(End::Reached);
        }
        events.clear();
        if !run.round(&mut events) {
            return Ok(End::Finished);
        }
        for e in &events {
            on_event(e)?;
        }
    }
}
