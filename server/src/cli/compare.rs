//! `babble compare`: strategies × DOFs × seeds, in parallel, then the table and
//! the chapter's figures (Fig. 7 error curves, Fig. 6 goal histograms).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Context, Result, bail};
use babble_engine::config::BodyKind;
use babble_engine::evaluation::EvaluationPoint;
use babble_engine::strategy::StrategyKind;
use clap::Args;
use rayon::prelude::*;

use super::CommonArgs;
use super::run::{execute, progress_bar};
use super::slurm::{self, SlurmArgs, Submitted, Task};
use crate::assets;
use crate::report::plots::{self, CurvePanel, HistogramWindow, Series};
use crate::report::stats::{mean_sd, one_way_anova, welch_t_test};
use crate::run_folder::{RegionsFile, RunFolder, Summary};

#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// Strategies to compare, comma-separated: each fills {strategy} of
    /// --template, so any preset suffix works (mcsagg-riac, mcsagg-goal,
    /// mcsagg-control, mcsagg-all name McSAGG-RIAC and its variants).
    #[arg(long, value_delimiter = ',', default_value = "sagg-riac,sagg-random,actuator-random,actuator-riac")]
    pub strategies: Vec<String>,
    /// Arm sizes, comma-separated. With a --template that has no {dofs}, an
    /// arm preset's size is set to each as `arm.dofs` (any size from 1 to 64);
    /// other bodies run once per seed, under their own DOF.
    #[arg(long, value_delimiter = ',', default_value = "7,15,30")]
    pub dofs: Vec<usize>,
    /// Number of seeds per strategy and DOF: --first-seed and the N − 1 after it.
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// The first seed of the range (tune on 11–15, say, and report on 1–5,
    /// so that what was chosen is not judged on the seeds it was chosen on).
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub first_seed: u64,
    /// Step budget of every run (default: the presets').
    #[arg(long, value_parser = super::step_budget, allow_negative_numbers = true)]
    pub steps: Option<u64>,
    /// Preset name pattern; {dofs} and {strategy} are filled in. Without
    /// {dofs} (say `arm15-{strategy}`), --dofs sets `arm.dofs` instead.
    #[arg(long, default_value = "arm{dofs}-{strategy}")]
    pub template: String,
    /// Output folder: runs/ with one run folder per run, then the table and plots.
    #[arg(long, value_name = "DIR", default_value = "runs/compare")]
    pub out: PathBuf,
    /// Override a config field of every run (repeatable; wins over --steps and
    /// the seed).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Replace earlier runs in the output folder.
    #[arg(long)]
    pub force: bool,
    /// Keep finished runs whose folder holds the same config (an interrupted
    /// or extended comparison picks up where it stopped); rerun the others.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Write no Rerun recording (`recording.rrd`) in the run folders.
    #[arg(long)]
    pub no_recording: bool,
    /// No progress bar, and the table goes only to compare.md.
    #[arg(long, short)]
    pub quiet: bool,
    /// The progress bar, but the table only to compare.md (for a driver of
    /// several comparisons, as `babble reproduce`).
    #[arg(skip)]
    pub bar_only: bool,
    #[command(flatten)]
    pub slurm: SlurmArgs,
    #[command(flatten)]
    pub common: CommonArgs,
}

struct Cell {
    strategy: String,
    dofs: usize,
    seed: u64,
    body: BodyKind,
    dir: PathBuf,
    /// The preset and the overrides its run takes (seed, steps, size, --set).
    preset: String,
    overrides: Vec<String>,
}

struct Outcome {
    summary: Summary,
    curve: Vec<EvaluationPoint>,
}

pub fn main(args: CompareArgs) -> Result<()> {
    compare(&args).map(drop)
}

/// One finished run of a comparison.
pub struct Finished {
    /// The strategy as the comparison names it (the template's {strategy}).
    pub strategy: String,
    pub dofs: usize,
    pub seed: u64,
    pub summary: Summary,
    pub curve: Vec<EvaluationPoint>,
}

/// What a comparison did: its runs, and how many of them it found finished
/// in the output folder (`--resume`) instead of running them. With
/// `--slurm-dry-run`, no runs: `script` is the job array to submit.
pub struct Comparison {
    pub runs: Vec<Finished>,
    pub reused: usize,
    pub script: Option<PathBuf>,
}

/// Runs the comparison `args` describes and writes its table, files and
/// figures into `args.out`.
pub fn compare(args: &CompareArgs) -> Result<Comparison> {
    let assets = assets::locate(args.common.assets.as_deref())?;
    let presets = assets::preset_names(&assets)?;
    for s in &args.strategies {
        let fits = |d: &usize| presets.contains(&args.template.replace("{dofs}", &d.to_string()).replace("{strategy}", s));
        // A named strategy goes on to the per-preset check, which names the missing preset.
        if StrategyKind::parse(s).is_none() && !args.dofs.iter().any(fits) {
            let known: Vec<&str> = StrategyKind::ALL.iter().map(|k| k.as_str()).chain(["mcsagg-goal", "mcsagg-control", "mcsagg-all"]).collect();
            bail!("unknown strategy `{s}`: no preset matches --template {} (e.g. {})", args.template, known.join(", "));
        }
    }
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    if args.slurm.enabled() {
        args.slurm.settings()?; // a bad Slurm config fails before anything runs
    }
    let Some(last_seed) = args.first_seed.checked_add(args.seeds - 1) else {
        bail!("--first-seed {} with --seeds {} passes the largest seed", args.first_seed, args.seeds);
    };
    let mut cells = Vec::new();
    let mut configs = Vec::new();
    // Without {dofs} in the template, one preset serves every size.
    let sized = !args.template.contains("{dofs}");
    for &dofs in &args.dofs {
        for strategy in &args.strategies {
            let preset = args.template.replace("{dofs}", &dofs.to_string()).replace("{strategy}", strategy);
            for seed in args.first_seed..=last_seed {
                let mut o = vec![format!("seed={seed}")];
                if let Some(steps) = args.steps {
                    o.push(format!("steps={steps}"));
                }
                o.extend(args.overrides.iter().cloned());
                let mut config = assets::load_config(&assets, &preset, &o)?;
                // Only an arm has a size to set; another body without {dofs}
                // in the template runs once, under its own degrees of freedom.
                let arm = matches!(config.body, BodyKind::Arm | BodyKind::EpisodicArm);
                let sized = sized && arm;
                if sized {
                    o.insert(o.len() - args.overrides.len(), format!("arm.dofs={dofs}"));
                    config = assets::load_config(&assets, &preset, &o)?;
                }
                let dofs = if !arm && !args.template.contains("{dofs}") { config.dofs() } else { dofs };
                if cells.iter().any(|c: &Cell| c.strategy == *strategy && c.dofs == dofs && c.seed == seed) {
                    continue;
                }
                let goals = assets::test_goals(&assets, &config.evaluation.test_goals)?;
                let name = if sized { format!("{preset}-{dofs}dof-s{seed}") } else { format!("{preset}-s{seed}") };
                let dir = args.out.join("runs").join(name);
                let finished = args.resume.then(|| finished_run(&dir, &config)).flatten();
                if finished.is_none() {
                    RunFolder::new(&dir).prepare(args.force || args.resume)?;
                }
                cells.push(Cell { strategy: strategy.clone(), dofs, seed, body: config.body, dir, preset: preset.clone(), overrides: o });
                configs.push((config, goals, finished));
            }
        }
    }
    let reused = configs.iter().filter(|c| c.2.is_some()).count();
    let total: u64 = configs.iter().filter(|c| c.2.is_none()).map(|(c, _, _)| c.steps).sum();
    let on_slurm = args.slurm.enabled() && total > 0;
    if on_slurm {
        let todo: Vec<usize> = (0..cells.len()).filter(|&i| configs[i].2.is_none()).collect();
        if !todo.is_empty() {
            let tasks: Vec<Task> = todo.iter().map(|&i| task(&cells[i], args, &assets)).collect::<Result<_>>()?;
            let name = args.out.file_name().map_or("compare".into(), |n| n.to_string_lossy().into_owned());
            let job = match slurm::run_array(&name, &args.out, &tasks, &args.slurm)? {
                Submitted::DryRun(script) => return Ok(Comparison { runs: Vec::new(), reused, script: Some(script) }),
                Submitted::Ended { job } => job,
            };
            let mut failed = Vec::new();
            let mut failures = None;
            for (k, &i) in todo.iter().enumerate() {
                configs[i].2 = finished_run(&cells[i].dir, &configs[i].0);
                if configs[i].2.is_none() {
                    let why = failures.get_or_insert_with(|| slurm::Failures::of(&job, &args.out)).why(k);
                    failed.push(format!("task {k}, {}: {why}", cells[i].dir.display()));
                }
            }
            if !failed.is_empty() {
                bail!(
                    "{} of {} Slurm tasks left no finished run:\n  {}\nRun the same command again to submit those alone (finished runs are kept).",
                    failed.len(),
                    todo.len(),
                    failed.join("\n  ")
                );
            }
        }
    }
    let bar = if args.quiet { indicatif::ProgressBar::hidden() } else { progress_bar(total) };
    let done = AtomicU64::new(0);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.jobs.unwrap_or(0)).build()?;
    let started = std::time::Instant::now();
    let outcomes: Vec<Outcome> = pool.install(|| {
        cells
            .par_iter()
            .zip(configs.into_par_iter())
            .map(|(cell, (config, goals, finished))| {
                if let Some(summary) = finished {
                    return Ok(Outcome { summary, curve: read_curve(&cell.dir)? });
                }
                let mut seen = 0;
                let summary = execute(config, goals, &RunFolder::new(&cell.dir), !args.no_recording, |s, _| {
                    bar.set_position(done.fetch_add(s - seen, Ordering::Relaxed) + s - seen);
                    seen = s;
                })?;
                let curve = read_curve(&cell.dir)?;
                Ok(Outcome { summary, curve })
            })
            .collect::<Result<_>>()
    })?;
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    let mut report = Report::new(&cells, &outcomes);
    report.markdown.push_str(&stages_table(&cells, &outcomes, &args.out)?);
    report.markdown.push_str(&plot_reached(&args.out, &cells, args.first_seed)?);
    report.write(&args.out)?;
    plot_curves(&args.out, &report, cells.first().map_or(BodyKind::Arm, |c| c.body))?;
    plot_histograms(&args.out, &cells, args.first_seed)?;
    if !args.quiet && !args.bar_only {
        print!("{}", report.markdown);
    }
    let place = if on_slurm { "as Slurm tasks, waited for" } else { "run" };
    eprintln!("{} runs ({reused} reused), {} steps {place} in {:.1} s; report in {}", cells.len(), total, secs, args.out.display());
    let runs = cells
        .into_iter()
        .zip(outcomes)
        .map(|(c, o)| Finished { strategy: c.strategy, dofs: c.dofs, seed: c.seed, summary: o.summary, curve: o.curve })
        .collect();
    Ok(Comparison { runs, reused, script: None })
}

/// The Slurm task that runs `cell`: `babble run` of its preset and
/// overrides into its folder, as the comparison would run it here.
fn task(cell: &Cell, args: &CompareArgs, assets: &Path) -> Result<Task> {
    let dir = std::path::absolute(&cell.dir)?;
    let mut a: Vec<String> = ["run", "--preset", &cell.preset, "--force", "--quiet", "--out"].map(String::from).into();
    a.push(dir.to_string_lossy().into_owned());
    a.push("--assets".into());
    a.push(std::path::absolute(assets)?.to_string_lossy().into_owned());
    if args.no_recording {
        a.push("--no-recording".into());
    }
    for o in &cell.overrides {
        a.push("--set".into());
        a.push(o.clone());
    }
    Ok(Task { args: a })
}

/// For playground runs, the stages of Table 1 per strategy: how many runs
/// show each, when it began (median and range over the runs that show it),
/// the share in the chapter's order (1 → 2 → 3), and the orders seen (the
/// chapter: "two developmental sequences are never exactly the same").
/// Writes `stages.csv` (a row per run); empty without playground runs.
fn stages_table(cells: &[Cell], outcomes: &[Outcome], out: &Path) -> Result<String> {
    /// One run's stages: where stages 1–3 began, the order they came in, whether it is the chapter's.
    struct Stages {
        from: Vec<Option<u64>>,
        order: String,
        in_order: bool,
    }
    let mut csv = String::from("strategy,seed,actions,stage_1_from,stage_2_from,stage_3_from,order,in_chapter_order\n");
    let mut by: BTreeMap<&str, Vec<Stages>> = BTreeMap::new();
    let mut strategies: Vec<&str> = Vec::new();
    for (c, o) in cells.iter().zip(outcomes) {
        let Some(p) = &o.summary.playground else { continue };
        let from: Vec<Option<u64>> = (1..=3).map(|k| p.stages.iter().find(|s| s.stage == k).map(|s| s.from)).collect();
        let mut seen: Vec<(u64, u32)> = p.stages.iter().map(|s| (s.from, s.stage)).collect();
        seen.sort();
        let order = if seen.is_empty() { "none".to_owned() } else { seen.iter().map(|s| s.1.to_string()).collect::<Vec<_>>().join("→") };
        let cell = |v: Option<u64>| v.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(csv, "{},{},{},{},{},{},{order},{}", c.strategy, c.seed, p.actions, cell(from[0]), cell(from[1]), cell(from[2]), p.in_chapter_order);
        if !strategies.contains(&c.strategy.as_str()) {
            strategies.push(&c.strategy);
        }
        by.entry(&c.strategy).or_default().push(Stages { from, order, in_order: p.in_chapter_order });
    }
    if by.is_empty() {
        return Ok(String::new());
    }
    std::fs::write(out.join("stages.csv"), csv)?;
    let mut md = String::from(
        "\n### Developmental stages (Table 1)\n\n| strategy | runs | in the chapter's order (1 → 2 → 3) | stage 1 begins: runs, median (min–max) | stage 2 | stage 3 | orders seen |\n|---|---|---|---|---|---|---|\n",
    );
    for s in strategies {
        let runs = &by[s];
        let ordered = runs.iter().filter(|r| r.in_order).count();
        let mut row = format!("| {s} | {} | {ordered} ({:.0} %) |", runs.len(), 100.0 * ordered as f64 / runs.len() as f64);
        for k in 0..3 {
            let mut v: Vec<u64> = runs.iter().filter_map(|r| r.from[k]).collect();
            v.sort_unstable();
            if v.is_empty() {
                row.push_str(" 0 |");
            } else {
                let median = if v.len() % 2 == 1 { v[v.len() / 2] as f64 } else { (v[v.len() / 2 - 1] + v[v.len() / 2]) as f64 / 2.0 };
                let _ = write!(row, " {}, {median:.0} ({}–{}) |", v.len(), v[0], v[v.len() - 1]);
            }
        }
        let mut orders: BTreeMap<&str, usize> = BTreeMap::new();
        for r in runs {
            *orders.entry(&r.order).or_default() += 1;
        }
        let mut orders: Vec<(&str, usize)> = orders.into_iter().collect();
        orders.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        let listed: Vec<String> = orders.iter().map(|(o, n)| format!("{o} ×{n}")).collect();
        let _ = writeln!(row, " {} |", listed.join(", "));
        md.push_str(&row);
    }
    md.push_str("\nA stage begins where its pattern is first significantly more frequent than under random action choice (binomial test on windows of 200 actions; babble-engine's `developmental_stages`). Files: `stages.csv`, each run's `fig2-behaviour.png`.\n");
    Ok(md)
}

/// The summary of a finished run in `dir`, if its config is `config`.
fn finished_run(dir: &Path, config: &babble_engine::Config) -> Option<Summary> {
    let old: babble_engine::Config = toml::from_str(&std::fs::read_to_string(dir.join("config.toml")).ok()?).ok()?;
    if &old != config {
        return None;
    }
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()
}

fn read_curve(dir: &Path) -> Result<Vec<EvaluationPoint>> {
    let mut r = csv::Reader::from_path(dir.join("evaluation.csv"))?;
    r.deserialize::<(u64, f64, f64)>().map(|row| row.map(|(step, mean, median)| EvaluationPoint { step, mean, median }).map_err(Into::into)).collect()
}

/// The aggregated comparison.
struct Report {
    /// (dofs, strategy) → final mean errors over seeds.
    finals: BTreeMap<(usize, String), Vec<f64>>,
    /// (dofs, strategy) → step → errors over seeds.
    curves: BTreeMap<(usize, String), BTreeMap<u64, Vec<f64>>>,
    /// (dofs, strategy) → share of own goals in the reachable area, per run.
    shares: BTreeMap<(usize, String), Vec<f64>>,
    strategies: Vec<String>,
    per_run: String,
    markdown: String,
}

impl Report {
    fn new(cells: &[Cell], outcomes: &[Outcome]) -> Self {
        let mut finals: BTreeMap<(usize, String), Vec<f64>> = BTreeMap::new();
        let mut curves: BTreeMap<(usize, String), BTreeMap<u64, Vec<f64>>> = BTreeMap::new();
        let mut shares: BTreeMap<(usize, String), Vec<f64>> = BTreeMap::new();
        let mut strategies: Vec<String> = Vec::new();
        let mut per_run = String::from("strategy,dofs,seed,steps,final_mean_error,final_median_error,goals,goals_reachable_fraction\n");
        for (c, o) in cells.iter().zip(outcomes) {
            if !strategies.contains(&c.strategy) {
                strategies.push(c.strategy.clone());
            }
            let key = (c.dofs, c.strategy.clone());
            let fe = o.summary.final_evaluation;
            if let Some(e) = fe {
                finals.entry(key.clone()).or_default().push(e.mean);
            }
            for p in &o.curve {
                curves.entry(key.clone()).or_default().entry(p.step).or_default().push(p.mean);
            }
            if let Some(f) = o.summary.goals_reachable_fraction {
                shares.entry(key.clone()).or_default().push(f);
            }
            let _ = writeln!(
                per_run,
                "{},{},{},{},{},{},{},{}",
                c.strategy,
                c.dofs,
                c.seed,
                o.summary.steps,
                fe.map_or(String::new(), |e| e.mean.to_string()),
                fe.map_or(String::new(), |e| e.median.to_string()),
                o.summary.goals,
                o.summary.goals_reachable_fraction.map_or(String::new(), |f| f.to_string())
            );
        }
        let mut r = Self { finals, curves, shares, strategies, per_run, markdown: String::new() };
        r.markdown = r.table();
        r
    }

    /// Mean ± sd of the final error per strategy and DOF, Welch's t-test of each
    /// strategy against the best one, a one-way ANOVA across strategies, and
    /// the share of the strategy's own goals that fell in the reachable area
    /// (mean and range over seeds; "—" where the body has no such area or the
    /// strategy chooses no goals).
    fn table(&self) -> String {
        let mut dofs: Vec<usize> = self.finals.keys().map(|(d, _)| *d).collect();
        dofs.dedup();
        let mut md = String::from(
            "| DOF | strategy | n | final test error (mean ± sd) | rank | Welch p vs best | own goals in the reachable area (mean, min–max) |\n|---|---|---|---|---|---|---|\n",
        );
        let mut anovas = String::new();
        for d in dofs {
            let mut rows: Vec<(&String, &Vec<f64>, f64, f64)> = self
                .strategies
                .iter()
                .filter_map(|s| self.finals.get(&(d, s.clone())).map(|v| (s, v)))
                .map(|(s, v)| {
                    let (m, sd) = mean_sd(v);
                    (s, v, m, sd)
                })
                .collect();
            rows.sort_by(|a, b| a.2.total_cmp(&b.2));
            let best = rows.first().map(|r| r.1.clone()).unwrap_or_default();
            for (rank, (s, v, m, sd)) in rows.iter().enumerate() {
                let p = if rank == 0 { "—".to_owned() } else { welch_t_test(&best, v).map_or("n/a".into(), |t| format!("{:.3}", t.p)) };
                let share = match self.shares.get(&(d, (*s).clone())) {
                    Some(f) if !f.is_empty() => {
                        let (lo, hi) = f.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
                        format!("{:.3} ({lo:.2}–{hi:.2})", mean_sd(f).0)
                    }
                    _ => "—".to_owned(),
                };
                let _ = writeln!(md, "| {d} | {s} | {} | {m:.3} ± {sd:.3} | {} | {p} | {share} |", v.len(), rank + 1);
            }
            let groups: Vec<&[f64]> = rows.iter().map(|r| r.1.as_slice()).collect();
            if let Some(a) = one_way_anova(&groups) {
                let _ = writeln!(anovas, "- {d} DOF: one-way ANOVA across strategies F({}, {}) = {:.2}, p = {:.2e}", a.df_between, a.df_within, a.f, a.p);
            }
        }
        if !anovas.is_empty() {
            md.push('\n');
            md.push_str(&anovas);
        }
        md
    }

    fn write(&self, out: &Path) -> Result<()> {
        std::fs::write(out.join("runs.csv"), &self.per_run)?;
        std::fs::write(out.join("compare.md"), &self.markdown)?;
        let mut curves = String::from("strategy,dofs,step,mean_error,sd_error,seeds\n");
        for ((d, s), by_step) in &self.curves {
            for (step, v) in by_step {
                let (m, sd) = mean_sd(v);
                let _ = writeln!(curves, "{s},{d},{step},{m},{sd},{}", v.len());
            }
        }
        std::fs::write(out.join("curves.csv"), curves)?;
        Ok(())
    }
}

/// Fig. 7: test error over steps, one panel per DOF, mean ± sd over seeds.
fn plot_curves(out: &Path, report: &Report, body: BodyKind) -> Result<()> {
    let unit = match body {
        BodyKind::Arm => "micro-actions",
        BodyKind::EpisodicArm | BodyKind::Quadruped => "experimentations",
        BodyKind::Playground => "actions",
    };
    let mut dofs: Vec<usize> = report.curves.keys().map(|(d, _)| *d).collect();
    dofs.dedup();
    let panels: Vec<CurvePanel> = dofs
        .iter()
        .map(|&d| CurvePanel {
            title: format!("{d} DOF"),
            x_label: unit.into(),
            y_label: "mean test error".into(),
            series: report
                .strategies
                .iter()
                .filter_map(|s| report.curves.get(&(d, s.clone())).map(|c| (s, c)))
                .map(|(s, by_step)| {
                    let stats: Vec<(f64, f64, f64)> = by_step
                        .iter()
                        .map(|(step, v)| {
                            let (m, sd) = mean_sd(v);
                            (*step as f64, m, sd)
                        })
                        .collect();
                    Series {
                        label: s.clone(),
                        x: stats.iter().map(|t| t.0).collect(),
                        mean: stats.iter().map(|t| t.1).collect(),
                        sd: stats.iter().map(|t| t.2).collect(),
                    }
                })
                .collect(),
        })
        .collect();
    if panels.is_empty() {
        return Ok(());
    }
    plots::error_curves(&out.join("fig7-error-curves"), "Error on the test goals (mean ± sd over seeds)", &panels)
}

/// Fig. 6: for the first seed of SAGG-RIAC (and of McSAGG-RIAC and its
/// variants) at each DOF, the goal histogram in four windows of the goal
/// sequence, with the leaves at the end of each window.
fn plot_histograms(out: &Path, cells: &[Cell], first_seed: u64) -> Result<()> {
    for c in cells.iter().filter(|c| c.seed == first_seed) {
        let stem = match c.strategy.as_str() {
            "sagg-riac" => format!("fig6-goals-{}dof", c.dofs),
            s if s.starts_with("mcsagg") => format!("fig6-goals-{s}-{}dof", c.dofs),
            _ => continue,
        };
        goal_histogram(&c.dir, &out.join(stem), &format!("{} goals, {} DOF", c.strategy.to_uppercase(), c.dofs))?;
    }
    Ok(())
}

/// Fig. 14: for runs that keep every experimentation (the quadruped's
/// `experimentations.csv`), the (u, v) reached by each strategy's first seed —
/// histograms over [−10, 10]², the chapter's estimate of the reachable area —
/// and, for every run, how far it got. Returns a Markdown section for
/// compare.md (empty without such runs).
fn plot_reached(out: &Path, cells: &[Cell], first_seed: u64) -> Result<String> {
    let mut windows = Vec::new();
    let mut extents: BTreeMap<(usize, String), Vec<Extent>> = BTreeMap::new();
    for c in cells {
        let path = c.dir.join("experimentations.csv");
        // Fig. 14 is the quadruped's: (u, v, θ) outcomes.
        if c.body != BodyKind::Quadruped || !path.is_file() {
            continue;
        }
        let mut reader = csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
        let header = reader.headers()?.clone();
        let col = |n: &str| header.iter().position(|h| h == n);
        let (Some(u), Some(v), Some(t)) = (col("outcome_0"), col("outcome_1"), col("outcome_2")) else { continue };
        let mut reached = Vec::new();
        for row in reader.records() {
            let row = row?;
            reached.push([row[u].parse::<f64>()?, row[v].parse::<f64>()?, row[t].parse::<f64>()?]);
        }
        extents.entry((c.dofs, c.strategy.clone())).or_default().push(Extent::of(&reached));
        if c.seed == first_seed {
            windows.push(HistogramWindow { title: c.strategy.clone(), goals: reached.iter().map(|r| [r[0], r[1]]).collect(), regions: Vec::new() });
        }
    }
    if extents.is_empty() {
        return Ok(String::new());
    }
    if !windows.is_empty() {
        plots::goal_histogram(
            &out.join("fig14-reached"),
            &format!("Reached (u, v), seed {first_seed} (Fig. 14)"),
            [[-10.0, 10.0], [-10.0, 10.0]],
            &windows,
            None,
            (40, 40),
        )?;
    }
    let mut md = String::from(
        "\n## Explored area (Fig. 14)\n\nReached positions of every experimentation (mean ± sd over the n runs that kept them): the 1st–99th percentile range of u and v, the largest |θ|, and the area of the (u, v) cells of 0.5 × 0.5 visited at least once.\n\n| DOF | strategy | n | u range (p1 – p99) | v range (p1 – p99) | max abs θ | (u, v) area visited |\n|---|---|---|---|---|---|---|\n",
    );
    for ((d, s), e) in &extents {
        let f = |get: fn(&Extent) -> f64| {
            let (m, sd) = mean_sd(&e.iter().map(get).collect::<Vec<_>>());
            if e.len() > 1 { format!("{m:.2} ± {sd:.2}") } else { format!("{m:.2}") }
        };
        let _ = writeln!(
            md,
            "| {d} | {s} | {} | [{}, {}] | [{}, {}] | {} | {} |",
            e.len(),
            f(|e| e.u.0),
            f(|e| e.u.1),
            f(|e| e.v.0),
            f(|e| e.v.1),
            f(|e| e.theta),
            f(|e| e.area)
        );
    }
    Ok(md)
}

/// How far a run's experimentations went.
struct Extent {
    u: (f64, f64),
    v: (f64, f64),
    theta: f64,
    area: f64,
}

impl Extent {
    fn of(reached: &[[f64; 3]]) -> Self {
        let pct = |d: usize, q: f64| {
            let mut v: Vec<f64> = reached.iter().map(|r| r[d]).collect();
            v.sort_by(f64::total_cmp);
            v.get(((v.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(f64::NAN)
        };
        let cells: std::collections::BTreeSet<(i64, i64)> = reached.iter().map(|r| ((r[0] / 0.5).floor() as i64, (r[1] / 0.5).floor() as i64)).collect();
        Self {
            u: (pct(0, 0.01), pct(0, 0.99)),
            v: (pct(1, 0.01), pct(1, 0.99)),
            theta: reached.iter().map(|r| r[2].abs()).fold(0.0, f64::max),
            area: cells.len() as f64 * 0.25,
        }
    }
}

/// Draws the Fig. 6 histogram of one run folder into `stem`.{png,svg}.
pub fn goal_histogram(run: &Path, stem: &Path, title: &str) -> Result<()> {
    let regions: RegionsFile = serde_json::from_reader(std::fs::File::open(run.join("regions.json"))?).context("reading regions.json")?;
    let config: babble_engine::Config = toml::from_str(&std::fs::read_to_string(run.join("config.toml"))?)?;
    let mut reader = csv::Reader::from_path(run.join("goals.csv"))?;
    // Self-generated goals only (no sub-goals), with their step. goals.csv
    // has a row per finished goal: the one unfinished at the end is not drawn
    // (summary.json's `goals` counts it).
    let mut goals: Vec<(u64, [f64; 2])> = Vec::new();
    for row in reader.records() {
        let row = row?;
        let (step, sub, mode) = (&row[0], &row[1], &row[2]);
        if sub.is_empty() && mode != "social" {
            goals.push((step.parse()?, [row[4].parse()?, row[5].parse()?]));
        }
    }
    if goals.is_empty() {
        return Ok(());
    }
    let n = goals.len();
    // The chapter's windows are indexed by goal count; here: the first 20 goals,
    // the first half, the second half, and all.
    let first = 20.min(n);
    let windows = [(0, first), (0, n / 2), (n / 2, n), (0, n)];
    let titles = [format!("first {first} goals"), format!("goals 1–{}", n / 2), format!("goals {}–{n}", n / 2 + 1), format!("all {n} finished goals")];
    let hist: Vec<HistogramWindow> = windows
        .iter()
        .zip(titles)
        .map(|(&(a, b), title)| {
            let end_step = goals[b.max(1) - 1].0;
            HistogramWindow {
                title,
                goals: goals[a..b].iter().map(|g| g.1).collect(),
                regions: regions.leaves_at(end_step).iter().map(|r| [r.bounds[0], r.bounds[1]]).collect(),
            }
        })
        .collect();
    let space = config.goal_space().intervals();
    let reach = config.reach();
    plots::goal_histogram(stem, title, [space[0], space[1]], &hist, reach, (30, 60))
}
