//! `babble window-seed`: the seed μ of McSAGG-RIAC In&Out's control-space
//! window, as the chapter hand-crafts it (§3.1.5): run an experiment with the
//! goal-space constraint only, histogram every synergy value it tried, and
//! take each dimension's fullest bin.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use babble_engine::Run;
use babble_engine::maturation::window::seed_from_histogram;
use clap::Args;

use super::CommonArgs;
use crate::assets;

#[derive(Debug, Args)]
pub struct WindowSeedArgs {
    /// The run whose synergies are histogrammed (an Out run, as in the chapter).
    #[arg(long, default_value = "quadruped-mcsagg-out")]
    preset: String,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Experimentations (default: the preset's).
    #[arg(long)]
    steps: Option<u64>,
    /// Histogram bins per dimension.
    #[arg(long, default_value_t = 20)]
    bins: usize,
    /// Leave out values lying on the bounds of S (where the lower level's
    /// clamping piles them up), so μ is the most used value inside S.
    #[arg(long)]
    interior: bool,
    /// Override a config field (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Write the `[maturation.window]` snippet here (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    common: CommonArgs,
}

pub fn window_seed(args: WindowSeedArgs) -> Result<()> {
    if args.bins == 0 {
        bail!("--bins: must be at least 1");
    }
    let assets = assets::locate(args.common.assets.as_deref())?;
    let mut overrides = vec![format!("seed={}", args.seed)];
    if let Some(s) = args.steps {
        overrides.push(format!("steps={s}"));
    }
    overrides.extend(args.overrides.iter().cloned());
    let config = assets::load_config(&assets, &args.preset, &overrides)?;
    let goals = assets::test_goals(&assets, &config.evaluation.test_goals)?;
    let mut run = Run::new(config.clone(), goals)?;
    let mut events = Vec::new();
    eprintln!("window-seed: running {} seed {} for {} steps…", args.preset, args.seed, config.steps);
    while run.round(&mut events) {
        events.clear();
    }
    let commands = run.learner().commands();
    if commands.is_empty() {
        bail!("{}: the learner keeps no commands to histogram (a synergy body is needed)", args.preset);
    }
    let space = &run.learner().motor_space().bounds;
    let on_bounds = |v: f64, d: usize| v <= space.lo(d) || v >= space.hi(d);
    let clamped = commands.iter().map(|c| c.iter().enumerate().filter(|&(d, &v)| on_bounds(v, d)).count()).sum::<usize>();
    let total = commands.len() * space.dims();
    eprintln!("window-seed: {:.1} % of the synergy values lie on the bounds of S", 100.0 * clamped as f64 / total as f64);
    let mu = if args.interior {
        // Per dimension, the values strictly inside S only.
        (0..space.dims())
            .map(|d| {
                let inside: Vec<[f64; 1]> = commands.iter().map(|c| [c[d]]).filter(|v| !on_bounds(v[0], d)).collect();
                let dim = babble_engine::space::Bounds::new(vec![[space.lo(d), space.hi(d)]]);
                seed_from_histogram(inside.iter().map(|v| &v[..]), &dim, args.bins)[0]
            })
            .collect()
    } else {
        seed_from_histogram(commands.iter().copied(), space, args.bins)
    };
    let values: Vec<String> = mu.iter().map(|v| format!("{v:.6}")).collect();
    let text = format!(
        "# μ: the fullest of {} bins per synergy dimension over the {} synergies{} of\n# babble window-seed --preset {} --seed {} --steps {} --bins {}{}\n[maturation.window]\nmu = [{}]\n",
        args.bins,
        commands.len(),
        if args.interior { " (values on the bounds of S left out)" } else { "" },
        args.preset,
        args.seed,
        config.steps,
        args.bins,
        if args.interior { " --interior" } else { "" },
        values.join(", ")
    );
    match args.out {
        Some(p) => std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?,
        None => print!("{text}"),
    }
    Ok(())
}
