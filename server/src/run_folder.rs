//! A run folder: what a run leaves on disk, written as the run's events come.
//!
//! - `config.toml`: the resolved config (seed included): enough to run it again;
//! - `goals.csv`: one row per reaching attempt (sub-goals included);
//! - `evaluation.csv`: the test-error curve;
//! - `regions.json`: the region tree, every region with its creation step;
//! - `summary.json`: final figures;
//! - `maturation.csv` (McSAGG-RIAC only): ψ and each constraint after every
//!   reaching attempt; the stages and seeds go into `summary.json`, and the
//!   figures `fig10a-constraints` and `fig10b-clock` (PNG and SVG) are drawn
//!   from them when the run ends;
//! - `experimentations.csv` (synergy bodies: the quadruped): every
//!   experimentation's synergy and outcome (u, v, θ), written when the run
//!   ends — the data of Fig. 14 and of `babble window-seed`.
//!
//! Nothing in the folder depends on the clock or the machine: the same config
//! gives byte-identical folders.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use babble_engine::config::BodyKind;
use babble_engine::evaluation::EvaluationPoint;
use babble_engine::goal_selection::Mode;
use babble_engine::maturation::StageKind;
use babble_engine::region_tree::RegionTree;
use babble_engine::strategy::StrategyKind;
use babble_engine::{Config, Event, Run};
use serde::{Deserialize, Serialize};

/// The files a run folder holds, in the order they are described above.
pub const FILES: [&str; 5] = ["config.toml", "goals.csv", "evaluation.csv", "regions.json", "summary.json"];

/// The extra files of a run with a maturational clock.
pub const MATURATION_FILES: [&str; 5] =
    ["maturation.csv", "fig10a-constraints.png", "fig10a-constraints.svg", "fig10b-clock.png", "fig10b-clock.svg"];

/// The extra file of a run on an episodic synergy body (the quadruped): every
/// experimentation, step by step, with its command and its outcome.
pub const EPISODIC_FILES: [&str; 1] = ["experimentations.csv"];

/// Final figures of a run (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub name: String,
    pub strategy: String,
    pub body: String,
    pub dofs: usize,
    pub seed: u64,
    pub steps: u64,
    pub final_evaluation: Option<EvaluationPoint>,
    /// Goals the strategy chose itself (sub-goals and social goals not counted).
    pub goals: u64,
    /// Of those, the share inside the arm's reachable half disc.
    pub goals_reachable_fraction: Option<f64>,
    pub social_goals: u64,
    pub attempts: u64,
    pub regions: usize,
    pub leaves: usize,
    pub memory_samples: usize,
    /// The clock's outcome, for strategies that have one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maturation: Option<MaturationSummary>,
}

/// What the maturational clock did over a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaturationSummary {
    pub final_psi: f64,
    pub psi_max: f64,
    /// Step at which ψ first reached ψ_max, if it did.
    pub psi_max_at: Option<u64>,
    pub stages: Vec<StageRecord>,
    pub seeds: Vec<SeedRecord>,
}

/// One maturational stage, `[from, to)` in steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    pub index: u32,
    pub kind: StageKind,
    pub from: u64,
    pub to: u64,
    pub psi_from: f64,
    pub psi_to: f64,
    /// When the detector saw it begin (it looks back half its window).
    pub detected_at: u64,
}

/// A goal-space seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRecord {
    pub step: u64,
    pub point: Vec<f64>,
    pub social: bool,
}

/// The clock's side of a run being written.
struct MaturationWriter {
    csv: csv::Writer<BufWriter<File>>,
    /// Range columns r_0 … r_{dofs−1}, empty when the constraint is off.
    dofs: usize,
    psi: f64,
    psi_max: f64,
    psi_max_at: Option<u64>,
    stages: Vec<StageRecord>,
    seeds: Vec<SeedRecord>,
}

/// Writes a run folder as events arrive.
pub struct RunWriter {
    dir: PathBuf,
    goals: csv::Writer<BufWriter<File>>,
    evaluation: csv::Writer<BufWriter<File>>,
    dims: usize,
    reach: Option<f64>,
    own_goals: u64,
    own_goals_reachable: u64,
    social_goals: u64,
    attempts: u64,
    last_evaluation: Option<EvaluationPoint>,
    maturation: Option<MaturationWriter>,
    row: Vec<String>,
}

/// Files that runs hosted by the server add: the intervention log, the last
/// checkpoint and the Rerun recording.
pub const LIVE_FILES: [&str; 3] = ["interventions.jsonl", "checkpoint.json", "recording.rrd"];

/// `experimentations.csv` for learners that keep whole commands (step,
/// command c_0…, outcome o_0…); nothing for the others.
fn write_experimentations(dir: &Path, run: &Run) -> Result<()> {
    let (commands, outcomes) = (run.learner().commands(), run.learner().outcomes());
    let (Some(c0), Some(o0)) = (commands.first(), outcomes.first()) else { return Ok(()) };
    let mut w = csv::Writer::from_path(dir.join(EPISODIC_FILES[0])).context("creating experimentations.csv")?;
    let mut row: Vec<String> = vec!["step".into()];
    row.extend((0..c0.len()).map(|i| format!("command_{i}")));
    row.extend((0..o0.len()).map(|i| format!("outcome_{i}")));
    w.write_record(&row)?;
    for (i, (c, o)) in commands.iter().zip(&outcomes).enumerate() {
        row.clear();
        row.push((i + 1).to_string());
        row.extend(c.iter().chain(o.iter()).map(f64::to_string));
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// Creates `dir` for a new run; refuses to mix a new run into an old folder
/// unless `overwrite`, in which case the old run's files are removed.
pub fn prepare(dir: &Path, overwrite: bool) -> Result<()> {
    if dir.exists() {
        let used = FILES.iter().any(|f| dir.join(f).exists());
        if used && !overwrite {
            bail!("{} already holds a run; pass --force to overwrite it", dir.display());
        }
        for f in FILES.iter().chain(&MATURATION_FILES).chain(&LIVE_FILES).chain(&EPISODIC_FILES) {
            let p = dir.join(f);
            if p.exists() {
                std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
            }
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}

impl RunWriter {
    /// Starts the folder: writes the config and the CSV headers.
    pub fn create(dir: &Path, config: &Config) -> Result<Self> {
        let text = toml::to_string(config).context("serialising the config")?;
        std::fs::write(dir.join("config.toml"), text).context("writing config.toml")?;
        let dims = config.goal_space().dims();
        let open = |name: &str| -> Result<csv::Writer<BufWriter<File>>> {
            let f = File::create(dir.join(name)).with_context(|| format!("creating {name}"))?;
            Ok(csv::Writer::from_writer(BufWriter::new(f)))
        };
        let mut goals = open("goals.csv")?;
        let mut header = vec!["step".to_owned(), "subgoal".to_owned(), "mode".to_owned(), "region".to_owned()];
        for what in ["goal", "start", "reached"] {
            header.extend((0..dims).map(|d| format!("{what}_{d}")));
        }
        header.push("competence".to_owned());
        goals.write_record(&header)?;
        let mut evaluation = open("evaluation.csv")?;
        evaluation.write_record(["step", "mean_error", "median_error"])?;
        // The arm's reachable area, for reporting only (the learner never sees it).
        let reach = config.reach();
        let maturation = if config.strategy == StrategyKind::McsaggRiac {
            let mut csv = open("maturation.csv")?;
            let mut header: Vec<String> = ["step", "psi", "period", "tolerance", "radius", "sigma"].map(String::from).to_vec();
            // Joint ranges are the arm's; a synergy body has none.
            let dofs = if config.body == BodyKind::Quadruped { 0 } else { config.arm.dofs };
            header.extend((0..dofs).map(|i| format!("r_{i}")));
            csv.write_record(&header)?;
            Some(MaturationWriter {
                csv,
                dofs,
                psi: 0.0,
                psi_max: config.maturation.clock.psi_max,
                psi_max_at: None,
                stages: Vec::new(),
                seeds: Vec::new(),
            })
        } else {
            None
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            goals,
            evaluation,
            dims,
            reach,
            own_goals: 0,
            own_goals_reachable: 0,
            social_goals: 0,
            attempts: 0,
            last_evaluation: None,
            maturation,
            row: Vec::new(),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Pushes buffered rows to disk, so that a reader (or a crash) sees every
    /// attempt recorded so far.
    pub fn flush(&mut self) -> Result<()> {
        self.goals.flush()?;
        self.evaluation.flush()?;
        Ok(())
    }

    pub fn record(&mut self, event: &Event) -> Result<()> {
        match event {
            Event::GoalChosen { goal, mode, .. } => match mode {
                Mode::Social => self.social_goals += 1,
                Mode::Motor => {}
                _ => {
                    self.own_goals += 1;
                    if let Some(r) = self.reach
                        && goal[0] >= 0.0
                        && goal[0].hypot(goal[1]) <= r
                    {
                        self.own_goals_reachable += 1;
                    }
                }
            },
            Event::AttemptFinished { step, goal, start, reached, competence, subgoal, mode, region } => {
                self.attempts += 1;
                self.row.clear();
                self.row.push(step.to_string());
                self.row.push(subgoal.map(|s| s.to_string()).unwrap_or_default());
                self.row.push(mode.as_str().to_owned());
                self.row.push(region.map(|r| r.to_string()).unwrap_or_default());
                for v in [goal, start, reached] {
                    debug_assert_eq!(v.len(), self.dims);
                    self.row.extend(v.iter().map(f64::to_string));
                }
                self.row.push(competence.to_string());
                self.goals.write_record(&self.row)?;
            }
            Event::Evaluation(e) => {
                self.evaluation.write_record([e.step.to_string(), e.mean.to_string(), e.median.to_string()])?;
                self.last_evaluation = Some(*e);
            }
            Event::RegionSplit { .. } => {}
            Event::Maturation { step, psi, period, tolerance, radius, ranges, sigma } => {
                let Some(m) = &mut self.maturation else { return Ok(()) };
                let cell = |v: &Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
                self.row.clear();
                self.row.extend([step.to_string(), psi.to_string(), cell(period), cell(tolerance), cell(radius), cell(sigma)]);
                match ranges {
                    Some(r) => self.row.extend(r.iter().map(f64::to_string)),
                    None => self.row.extend((0..m.dofs).map(|_| String::new())),
                }
                m.csv.write_record(&self.row)?;
                m.psi = *psi;
                if m.psi_max_at.is_none() && *psi >= m.psi_max {
                    m.psi_max_at = Some(*step);
                }
            }
            Event::Stage { step, from, index, kind, psi } => {
                let Some(m) = &mut self.maturation else { return Ok(()) };
                if let Some(last) = m.stages.last_mut() {
                    last.to = *from;
                    last.psi_to = *psi;
                }
                m.stages.push(StageRecord { index: *index, kind: *kind, from: *from, to: *from, psi_from: *psi, psi_to: *psi, detected_at: *step });
            }
            Event::SeedAdded { step, point, social, .. } => {
                if let Some(m) = &mut self.maturation {
                    m.seeds.push(SeedRecord { step: *step, point: point.clone(), social: *social });
                }
            }
        }
        Ok(())
    }

    /// Writes `regions.json` and `summary.json` from the finished run.
    pub fn finish(mut self, run: &Run) -> Result<Summary> {
        self.goals.flush()?;
        self.evaluation.flush()?;
        let maturation = match self.maturation.take() {
            Some(mut m) => {
                m.csv.flush()?;
                if let Some(last) = m.stages.last_mut() {
                    last.to = run.steps();
                    last.psi_to = m.psi;
                }
                Some(MaturationSummary { final_psi: m.psi, psi_max: m.psi_max, psi_max_at: m.psi_max_at, stages: m.stages, seeds: m.seeds })
            }
            None => None,
        };
        let tree = run.strategy().regions();
        write_json(&self.dir.join("regions.json"), &regions_json(tree))?;
        write_experimentations(&self.dir, run)?;
        let config = run.config();
        let summary = Summary {
            name: config.name.clone(),
            strategy: config.strategy.as_str().to_owned(),
            body: serde_json::to_value(config.body)?.as_str().unwrap_or_default().to_owned(),
            dofs: config.dofs(),
            seed: config.seed,
            steps: run.steps(),
            final_evaluation: self.last_evaluation,
            goals: self.own_goals,
            goals_reachable_fraction: (self.reach.is_some() && self.own_goals > 0)
                .then(|| self.own_goals_reachable as f64 / self.own_goals as f64),
            social_goals: self.social_goals,
            attempts: self.attempts,
            regions: tree.map_or(0, |t| t.regions().len()),
            leaves: tree.map_or(0, |t| t.leaves().len()),
            memory_samples: run.learner().memory_len(),
            maturation,
        };
        write_json(&self.dir.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let mut f = BufWriter::new(File::create(path).with_context(|| format!("creating {}", path.display()))?);
    serde_json::to_writer_pretty(&mut f, value)?;
    f.write_all(b"\n")?;
    f.flush()?;
    Ok(())
}

/// One region of `regions.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionRecord {
    pub id: usize,
    pub parent: Option<usize>,
    pub depth: u32,
    pub bounds: Vec<[f64; 2]>,
    pub created_at: u64,
    /// Step of the region's split, if it was split.
    pub split_at: Option<u64>,
    pub split_dim: Option<usize>,
    pub split_cut: Option<f64>,
    pub children: Option<[usize; 2]>,
    pub samples: usize,
    pub interest: f64,
    pub mean_value: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionsFile {
    pub space: Option<Vec<[f64; 2]>>,
    pub g_max: Option<usize>,
    pub zeta: Option<usize>,
    pub regions: Vec<RegionRecord>,
}

impl RegionsFile {
    /// The boxes of the leaves as they were at `step`: regions created by then
    /// and not yet split.
    pub fn leaves_at(&self, step: u64) -> Vec<&RegionRecord> {
        self.regions.iter().filter(|r| r.created_at <= step && r.split_at.is_none_or(|s| s > step)).collect()
    }
}

fn regions_json(tree: Option<&RegionTree>) -> RegionsFile {
    let Some(tree) = tree else { return RegionsFile { space: None, g_max: None, zeta: None, regions: vec![] } };
    let regions = tree
        .regions()
        .iter()
        .map(|r| RegionRecord {
            id: r.id,
            parent: r.parent,
            depth: r.depth,
            bounds: r.bounds.intervals().to_vec(),
            created_at: r.created_at,
            split_at: r.split.map(|s| s.step),
            split_dim: r.split.map(|s| s.dim),
            split_cut: r.split.map(|s| s.cut),
            children: r.split.map(|s| s.children),
            samples: r.len(),
            interest: r.interest(),
            mean_value: r.mean(),
        })
        .collect();
    RegionsFile {
        space: Some(tree.space().intervals().to_vec()),
        g_max: Some(tree.params().g_max),
        zeta: Some(tree.params().zeta),
        regions,
    }
}
