//! The `babble` command line.

mod compare;
mod replay;
mod reproduce;
mod run;
mod slurm;
mod window_seed;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

pub use compare::CompareArgs;
pub use reproduce::{Claims, ReproduceArgs};
pub use run::{RunArgs, execute};

/// Curiosity-driven learning of sensorimotor skills (SAGG-RIAC and its
/// baselines): a dashboard server to watch and steer learners live, single
/// headless runs into run folders, replays of steered runs, and comparisons of
/// strategies over seeds with the chapter's figures.
#[derive(Debug, Parser)]
#[command(name = "babble", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the dashboard (http://127.0.0.1:8080/) with a 15-DOF SAGG-RIAC
    /// arm already learning; experiments are created, watched and steered there
    /// or through the JSON API (/api/openapi.json).
    Serve(crate::serve::ServeArgs),
    /// Run a run folder again from its config, seed and intervention log into
    /// a new folder; the files come out byte for byte the same.
    Replay(replay::ReplayArgs),
    /// Run one experiment from a preset into a run folder.
    Run(RunArgs),
    /// Run a grid of strategies × DOFs × seeds in parallel and compare them
    /// (table with significance tests, error curves, goal histograms).
    Compare(CompareArgs),
    /// Run every comparison behind the chapter's figures and write one report
    /// (report.md, report.html): each claim of the chapter, what was measured,
    /// the test and a verdict. Resumable: finished runs are kept.
    Reproduce(ReproduceArgs),
    /// Compute the seed μ of McSAGG-RIAC In&Out's control-space window from
    /// the synergies an Out run tried (§3.1.5), as a `[maturation.window]` snippet.
    WindowSeed(window_seed::WindowSeedArgs),
    /// List the presets.
    Presets(CommonArgs),
    /// Print a preset's resolved config (after --set overrides) as TOML.
    Show {
        /// Preset name, e.g. arm15-sagg-riac.
        preset: String,
        /// Override a config field: --set modes.p1=0.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        #[command(flatten)]
        common: CommonArgs,
    },
    /// Write a test-goal set: N points uniform in the half disc x ≥ 0 of radius R
    /// (the arm's reachable area), as x,y CSV.
    TestGoals {
        #[arg(long, default_value_t = 100)]
        n: usize,
        #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
        radius: f64,
        #[arg(long, default_value_t = 2012)]
        seed: u64,
        /// Uniform in a box instead of the arm's half disc: lo,hi per dimension,
        /// e.g. `--box=-5,5,-4,4,-1,1` (u, v, θ of the quadruped).
        #[arg(long = "box", value_delimiter = ',', allow_negative_numbers = true)]
        bounds: Option<Vec<f64>>,
        /// Output file (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// The assets folder (presets, test goals). Default: $BABBLE_ASSETS, ./assets,
    /// or the source tree's.
    #[arg(long, value_name = "DIR", global = true)]
    pub assets: Option<PathBuf>,
}

/// `--steps`: a whole number ≥ 1, said so when it is not (clap alone would
/// take `-5` for an unknown flag).
fn step_budget(s: &str) -> Result<u64, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n >= 1 => u64::try_from(n).map_err(|_| format!("{n} steps is more than {}", u64::MAX)),
        Ok(n) => Err(format!("the step budget must be at least 1, not {n}")),
        Err(_) => Err(format!("the step budget is a whole number of steps (say 200000), not `{s}`")),
    }
}

pub fn main(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Serve(args) => crate::serve::main(args),
        Command::Replay(args) => replay::main(args),
        Command::Run(args) => run::main(args),
        Command::Compare(args) => compare::main(args),
        Command::Reproduce(args) => reproduce::main(args),
        Command::WindowSeed(args) => window_seed::window_seed(args),
        Command::Presets(common) => {
            let assets = crate::assets::locate(common.assets.as_deref())?;
            for name in crate::assets::preset_names(&assets)? {
                println!("{name}");
            }
            Ok(())
        }
        Command::Show { preset, overrides, common } => {
            let assets = crate::assets::locate(common.assets.as_deref())?;
            let config = crate::assets::load_config(&assets, &preset, &overrides)?;
            print!("{}", toml::to_string(&config)?);
            Ok(())
        }
        Command::TestGoals { n, radius, seed, bounds, out } => {
            use rand::SeedableRng;
            if n == 0 {
                anyhow::bail!("--n: must be at least 1");
            }
            let mut rng = babble_engine::Rng::seed_from_u64(seed);
            let text = match bounds {
                Some(b) => {
                    if b.is_empty() || b.len() % 2 != 0 || b.chunks(2).any(|c| !(c[0].is_finite() && c[1].is_finite() && c[0] < c[1])) {
                        anyhow::bail!("--box: lo,hi pairs with lo < hi, one per dimension (got {b:?})");
                    }
                    let space = babble_engine::space::Bounds::new(b.chunks(2).map(|c| [c[0], c[1]]).collect());
                    let names = ["u", "v", "theta"];
                    let header: Vec<String> = (0..space.dims()).map(|d| names.get(d).map_or(format!("x{d}"), |s| s.to_string())).collect();
                    let mut text = header.join(",") + "\n";
                    for g in babble_engine::evaluation::box_goals(n, &space, &mut rng) {
                        text.push_str(&g.iter().map(f64::to_string).collect::<Vec<_>>().join(","));
                        text.push('\n');
                    }
                    text
                }
                None => {
                    if !(radius.is_finite() && radius > 0.0) {
                        anyhow::bail!("--radius: {radius} must be a finite number > 0");
                    }
                    let mut text = String::from("x,y\n");
                    for [x, y] in babble_engine::evaluation::half_disc_goals(n, radius, &mut rng) {
                        text.push_str(&format!("{x},{y}\n"));
                    }
                    text
                }
            };
            match out {
                Some(path) => std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?,
                None => print!("{text}"),
            }
            Ok(())
        }
    }
}
