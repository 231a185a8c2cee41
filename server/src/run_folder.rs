//! A run folder: what a run leaves on disk, written as the run's events come.
//! Every file is named once, in [`mod@file`]; [`RunFolder`] finds them.
//!
//! - `config.toml`: the resolved config (seed included): enough to run it again;
//! - `goals.csv`: one row per reaching attempt (sub-goals included);
//! - `evaluation.csv`: the test-error curve;
//! - `evaluation-goals.csv`: each evaluation's every test goal, where its
//!   reaching ended and the error (a row per evaluation and goal), from which
//!   `evaluation.csv`'s mean and median can be recomputed;
//! - `demonstrations.csv`: one row per demonstration (by a person or the
//!   scripted teacher): the command given, the outcome the learner observed
//!   and how many perturbed repetitions followed;
//! - `regions.json`: the region tree, every region with its creation step;
//! - `summary.json`: final figures;
//! - `maturation.csv` (McSAGG-RIAC only): ψ and each constraint after every
//!   reaching attempt; the stages and seeds go into `summary.json`, and the
//!   figures `fig10a-constraints` and `fig10b-clock` (PNG and SVG) are drawn
//!   from them when the run ends;
//! - `experimentations.csv` (synergy bodies: the quadruped): every
//!   experimentation's synergy and outcome (u, v, θ), written when the run
//!   ends — the data of Fig. 14 and of `babble window-seed`;
//! - `primitives.csv` (the playground): every 100 actions, the relative
//!   frequency of each motor primitive in the last 100 actions, of looking at
//!   nothing and at each object in the last 200, and of each pattern of
//!   Table 1 in the last 200; the stages go into `summary.json`, and the
//!   figure `fig2-behaviour` (PNG and SVG) is drawn from them when the run ends;
//! - `interventions.jsonl`: every change a person made, with the round it
//!   landed at (see [`crate::intervention`]);
//! - `recording.rrd`: the Rerun recording (see [`crate::recording`]);
//! - `checkpoint.json` and `snapshot.bin`, while a hosted run is unfinished:
//!   where it had got to, and its whole state at a recent round (see
//!   [`crate::session`]).
//!
//! Nothing in the data files depends on the clock or the machine: the same
//! config gives byte-identical `goals.csv`, `evaluation.csv`, `evaluation-goals.csv`, `demonstrations.csv`, `regions.json`,
//! `summary.json` and `maturation.csv`.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use babble_engine::body::playground::{Object, Primitive};
use babble_engine::config::BodyKind;
use babble_engine::developmental_stages::{Pattern, StageOnset, in_chapter_order};
use babble_engine::evaluation::EvaluationPoint;
use babble_engine::event::TreeSpace;
use babble_engine::goal_selection::Mode;
use babble_engine::maturation::StageKind;
use babble_engine::strategy::StrategyKind;
use babble_engine::{Config, Event, Run};
use serde::{Deserialize, Serialize};

/// The name of every file a run folder may hold.
pub mod file {
    pub const CONFIG: &str = "config.toml";
    pub const GOALS: &str = "goals.csv";
    pub const EVALUATION: &str = "evaluation.csv";
    pub const EVALUATION_GOALS: &str = "evaluation-goals.csv";
    pub const DEMONSTRATIONS: &str = "demonstrations.csv";
    pub const REGIONS: &str = "regions.json";
    pub const SUMMARY: &str = "summary.json";
    pub const MATURATION: &str = "maturation.csv";
    pub const FIG10A_PNG: &str = "fig10a-constraints.png";
    pub const FIG10A_SVG: &str = "fig10a-constraints.svg";
    pub const FIG10B_PNG: &str = "fig10b-clock.png";
    pub const FIG10B_SVG: &str = "fig10b-clock.svg";
    pub const EXPERIMENTATIONS: &str = "experimentations.csv";
    pub const PRIMITIVES: &str = "primitives.csv";
    pub const FIG2_PNG: &str = "fig2-behaviour.png";
    pub const FIG2_SVG: &str = "fig2-behaviour.svg";
    pub const INTERVENTIONS: &str = "interventions.jsonl";
    pub const RECORDING: &str = "recording.rrd";
    pub const CHECKPOINT: &str = "checkpoint.json";
    pub const SNAPSHOT: &str = "snapshot.bin";
}

/// The files every finished run holds.
pub const FILES: [&str; 7] = [file::CONFIG, file::GOALS, file::EVALUATION, file::EVALUATION_GOALS, file::DEMONSTRATIONS, file::REGIONS, file::SUMMARY];

/// The extra files of a run with a maturational clock.
pub const MATURATION_FILES: [&str; 5] = [file::MATURATION, file::FIG10A_PNG, file::FIG10A_SVG, file::FIG10B_PNG, file::FIG10B_SVG];

/// The extra file of a run on an episodic synergy body (the quadruped): every
/// experimentation, step by step, with its command and its outcome.
pub const EPISODIC_FILES: [&str; 1] = [file::EXPERIMENTATIONS];

/// The extra files of a playground run.
pub const PLAYGROUND_FILES: [&str; 4] = [file::EXPERIMENTATIONS, file::PRIMITIVES, file::FIG2_PNG, file::FIG2_SVG];

/// Every file a run folder may hold, in the order the module docs describe
/// them: what can be downloaded, and what `--force` removes.
pub const ALL: [&str; 20] = [
    file::CONFIG,
    file::GOALS,
    file::EVALUATION,
    file::EVALUATION_GOALS,
    file::DEMONSTRATIONS,
    file::REGIONS,
    file::SUMMARY,
    file::MATURATION,
    file::FIG10A_PNG,
    file::FIG10A_SVG,
    file::FIG10B_PNG,
    file::FIG10B_SVG,
    file::EXPERIMENTATIONS,
    file::PRIMITIVES,
    file::FIG2_PNG,
    file::FIG2_SVG,
    file::INTERVENTIONS,
    file::RECORDING,
    file::CHECKPOINT,
    file::SNAPSHOT,
];

/// A run folder on disk.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of `name` (one of [`mod@file`]) in the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether the folder already holds (the start of) a run.
    pub fn holds_run(&self) -> bool {
        self.path(file::CONFIG).exists()
    }

    /// The files of [`ALL`] that exist now.
    pub fn existing(&self) -> Vec<&'static str> {
        ALL.iter().copied().filter(|f| self.path(f).is_file()).collect()
    }

    /// Writes the folder's files as one zip archive, each under `prefix/`: every
    /// file of [`ALL`] that exists, except `snapshot.bin` (the resume state,
    /// hundreds of MB on a long run, which can be downloaded alone). A run may be writing while this reads: each
    /// file is taken at the length it had when opened, and a text file up to
    /// its last whole line, so every CSV and JSONL in the archive parses.
    pub fn write_zip(&self, prefix: &str, out: impl Write) -> Result<()> {
        use zip::write::SimpleFileOptions;
        let mut zip = zip::ZipWriter::new_stream(out);
        for name in self.existing() {
            if name == file::SNAPSHOT {
                continue;
            }
            let Ok(f) = File::open(self.path(name)) else { continue }; // removed since listed
            let len = f.metadata()?.len();
            // The recording is already compressed by Rerun; deflating it again costs time for nothing.
            let method = if name == file::RECORDING { zip::CompressionMethod::Stored } else { zip::CompressionMethod::Deflated };
            zip.start_file(format!("{prefix}/{name}"), SimpleFileOptions::default().compression_method(method).large_file(len >= u32::MAX as u64))?;
            if name.ends_with(".csv") || name.ends_with(".jsonl") {
                let mut bytes = Vec::with_capacity(len as usize);
                io::Read::read_to_end(&mut io::Read::take(f, len), &mut bytes)?;
                let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
                zip.write_all(&bytes[..whole])?;
            } else {
                io::copy(&mut io::Read::take(f, len), &mut zip)?;
            }
        }
        zip.finish()?.flush()?;
        Ok(())
    }

    /// Creates the folder for a new run; refuses to mix a new run into an old
    /// folder unless `overwrite`, in which case the old run's files are removed.
    pub fn prepare(&self, overwrite: bool) -> Result<()> {
        let dir = &self.dir;
        if dir.exists() {
            let used = FILES.iter().any(|f| self.path(f).exists());
            if used && !overwrite {
                bail!("{} already holds a run; pass --force to overwrite it", dir.display());
            }
            for f in ALL {
                let p = self.path(f);
                if p.exists() {
                    std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
                }
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
    }

    /// The config the run was started with.
    pub fn read_config(&self) -> Result<Config> {
        let path = self.path(file::CONFIG);
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        crate::assets::to_config(text.parse().with_context(|| format!("parsing {}", path.display()))?).with_context(|| format!("{}", path.display()))
    }

    /// `summary.json`, if the run finished.
    pub fn read_summary(&self) -> Result<Option<Summary>> {
        let path = self.path(file::SUMMARY);
        match std::fs::read(&path) {
            Ok(b) => Ok(Some(serde_json::from_slice(&b).with_context(|| format!("reading {}", path.display()))?)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
        }
    }
}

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
    /// Goals the strategy chose itself (sub-goals and social goals not
    /// counted), the one still being reached when the run ended included:
    /// `goals.csv` holds one row fewer where the run ended mid-goal.
    pub goals: u64,
    /// Of those, the share inside the arm's reachable half disc.
    pub goals_reachable_fraction: Option<f64>,
    pub social_goals: u64,
    /// Demonstrations done (by people and by the scripted teacher), and the
    /// steps they and their mimicry took.
    #[serde(default)]
    pub demonstrations: u64,
    #[serde(default)]
    pub demonstration_steps: u64,
    /// Islands of exploration opened by social goals, and the goals the
    /// strategy drew in them (counted in `goals` too).
    #[serde(default)]
    pub islands: Vec<IslandRecord>,
    #[serde(default)]
    pub island_goals: u64,
    pub attempts: u64,
    pub regions: usize,
    pub leaves: usize,
    pub memory_samples: usize,
    /// The clock's outcome, for strategies that have one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maturation: Option<MaturationSummary>,
    /// The developmental stages, for the playground.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub playground: Option<PlaygroundSummary>,
}

/// The stages of Table 1 a playground run went through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaygroundSummary {
    /// Actions of the run.
    pub actions: u64,
    /// Each pattern's probability under random action choice, by name.
    pub chance: std::collections::BTreeMap<String, f64>,
    /// The stages that began, in the order they were detected.
    pub stages: Vec<StageOnset>,
    /// Stages 1, 2 and 3 all began, in that order (the chapter's Table 1).
    pub in_chapter_order: bool,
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

/// An island of exploration over a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IslandRecord {
    pub island: u32,
    pub center: Vec<f64>,
    /// Its radius when it opened (it grows with the goals drawn in it).
    pub radius: f64,
    pub opened_at: u64,
    /// The step a person closed it at; absent if it stayed open.
    pub removed_at: Option<u64>,
}

/// What a run writer has counted so far, beside its files: with the files'
/// lengths, enough to go on writing after a restart exactly as if there had
/// been none.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WriterState {
    own_goals: u64,
    own_goals_reachable: u64,
    social_goals: u64,
    demonstrations: u64,
    demonstration_steps: u64,
    attempts: u64,
    last_evaluation: Option<EvaluationPoint>,
    psi: f64,
    psi_max_at: Option<u64>,
    stages: Vec<StageRecord>,
    seeds: Vec<SeedRecord>,
    #[serde(default)]
    islands: Vec<IslandRecord>,
    #[serde(default)]
    island_goals: u64,
    /// Bytes of each CSV file written so far (its header included), in the
    /// order goals, evaluation, evaluation goals, demonstrations, maturation, primitives.
    lengths: Vec<u64>,
}

/// A CSV file that reaches the disk only at [`Write::flush`], which the
/// writer calls between rows: a reader of a live run (pandas, the dashboard)
/// never finds half a row at its end. The `csv` crate's own buffer pushes
/// bytes through whenever it fills, mid-row; this one holds them.
struct WholeRows {
    file: File,
    pending: Vec<u8>,
}

impl Write for WholeRows {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.pending.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        // One write of whole rows (a regular file takes it in one call). If
        // it fails, the session fails the run, and a resume cuts the file
        // back to the length its snapshot saw.
        self.file.write_all(&self.pending)?;
        self.pending.clear();
        Ok(())
    }
}

type CsvFile = csv::Writer<WholeRows>;

/// Rows held before they go to disk: bounds the writer's memory between the
/// session's flushes.
const ROWS_PER_WRITE: usize = 4096;

/// Reads a CSV file of a run folder as far as its last whole row: what a
/// writer killed mid-row left unterminated is not read.
pub fn csv_reader(path: &Path) -> Result<csv::Reader<io::Cursor<Vec<u8>>>> {
    let mut bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    bytes.truncate(bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1));
    Ok(csv::Reader::from_reader(io::Cursor::new(bytes)))
}

/// Writes a run folder as events arrive.
pub struct RunWriter {
    folder: RunFolder,
    goals: CsvFile,
    evaluation: CsvFile,
    evaluation_goals: CsvFile,
    demonstrations: CsvFile,
    /// The test goals, for `evaluation-goals.csv`.
    test_goals: Vec<Vec<f64>>,
    /// `maturation.csv`, for strategies with a clock.
    maturation: Option<CsvFile>,
    /// `primitives.csv`, for the playground.
    primitives: Option<CsvFile>,
    /// Range columns r_0 … r_{dofs−1} of `maturation.csv`, none when the constraint is off.
    range_columns: usize,
    psi_max: f64,
    dims: usize,
    reach: Option<f64>,
    state: WriterState,
    row: Vec<String>,
    /// Rows written since the last flush.
    unflushed: usize,
}

/// `experimentations.csv` for learners that keep whole commands (step,
/// command c_0…, outcome o_0…); nothing for the others.
fn write_experimentations(folder: &RunFolder, run: &Run) -> Result<()> {
    let (commands, outcomes) = (run.learner().commands(), run.learner().outcomes());
    let (Some(c0), Some(o0)) = (commands.first(), outcomes.first()) else { return Ok(()) };
    let mut w = csv::Writer::from_path(folder.path(file::EXPERIMENTATIONS)).context("creating experimentations.csv")?;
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

impl RunWriter {
    /// Starts the data files with their headers (`config.toml` is the
    /// session's to write) for a run evaluated on `test_goals`.
    pub fn create(folder: &RunFolder, config: &Config, test_goals: &[Vec<f64>]) -> Result<Self> {
        let mut w = Self::open(folder, config, test_goals, None)?;
        let dims = w.dims;
        let mut header = vec!["step".to_owned(), "subgoal".to_owned(), "mode".to_owned(), "region".to_owned()];
        for what in ["goal", "start", "reached"] {
            header.extend((0..dims).map(|d| format!("{what}_{d}")));
        }
        header.extend(["competence".to_owned(), "interest".to_owned()]);
        w.goals.write_record(&header)?;
        w.evaluation.write_record(["step", "mean_error", "median_error"])?;
        let mut header = vec!["step".to_owned(), "goal".to_owned()];
        for what in ["goal", "reached"] {
            header.extend((0..dims).map(|d| format!("{what}_{d}")));
        }
        header.push("error".to_owned());
        w.evaluation_goals.write_record(&header)?;
        let mut header = vec!["step".to_owned(), "by".to_owned(), "repetitions".to_owned()];
        header.extend((0..config.demonstration_space().dims()).map(|d| format!("command_{d}")));
        header.extend((0..dims).map(|d| format!("reached_{d}")));
        w.demonstrations.write_record(&header)?;
        let ranges = w.range_columns;
        if let Some(csv) = &mut w.maturation {
            let mut header: Vec<String> = ["step", "psi", "period", "tolerance", "radius", "sigma"].map(String::from).to_vec();
            header.extend((0..ranges).map(|i| format!("r_{i}")));
            csv.write_record(&header)?;
        }
        if let Some(csv) = &mut w.primitives {
            let mut header = vec!["step".to_owned()];
            header.extend(Primitive::ALL.map(|p| p.as_str().replace('-', "_")));
            header.push("look_none".to_owned());
            header.extend(Object::ALL.map(|o| format!("look_{}", o.as_str())));
            header.extend(Pattern::ALL.map(|p| p.as_str().replace('-', "_")));
            csv.write_record(&header)?;
        }
        // A reader of the live folder finds the headers from the start.
        w.flush()?;
        Ok(w)
    }

    /// Goes on writing a folder whose writer left `state`: its CSV files are
    /// cut back to the lengths they had then (rows written after it are
    /// dropped, to be written again) and appended to.
    pub fn reopen(folder: &RunFolder, config: &Config, test_goals: &[Vec<f64>], state: WriterState) -> Result<Self> {
        Self::open(folder, config, test_goals, Some(state))
    }

    fn open(folder: &RunFolder, config: &Config, test_goals: &[Vec<f64>], state: Option<WriterState>) -> Result<Self> {
        let mcsagg = config.strategy == StrategyKind::McsaggRiac;
        let mut names = vec![file::GOALS, file::EVALUATION, file::EVALUATION_GOALS, file::DEMONSTRATIONS];
        if mcsagg {
            names.push(file::MATURATION);
        }
        let playground = config.body == BodyKind::Playground;
        if playground {
            names.push(file::PRIMITIVES);
        }
        if let Some(s) = &state
            && s.lengths.len() != names.len()
        {
            bail!("the snapshot knows {} CSV files of {}, the config {}", s.lengths.len(), folder.dir().display(), names.len());
        }
        let mut files = Vec::new();
        for (i, name) in names.iter().enumerate() {
            let path = folder.path(name);
            let f = match &state {
                None => File::create(&path),
                Some(s) => truncated(&path, s.lengths[i]),
            }
            .with_context(|| format!("opening {}", path.display()))?;
            files.push(csv::WriterBuilder::new().has_headers(false).from_writer(WholeRows { file: f, pending: Vec::new() }));
        }
        let mut files = files.into_iter();
        let (goals, evaluation, evaluation_goals) = (files.next().expect("goals"), files.next().expect("evaluation"), files.next().expect("evaluation goals"));
        let demonstrations = files.next().expect("demonstrations");
        let maturation = if mcsagg { files.next() } else { None };
        let primitives = files.next();
        let state = state.unwrap_or_default();
        Ok(Self {
            folder: folder.clone(),
            goals,
            evaluation,
            evaluation_goals,
            demonstrations,
            test_goals: test_goals.to_vec(),
            maturation,
            primitives,
            // Joint ranges are the arm's; a synergy body has none.
            range_columns: if config.body == BodyKind::Quadruped { 0 } else { config.arm.dofs },
            psi_max: config.maturation.clock.psi_max,
            dims: config.goal_space().dims(),
            // The arm's reachable area, for reporting only (the learner never sees it).
            reach: config.reach(),
            state,
            row: Vec::new(),
            unflushed: 0,
        })
    }

    pub fn dir(&self) -> &Path {
        self.folder.dir()
    }

    /// Pushes buffered rows to disk, so that a reader (or a crash) sees every
    /// attempt recorded so far.
    pub fn flush(&mut self) -> Result<()> {
        self.goals.flush()?;
        self.evaluation.flush()?;
        self.evaluation_goals.flush()?;
        self.demonstrations.flush()?;
        if let Some(m) = &mut self.maturation {
            m.flush()?;
        }
        if let Some(p) = &mut self.primitives {
            p.flush()?;
        }
        self.unflushed = 0;
        Ok(())
    }

    /// Flushes, and returns what [`Self::reopen`] needs to go on from here.
    pub fn state(&mut self) -> Result<WriterState> {
        self.flush()?;
        let mut lengths = Vec::new();
        for f in [
            Some(&self.goals),
            Some(&self.evaluation),
            Some(&self.evaluation_goals),
            Some(&self.demonstrations),
            self.maturation.as_ref(),
            self.primitives.as_ref(),
        ]
        .into_iter()
        .flatten()
        {
            let file = &f.get_ref().file;
            file.sync_data()?;
            lengths.push(file.metadata()?.len());
        }
        Ok(WriterState { lengths, ..self.state.clone() })
    }

    pub fn record(&mut self, event: &Event) -> Result<()> {
        let s = &mut self.state;
        match event {
            Event::GoalChosen { goal, mode, .. } => match mode {
                Mode::Social => s.social_goals += 1,
                Mode::Motor => {}
                _ => {
                    s.own_goals += 1;
                    s.island_goals += u64::from(*mode == Mode::Island);
                    if let Some(r) = self.reach
                        && goal[0] >= 0.0
                        && goal[0].hypot(goal[1]) <= r
                    {
                        s.own_goals_reachable += 1;
                    }
                }
            },
            Event::AttemptFinished { step, goal, start, reached, competence, subgoal, mode, region, interest } => {
                s.attempts += 1;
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
                self.row.push(interest.map(|i| i.to_string()).unwrap_or_default());
                self.goals.write_record(&self.row)?;
                self.unflushed += 1;
                if self.unflushed >= ROWS_PER_WRITE {
                    self.flush()?;
                }
            }
            Event::Evaluation(e) => {
                self.evaluation.write_record([e.step.to_string(), e.mean.to_string(), e.median.to_string()])?;
                for (i, (goal, (reached, error))) in self.test_goals.iter().zip(e.reached.iter().zip(&e.errors)).enumerate() {
                    self.row.clear();
                    self.row.extend([e.step.to_string(), i.to_string()]);
                    self.row.extend(goal.iter().chain(reached).map(f64::to_string));
                    self.row.push(error.to_string());
                    self.evaluation_goals.write_record(&self.row)?;
                }
                s.last_evaluation = Some(e.point());
            }
            Event::RegionSplit { .. } => {}
            Event::Behaviour(f) => {
                let Some(csv) = &mut self.primitives else { return Ok(()) };
                self.row.clear();
                self.row.push(f.step.to_string());
                self.row.extend(f.primitives.iter().chain(&f.looking).chain(&f.patterns).map(f64::to_string));
                csv.write_record(&self.row)?;
                self.unflushed += 1;
            }
            Event::Demonstration { step, by, command, reached, mimicry, steps, .. } => {
                s.demonstrations += 1;
                s.demonstration_steps += steps;
                self.row.clear();
                self.row.extend([step.to_string(), serde_json::to_value(by)?.as_str().unwrap_or_default().to_owned(), mimicry.len().to_string()]);
                self.row.extend(command.iter().chain(reached).map(f64::to_string));
                self.demonstrations.write_record(&self.row)?;
                self.unflushed += 1;
            }
            // The stages go into summary.json from the run's detector.
            Event::Action { .. } | Event::DevelopmentalStage(_) => {}
            Event::Maturation { step, psi, period, tolerance, radius, ranges, sigma } => {
                let Some(csv) = &mut self.maturation else { return Ok(()) };
                let cell = |v: &Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
                self.row.clear();
                self.row.extend([step.to_string(), psi.to_string(), cell(period), cell(tolerance), cell(radius), cell(sigma)]);
                match ranges {
                    Some(r) => self.row.extend(r.iter().map(f64::to_string)),
                    None => self.row.extend((0..self.range_columns).map(|_| String::new())),
                }
                csv.write_record(&self.row)?;
                self.unflushed += 1;
                s.psi = *psi;
                if s.psi_max_at.is_none() && *psi >= self.psi_max {
                    s.psi_max_at = Some(*step);
                }
            }
            Event::Stage { step, from, index, kind, psi } => {
                if self.maturation.is_none() {
                    return Ok(());
                }
                if let Some(last) = s.stages.last_mut() {
                    last.to = *from;
                    last.psi_to = *psi;
                }
                s.stages.push(StageRecord { index: *index, kind: *kind, from: *from, to: *from, psi_from: *psi, psi_to: *psi, detected_at: *step });
            }
            Event::IslandOpened { step, island, center, radius, .. } => {
                s.islands.push(IslandRecord { island: *island, center: center.clone(), radius: *radius, opened_at: *step, removed_at: None });
            }
            Event::IslandRemoved { step, island } => {
                if let Some(r) = s.islands.iter_mut().find(|r| r.island == *island) {
                    r.removed_at = Some(*step);
                }
            }
            Event::SeedAdded { step, point, social, .. } => {
                if self.maturation.is_some() {
                    s.seeds.push(SeedRecord { step: *step, point: point.clone(), social: *social });
                }
            }
        }
        Ok(())
    }

    /// Writes `regions.json` and `summary.json` from the finished run.
    pub fn finish(mut self, run: &Run) -> Result<Summary> {
        self.flush()?;
        let s = std::mem::take(&mut self.state);
        let maturation = self.maturation.is_some().then(|| {
            let mut stages = s.stages;
            if let Some(last) = stages.last_mut() {
                last.to = run.steps();
                last.psi_to = s.psi;
            }
            MaturationSummary { final_psi: s.psi, psi_max: self.psi_max, psi_max_at: s.psi_max_at, stages, seeds: s.seeds }
        });
        let playground = run.development().map(|d| PlaygroundSummary {
            actions: d.actions(),
            chance: Pattern::ALL.iter().zip(d.chance()).map(|(p, c)| (p.as_str().to_owned(), c)).collect(),
            stages: d.onsets().to_vec(),
            in_chapter_order: in_chapter_order(d.onsets()),
        });
        let tree = run.strategy().regions();
        write_json(&self.folder.path(file::REGIONS), &regions_json(run))?;
        write_experimentations(&self.folder, run)?;
        let config = run.config();
        let summary = Summary {
            name: config.name.clone(),
            strategy: config.strategy.as_str().to_owned(),
            body: serde_json::to_value(config.body)?.as_str().unwrap_or_default().to_owned(),
            dofs: config.dofs(),
            seed: config.seed,
            steps: run.steps(),
            final_evaluation: s.last_evaluation,
            goals: s.own_goals,
            goals_reachable_fraction: (self.reach.is_some() && s.own_goals > 0).then(|| s.own_goals_reachable as f64 / s.own_goals as f64),
            social_goals: s.social_goals,
            demonstrations: s.demonstrations,
            demonstration_steps: s.demonstration_steps,
            islands: s.islands,
            island_goals: s.island_goals,
            attempts: s.attempts,
            regions: tree.map_or_else(|| run.strategy().iac().map_or(0, |i| i.regions().len()), |t| t.regions().len()),
            leaves: tree.map_or_else(|| run.strategy().iac().map_or(0, |i| i.leaves().count()), |t| t.leaves().len()),
            memory_samples: run.learner().memory_len(),
            maturation,
            playground,
        };
        write_json(&self.folder.path(file::SUMMARY), &summary)?;
        Ok(summary)
    }
}

/// `path` cut back to `len` bytes, opened to append.
fn truncated(path: &Path, len: u64) -> std::io::Result<File> {
    let f = std::fs::OpenOptions::new().write(true).open(path)?;
    let have = f.metadata()?.len();
    if have < len {
        return Err(std::io::Error::other(format!("{} has {have} bytes, fewer than the {len} its snapshot saw", path.display())));
    }
    f.set_len(len)?;
    f.sync_data()?;
    drop(f);
    std::fs::OpenOptions::new().append(true).open(path)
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
    /// The space the tree partitions: `goal`, `motor` or `sensorimotor`
    /// (IAC's SM(t)); absent when the strategy has no tree.
    #[serde(default)]
    pub tree: Option<TreeSpace>,
    pub space: Option<Vec<[f64; 2]>>,
    pub g_max: Option<usize>,
    pub zeta: Option<usize>,
    /// IAC's C1 (its regions' size limit).
    #[serde(default)]
    pub c1: Option<usize>,
    pub regions: Vec<RegionRecord>,
}

impl RegionsFile {
    /// The boxes of the leaves as they were at `step`: regions created by then
    /// and not yet split.
    pub fn leaves_at(&self, step: u64) -> Vec<&RegionRecord> {
        self.regions.iter().filter(|r| r.created_at <= step && r.split_at.is_none_or(|s| s > step)).collect()
    }
}

/// The strategy's region tree: SAGG-RIAC's and ACTUATOR-RIAC's, or IAC's
/// regions of SM(t), whose interest is their learning progress and whose
/// mean value their mean prediction error.
fn regions_json(run: &Run) -> RegionsFile {
    let empty = RegionsFile { tree: None, space: None, g_max: None, zeta: None, c1: None, regions: vec![] };
    if let Some(iac) = run.strategy().iac() {
        let mut depth = Vec::with_capacity(iac.regions().len());
        let regions = iac
            .regions()
            .iter()
            .enumerate()
            .map(|(id, r)| {
                // A region's parent comes before it.
                depth.push(r.parent.map_or(0, |p| depth[p] + 1));
                RegionRecord {
                    id,
                    parent: r.parent,
                    depth: depth[id],
                    bounds: r.bounds.intervals().to_vec(),
                    created_at: r.created_at,
                    split_at: r.split_at,
                    split_dim: r.split.map(|s| s.0),
                    split_cut: r.split.map(|s| s.1),
                    children: r.split.map(|s| s.2),
                    samples: r.len(),
                    interest: if r.is_leaf() { iac.progress(id) } else { 0.0 },
                    mean_value: r.mean_error(),
                }
            })
            .collect();
        let space = Some(iac.space().intervals().to_vec());
        return RegionsFile { tree: Some(TreeSpace::Sensorimotor), space, c1: Some(iac.params().c1), regions, ..empty };
    }
    let Some(tree) = run.strategy().regions() else { return empty };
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
    let kind = if run.config().strategy.is_goal_babbling() { TreeSpace::Goal } else { TreeSpace::Motor };
    RegionsFile {
        tree: Some(kind),
        space: Some(tree.space().intervals().to_vec()),
        g_max: Some(tree.params().g_max),
        zeta: Some(tree.params().zeta),
        c1: None,
        regions,
    }
}

/// A run folder for a unit test under the system's temp dir, removed when
/// dropped unless the test failed (then it is kept for a look).
#[cfg(test)]
pub(crate) struct Scratch(RunFolder);

#[cfg(test)]
impl Scratch {
    pub(crate) fn new(name: &str) -> Self {
        // Tests run in parallel, some asking for the same name.
        static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("babble-unit-{}-{n}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let f = RunFolder::new(dir);
        f.prepare(false).unwrap();
        Self(f)
    }
}

#[cfg(test)]
impl std::ops::Deref for Scratch {
    type Target = RunFolder;
    fn deref(&self) -> &RunFolder {
        &self.0
    }
}

#[cfg(test)]
impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for inspection", self.0.dir().display());
        } else {
            let _ = std::fs::remove_dir_all(self.0.dir());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> Scratch {
        Scratch::new(&format!("run-folder-{name}"))
    }

    fn attempt(step: u64) -> Event {
        Event::AttemptFinished {
            step,
            goal: vec![0.1234567890123 * step as f64, -1.0 / 3.0],
            start: vec![0.5, 0.25],
            reached: vec![1.0 / 7.0, 2.0 / 9.0],
            competence: -0.987654321,
            subgoal: None,
            mode: Mode::Interest,
            region: Some(3),
            interest: Some(0.0125),
        }
    }

    #[test]
    fn a_live_csv_file_always_ends_with_a_whole_row() {
        let f = folder("whole-rows");
        let config = Config::new(StrategyKind::SaggRiac, 100).with_dofs(3);
        let mut w = RunWriter::create(&f, &config, &[]).unwrap();
        let goals = f.path(file::GOALS);
        assert!(std::fs::read_to_string(&goals).unwrap().starts_with("step,subgoal,mode,region,goal_0"), "headers at once");
        // Far more bytes than the csv crate's 8 KiB buffer, which used to reach
        // the file mid-row whenever it filled.
        for step in 1..=(ROWS_PER_WRITE as u64 + 100) {
            w.record(&attempt(step)).unwrap();
            let text = std::fs::read(&goals).unwrap();
            assert_eq!(text.last(), Some(&b'\n'), "after row {step}, goals.csv ends mid-row");
        }
        let rows = csv_reader(&goals).unwrap().records().count();
        assert_eq!(rows, ROWS_PER_WRITE, "the rows go to disk {ROWS_PER_WRITE} at a time");
        w.flush().unwrap();
        assert_eq!(csv_reader(&goals).unwrap().records().count(), ROWS_PER_WRITE + 100);
        std::fs::remove_dir_all(f.dir()).unwrap();
    }

    #[test]
    fn a_row_cut_short_by_a_crash_is_not_read() {
        let f = folder("torn-row");
        let path = f.path(file::EVALUATION);
        std::fs::write(&path, "step,mean_error,median_error\n100,0.5,0.4\n200,0.3").unwrap();
        let rows: Vec<(u64, f64, f64)> = csv_reader(&path).unwrap().deserialize().collect::<Result<_, _>>().unwrap();
        assert_eq!(rows, [(100, 0.5, 0.4)]);
        std::fs::remove_dir_all(f.dir()).unwrap();
    }
}
