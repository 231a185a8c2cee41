//! `babble replay`: a run folder again, from its config, seed and intervention log.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::CommonArgs;
use crate::assets;
use crate::intervention::{self, End};
use crate::recording::Sinks;
use crate::run_folder::{RunFolder, file};
use crate::session::{Options, Session};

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
    /// Write no Rerun recording (`recording.rrd`).
    #[arg(long)]
    pub no_recording: bool,
    #[command(flatten)]
    pub common: CommonArgs,
}

pub fn main(args: ReplayArgs) -> Result<()> {
    let assets = assets::locate(args.common.assets.as_deref())?;
    let source = RunFolder::new(&args.run);
    let config = source.read_config()?;
    let log = intervention::read(&source.path(file::INTERVENTIONS))?;
    let goals = assets::test_goals(&assets, &config.evaluation.test_goals)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let mut name = args.run.file_name().unwrap_or_default().to_os_string();
        name.push("-replay");
        args.run.with_file_name(name)
    });
    let folder = RunFolder::new(&out);
    folder.prepare(args.force)?;
    let bar = super::run::progress_bar(config.steps);
    let id = out.file_name().map_or_else(|| config.name.clone(), |n| n.to_string_lossy().into_owned());
    let options = Options { id, recording: (!args.no_recording).then(Sinks::default) };
    let mut session = Session::create(folder, config, goals, &options)?;
    let mut n = 0u64;
    let end = session.replay(&log, None, true, |run| {
        n += 1;
        if n.is_multiple_of(64) {
            bar.set_position(run.steps());
        }
    })?;
    bar.finish_and_clear();
    let summary = session.finish()?;
    let how = match end {
        End::Stopped => "stopped where the log stopped it",
        _ => "finished",
    };
    eprintln!("{}: replayed {} steps with {} interventions, {how}; run folder {}", summary.name, summary.steps, log.len(), out.display());
    Ok(())
}
