//! `babble run`: one experiment into a run folder.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Result;
use babble_engine::Config;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::CommonArgs;
use crate::assets;
use crate::recording::Sinks;
use crate::run_folder::{RunFolder, Summary};
use crate::session::{Options, Session};

#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Preset name (see `babble presets`), e.g. arm15-sagg-riac.
    #[arg(long)]
    pub preset: String,
    /// Step budget: micro-actions for the arm, experimentations for episodic bodies.
    #[arg(long)]
    pub steps: Option<u64>,
    /// Random seed (default 1); the same preset, overrides and seed give the
    /// same run folder.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run folder. Default: runs/PRESET-sSEED.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a config field: --set reaching.timeout=200 (repeatable; applied
    /// after --steps and --seed, so it wins over them).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Replace an earlier run in the same folder.
    #[arg(long)]
    pub force: bool,
    /// Write no Rerun recording (`recording.rrd`).
    #[arg(long)]
    pub no_recording: bool,
    /// No progress bar and no closing line.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub common: CommonArgs,
}

pub fn main(args: RunArgs) -> Result<()> {
    let assets = assets::locate(args.common.assets.as_deref())?;
    let mut overrides = vec![format!("seed={}", args.seed.unwrap_or(1))];
    if let Some(steps) = args.steps {
        overrides.push(format!("steps={steps}"));
    }
    overrides.extend(args.overrides.iter().cloned());
    let config = assets::load_config(&assets, &args.preset, &overrides)?;
    let goals = assets::test_goals(&assets, &config.evaluation.test_goals)?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{}-s{}", args.preset, config.seed)));
    let folder = RunFolder::new(&out);
    folder.prepare(args.force)?;
    let bar = if args.quiet { ProgressBar::hidden() } else { progress_bar(config.steps) };
    let started = Instant::now();
    let summary = execute(config, goals, &folder, !args.no_recording, |steps| bar.set_position(steps))?;
    bar.finish_and_clear();
    if args.quiet {
        return Ok(());
    }
    let secs = started.elapsed().as_secs_f64();
    eprintln!(
        "{}: {} steps in {:.2} s ({:.0} steps/s); final test error {}; run folder {}",
        summary.name,
        summary.steps,
        secs,
        summary.steps as f64 / secs.max(1e-9),
        summary.final_evaluation.map_or("n/a".into(), |e| format!("mean {:.3}, median {:.3}", e.mean, e.median)),
        out.display()
    );
    Ok(())
}

/// Runs `config` to the end into the (prepared) `folder`, with its Rerun
/// recording if `recording`, calling `progress` with the step count now and then.
pub fn execute(config: Config, goals: Vec<Vec<f64>>, folder: &RunFolder, recording: bool, mut progress: impl FnMut(u64)) -> Result<Summary> {
    let id = folder.dir().file_name().map_or_else(|| config.name.clone(), |n| n.to_string_lossy().into_owned());
    let options = Options { id, recording: recording.then(Sinks::default) };
    let mut session = Session::create(folder.clone(), config, goals, &options)?;
    let mut last = Instant::now();
    while session.round()? {
        if last.elapsed() > Duration::from_millis(100) {
            progress(session.run().steps());
            last = Instant::now();
        }
    }
    progress(session.run().steps());
    session.finish()
}

pub(crate) fn progress_bar(len: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {human_pos}/{human_len} steps  {per_sec}  eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}
