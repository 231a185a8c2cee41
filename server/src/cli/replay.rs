//! `babble replay`: a run folder again, from its config, seed and intervention log.

use std::path::PathBuf;

use anyhow::{Context, Result};
use babble_engine::Run;
use clap::Args;

use super::CommonArgs;
use crate::assets;
use crate::intervention::{self, End, LogWriter};
use crate::run_folder::{self, RunWriter};

#[derive(Debug, Clone, Args)]
pub struct ReplayArgs {
    /// The run folder to replay (it needs config.toml; interventions.jsonl if it was steered).
    pub run: PathBuf,
    /// Where to write the replay. Default: RUN-replay.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub common: CommonArgs,
}

pub fn main(args: ReplayArgs) -> Result<()> {
    let assets = assets::locate(args.common.assets.as_deref())?;
    let config_path = args.run.join("config.toml");
    let text = std::fs::read_to_string(&config_path).with_context(|| format!("reading {}", config_path.display()))?;
    let config = assets::to_config(text.parse().with_context(|| format!("parsing {}", config_path.display()))?)
        .with_context(|| format!("{}", config_path.display()))?;
    let log = intervention::read(&args.run.join(intervention::FILE))?;
    let goals = assets::test_goals(&assets, &config.evaluation.test_goals)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let mut name = args.run.file_name().unwrap_or_default().to_os_string();
        name.push("-replay");
        args.run.with_file_name(name)
    });
    run_folder::prepare(&out, args.force)?;
    let bar = super::run::progress_bar(config.steps);
    let mut writer = RunWriter::create(&out, &config)?;
    let mut log_out = LogWriter::create(&out.join(intervention::FILE))?;
    let mut run = Run::new(config, goals)?;
    let mut n = 0u64;
    let end = intervention::drive(&mut run, &log, None, &mut log_out, |e| {
        n += 1;
        if n.is_multiple_of(4096) {
            bar.set_position(e.step());
        }
        writer.record(e)
    })?;
    bar.finish_and_clear();
    let summary = writer.finish(&run)?;
    let how = match end {
        End::Stopped => "stopped where the log stopped it",
        _ => "finished",
    };
    eprintln!(
        "{}: replayed {} steps with {} interventions, {how}; run folder {}",
        summary.name,
        summary.steps,
        log.len(),
        out.display()
    );
    Ok(())
}
