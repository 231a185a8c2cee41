//! `babble reproduce`: every comparison behind the chapter's figures, then one
//! report that gives, for each claim the chapter makes, what was measured,
//! the test and a verdict.
//!
//! The comparisons and the claims are data, in `assets/reproduce/claims.toml`:
//! a claim names a comparison, a statistic of each run, two conditions and
//! the direction the chapter reports. Adding a claim needs no code. Each
//! comparison is a `babble compare` into its own folder with `--resume`, so
//! an interrupted reproduction picks up the runs it finished, and a finished
//! one writes its report again without running anything.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use base64::Engine as _;
use clap::{Args, ValueEnum};
use serde::Deserialize;

use super::CommonArgs;
use super::compare::{self, CompareArgs, Finished};
use super::slurm::SlurmArgs;
use crate::assets;
use crate::report::stats::{fisher_exact, mean_sd, welch_t_test};

#[derive(Debug, Clone, Args)]
pub struct ReproduceArgs {
    /// How much to run: smoke (minutes on 2 cores; tiny budgets that test
    /// the machinery, verdicts marked as such), quick (about 20 minutes), paper
    /// (the chapter's budgets and 15 seeds).
    #[arg(long, value_enum, default_value_t = Scale::Quick)]
    pub scale: Scale,
    /// Output folder: a folder per comparison, then report.md and report.html.
    #[arg(long, default_value = "reproduction")]
    pub out: PathBuf,
    /// Seeds per condition (default: the scale's, per comparison).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// The first seed (default 1).
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Step budget of every run (default: the scale's, per comparison).
    #[arg(long, value_parser = super::step_budget)]
    pub steps: Option<u64>,
    /// Only these comparisons, comma-separated (`babble reproduce --list` names them).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// The claims file (default: the assets' reproduce/claims.toml).
    #[arg(long)]
    pub claims: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// List the comparisons and claims, and run nothing.
    #[arg(long)]
    pub list: bool,
    #[command(flatten)]
    pub slurm: SlurmArgs,
    #[command(flatten)]
    pub common: CommonArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Scale {
    Smoke,
    Quick,
    Paper,
}

impl Scale {
    fn name(self) -> &'static str {
        match self {
            Scale::Smoke => "smoke",
            Scale::Quick => "quick",
            Scale::Paper => "paper",
        }
    }
}

/// `claims.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claims {
    /// Significance level of every test.
    pub alpha: f64,
    #[serde(rename = "comparison")]
    pub comparisons: Vec<ComparisonSpec>,
    #[serde(rename = "claim")]
    pub claims: Vec<Claim>,
}

/// A `babble compare` of the chapter, and its budget at each scale.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonSpec {
    pub id: String,
    /// The figures it stands behind ("Fig. 7").
    pub figure: String,
    pub template: String,
    pub strategies: Vec<String>,
    pub dofs: Vec<usize>,
    /// Config overrides of every run, at every scale.
    #[serde(default)]
    pub set: Vec<String>,
    pub smoke: Budget,
    pub quick: Budget,
    pub paper: Budget,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    pub seeds: u64,
    /// Steps of each run (default: the presets').
    pub steps: Option<u64>,
    /// Overrides at this scale only.
    #[serde(default)]
    pub set: Vec<String>,
}

impl ComparisonSpec {
    fn budget(&self, scale: Scale) -> &Budget {
        match scale {
            Scale::Smoke => &self.smoke,
            Scale::Quick => &self.quick,
            Scale::Paper => &self.paper,
        }
    }

    /// What this comparison runs under `args`: the scale's budget, with
    /// `--seeds` and `--steps` over it.
    fn plan(&self, args: &ReproduceArgs) -> Plan {
        let b = self.budget(args.scale);
        Plan {
            seeds: args.seeds.unwrap_or(b.seeds),
            steps: args.steps.or(b.steps),
            set: self.set.iter().chain(&b.set).cloned().collect(),
            runs: self.strategies.len() as u64 * self.dofs.len() as u64 * args.seeds.unwrap_or(b.seeds),
        }
    }
}

/// A comparison's seeds, steps and overrides at the chosen scale.
struct Plan {
    seeds: u64,
    /// Steps of each run (`None`: the presets').
    steps: Option<u64>,
    set: Vec<String>,
    runs: u64,
}

/// One claim of the chapter: under `comparison`, the runs of `first` have a
/// `statistic` `direction` than (lower or higher than) those of `second`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    pub id: String,
    /// The claim in one line.
    pub claim: String,
    pub figure: String,
    pub comparison: String,
    pub statistic: Statistic,
    /// The arm size both sides are taken at (default: the comparison's only one).
    pub dofs: Option<usize>,
    pub first: String,
    pub second: String,
    pub direction: Direction,
}

/// A number per run that a claim compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Statistic {
    /// The mean test error of the last evaluation.
    FinalError,
    /// The mean test error over the evaluations after the first (the area
    /// under the error curve: who is ahead along the run).
    MeanErrorOverRun,
    /// The share of the strategy's own goals in the reachable area.
    GoalsReachable,
    /// 1 where the run shows stage 1 (2, 3) of Table 1, else 0; compared
    /// with Fisher's exact test.
    #[serde(rename = "stage-1")]
    Stage1,
    #[serde(rename = "stage-2")]
    Stage2,
    #[serde(rename = "stage-3")]
    Stage3,
    /// 1 where the run's stages came in the chapter's order 1 → 2 → 3.
    StagesInOrder,
}

impl Statistic {
    fn name(self) -> &'static str {
        match self {
            Statistic::FinalError => "final test error",
            Statistic::MeanErrorOverRun => "mean test error over the run",
            Statistic::GoalsReachable => "share of own goals in the reachable area",
            Statistic::Stage1 => "runs showing stage 1",
            Statistic::Stage2 => "runs showing stage 2",
            Statistic::Stage3 => "runs showing stage 3",
            Statistic::StagesInOrder => "runs with stages in the chapter's order",
        }
    }

    fn binary(self) -> bool {
        matches!(self, Statistic::Stage1 | Statistic::Stage2 | Statistic::Stage3 | Statistic::StagesInOrder)
    }

    /// This statistic of one run, `None` where the run has none.
    fn of(self, run: &Finished) -> Option<f64> {
        let s = &run.summary;
        let stage = |k: u32| s.playground.as_ref().map(|p| f64::from(u8::from(p.stages.iter().any(|st| st.stage == k))));
        match self {
            Statistic::FinalError => s.final_evaluation.map(|e| e.mean),
            Statistic::MeanErrorOverRun => {
                let later: Vec<f64> = run.curve.iter().skip(1).map(|p| p.mean).collect();
                (!later.is_empty()).then(|| later.iter().sum::<f64>() / later.len() as f64)
            }
            Statistic::GoalsReachable => s.goals_reachable_fraction,
            Statistic::Stage1 => stage(1),
            Statistic::Stage2 => stage(2),
            Statistic::Stage3 => stage(3),
            Statistic::StagesInOrder => s.playground.as_ref().map(|p| f64::from(u8::from(p.in_chapter_order))),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Lower,
    Higher,
}

impl Claims {
    /// The claims file at `path`, checked: every claim names a comparison of
    /// the file, two of its strategies and one of its sizes.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let claims: Claims = toml::from_str(&text).with_context(|| format!("{}", path.display()))?;
        claims.check().with_context(|| format!("{}", path.display()))?;
        Ok(claims)
    }

    fn check(&self) -> Result<()> {
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            bail!("alpha = {} must be between 0 and 1", self.alpha);
        }
        for (i, c) in self.comparisons.iter().enumerate() {
            if self.comparisons[..i].iter().any(|o| o.id == c.id) {
                bail!("comparison `{}` is defined twice", c.id);
            }
            if c.strategies.is_empty() || c.dofs.is_empty() {
                bail!("comparison `{}` needs strategies and dofs", c.id);
            }
            for scale in [Scale::Smoke, Scale::Quick, Scale::Paper] {
                if c.budget(scale).seeds == 0 {
                    bail!("comparison `{}`: {} needs at least one seed", c.id, scale.name());
                }
            }
        }
        for (i, claim) in self.claims.iter().enumerate() {
            if self.claims[..i].iter().any(|o| o.id == claim.id) {
                bail!("claim `{}` is defined twice", claim.id);
            }
            let Some(c) = self.comparisons.iter().find(|c| c.id == claim.comparison) else {
                bail!("claim `{}` names comparison `{}`, which the file does not define", claim.id, claim.comparison);
            };
            for side in [&claim.first, &claim.second] {
                if !c.strategies.contains(side) {
                    bail!("claim `{}`: `{side}` is not a strategy of comparison `{}` ({})", claim.id, c.id, c.strategies.join(", "));
                }
            }
            match claim.dofs {
                Some(d) if !c.dofs.contains(&d) => bail!("claim `{}`: comparison `{}` has no {d}-DOF runs", claim.id, c.id),
                None if c.dofs.len() > 1 => bail!("claim `{}`: comparison `{}` has several sizes; say which (dofs)", claim.id, c.id),
                _ => {}
            }
        }
        Ok(())
    }
}

/// A claim's outcome.
struct Verdict {
    first: Vec<f64>,
    second: Vec<f64>,
    test: &'static str,
    p: Option<f64>,
    word: &'static str,
}

fn judge(claim: &Claim, runs: &[Finished], sizes: &[usize], alpha: f64) -> Verdict {
    let dofs = claim.dofs.unwrap_or(sizes[0]);
    let side = |name: &str| -> Vec<f64> {
        let mut v: Vec<(u64, f64)> =
            runs.iter().filter(|r| r.strategy == name && (sizes.len() == 1 || r.dofs == dofs)).filter_map(|r| Some((r.seed, claim.statistic.of(r)?))).collect();
        v.sort_by_key(|x| x.0);
        v.into_iter().map(|x| x.1).collect()
    };
    let (first, second) = (side(&claim.first), side(&claim.second));
    let (test, p) = if claim.statistic.binary() {
        let count = |v: &[f64]| v.iter().filter(|x| **x > 0.5).count() as u64;
        ("Fisher's exact", Some(fisher_exact(count(&first), first.len() as u64, count(&second), second.len() as u64)))
    } else {
        ("Welch's t", welch_t_test(&first, &second).map(|t| t.p))
    };
    let (m1, m2) = (mean_sd(&first).0, mean_sd(&second).0);
    let as_claimed = match claim.direction {
        Direction::Lower => m1 < m2,
        Direction::Higher => m1 > m2,
    };
    let word = match p {
        _ if first.is_empty() || second.is_empty() => "inconclusive",
        Some(p) if p < alpha && as_claimed => "reproduced",
        Some(p) if p < alpha => "not reproduced",
        // Identical samples (no variance on either side): no test, and no difference.
        None if m1 == m2 => "not reproduced",
        _ => "inconclusive",
    };
    Verdict { first, second, test, p, word }
}

pub fn main(args: ReproduceArgs) -> Result<()> {
    let assets_dir = assets::locate(args.common.assets.as_deref())?;
    let claims_path = args.claims.clone().unwrap_or_else(|| assets_dir.join("reproduce").join("claims.toml"));
    let claims = Claims::load(&claims_path)?;
    for id in &args.only {
        if !claims.comparisons.iter().any(|c| &c.id == id) {
            let known: Vec<&str> = claims.comparisons.iter().map(|c| c.id.as_str()).collect();
            bail!("unknown comparison `{id}` (--only): the claims file has {}", known.join(", "));
        }
    }
    let chosen: Vec<&ComparisonSpec> = claims.comparisons.iter().filter(|c| args.only.is_empty() || args.only.contains(&c.id)).collect();
    if args.list {
        for c in &chosen {
            let plan = c.plan(&args);
            println!(
                "{} ({}): {} × {} DOF × {} seeds, {} steps",
                c.id,
                c.figure,
                c.strategies.join(", "),
                list(&c.dofs),
                plan.seeds,
                plan.steps.map_or("the presets'".into(), |s| s.to_string())
            );
            for claim in claims.claims.iter().filter(|x| x.comparison == c.id) {
                println!("  {}: {}", claim.id, claim.claim);
            }
        }
        return Ok(());
    }
    if args.slurm.enabled() {
        args.slurm.settings()?; // a bad Slurm config fails before anything runs
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let total: u64 = chosen.iter().map(|c| c.plan(&args).runs).sum();
    let started = Instant::now();
    let (mut done, mut ran) = (0u64, 0u64);
    let mut outcomes: BTreeMap<&str, std::result::Result<Vec<Finished>, String>> = BTreeMap::new();
    let mut scripts = Vec::new();
    for (i, c) in chosen.iter().enumerate() {
        let Plan { seeds, steps, set, runs } = c.plan(&args);
        let eta =
            if ran > 0 { format!(", about {} left", duration(started.elapsed().as_secs_f64() / ran as f64 * (total - done) as f64)) } else { String::new() };
        eprintln!("[{}/{}] {} ({}): {runs} runs; {done} of {total} runs done{eta}", i + 1, chosen.len(), c.id, c.figure);
        let compare_args = CompareArgs {
            strategies: c.strategies.clone(),
            dofs: c.dofs.clone(),
            seeds,
            first_seed: args.first_seed,
            steps,
            template: c.template.clone(),
            out: args.out.join(&c.id),
            overrides: set,
            jobs: args.jobs,
            force: false,
            resume: true,
            no_recording: true,
            quiet: false,
            bar_only: true,
            slurm: args.slurm.clone(),
            common: args.common.clone(),
        };
        match compare::compare(&compare_args) {
            Ok(result) if result.script.is_some() => scripts.extend(result.script),
            Ok(result) => {
                ran += (result.runs.len() - result.reused) as u64;
                outcomes.insert(&c.id, Ok(result.runs));
            }
            Err(e) => {
                eprintln!("  {} failed: {e:#}", c.id);
                outcomes.insert(&c.id, Err(format!("{e:#}")));
            }
        }
        done += runs;
    }
    if args.slurm.slurm_dry_run {
        eprintln!(
            "{} job arrays written, nothing submitted. Submit each with sbatch, then run this command again with --slurm instead of --slurm-dry-run: it submits only what is not finished, then writes the report.",
            scripts.len()
        );
        return Ok(());
    }
    let report = Report::new(&claims, &chosen, &outcomes, &args);
    std::fs::write(args.out.join("report.md"), &report.markdown)?;
    std::fs::write(args.out.join("report.html"), report.html(&args.out)?)?;
    let failed = outcomes.values().filter(|o| o.is_err()).count();
    eprintln!(
        "{total} runs ({ran} run now, {} found finished){} in {}; {} claims: {}; report in {}",
        total - ran,
        if failed > 0 { format!(", {failed} comparisons failed") } else { String::new() },
        duration(started.elapsed().as_secs_f64()),
        report.verdicts.len(),
        tally(&report.verdicts),
        args.out.join("report.md").display()
    );
    if failed > 0 {
        bail!("{failed} comparisons failed; their claims are marked so in the report");
    }
    Ok(())
}

fn list(v: &[usize]) -> String {
    v.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")
}

fn duration(secs: f64) -> String {
    if secs < 90.0 {
        format!("{secs:.0} s")
    } else if secs < 5400.0 {
        format!("{:.0} min", secs / 60.0)
    } else {
        format!("{:.1} h", secs / 3600.0)
    }
}

fn tally(verdicts: &[(String, &'static str)]) -> String {
    let mut n: BTreeMap<&str, usize> = BTreeMap::new();
    for (_, w) in verdicts {
        *n.entry(w).or_default() += 1;
    }
    n.iter().map(|(w, k)| format!("{k} {w}")).collect::<Vec<_>>().join(", ")
}

/// The report, in Markdown; the HTML page is drawn from the same rows.
struct Report {
    markdown: String,
    /// (claim id, verdict) in the file's order.
    verdicts: Vec<(String, &'static str)>,
    /// Per comparison: its id, figure and the figures' files to show.
    sections: Vec<(String, String, Vec<PathBuf>)>,
    rows: Vec<[String; 6]>,
    head: String,
}

impl Report {
    fn new(claims: &Claims, chosen: &[&ComparisonSpec], outcomes: &BTreeMap<&str, std::result::Result<Vec<Finished>, String>>, args: &ReproduceArgs) -> Self {
        let smoke = args.scale == Scale::Smoke;
        let mut head = format!(
            "Scale **{}**{}, seeds from {}, the significance level α = {}. Made by `babble reproduce --scale {}`{}; every comparison's own table and figures are in its folder.\n",
            args.scale.name(),
            if smoke { " (tiny budgets: the verdicts test the machinery, not the chapter)" } else { "" },
            args.first_seed,
            claims.alpha,
            args.scale.name(),
            args.seeds.map_or(String::new(), |s| format!(" --seeds {s}")) + &args.steps.map_or(String::new(), |s| format!(" --steps {s}")),
        );
        head.push_str("\nA claim is **reproduced** where the difference lies in the chapter's direction with p < α, **not reproduced** where it lies the other way with p < α (or both sides are the same), **inconclusive** otherwise.\n");
        let mut md = format!(
            "# babble reproduces the chapter\n\n{head}\n## Claims\n\n| claim | figure | measured (mean ± sd, n) | test | p | verdict |\n|---|---|---|---|---|---|\n"
        );
        let (mut verdicts, mut rows) = (Vec::new(), Vec::new());
        for claim in claims.claims.iter().filter(|c| chosen.iter().any(|x| x.id == c.comparison)) {
            let spec = chosen.iter().find(|x| x.id == claim.comparison).expect("chosen");
            let row = match &outcomes[claim.comparison.as_str()] {
                Ok(runs) => {
                    let v = judge(claim, runs, &spec.dofs, claims.alpha);
                    let side = |name: &str, x: &[f64]| {
                        let (m, sd) = mean_sd(x);
                        if claim.statistic.binary() {
                            format!("{name}: {} of {}", x.iter().filter(|v| **v > 0.5).count(), x.len())
                        } else {
                            format!("{name}: {m:.3} ± {sd:.3} ({})", x.len())
                        }
                    };
                    let measured = format!("{} — {}; {}", claim.statistic.name(), side(&claim.first, &v.first), side(&claim.second, &v.second));
                    let word = if smoke { format!("{} (smoke)", v.word) } else { v.word.to_owned() };
                    verdicts.push((claim.id.clone(), v.word));
                    [claim.claim.clone(), claim.figure.clone(), measured, v.test.to_owned(), v.p.map_or("—".into(), pvalue), word]
                }
                Err(e) => {
                    verdicts.push((claim.id.clone(), "not run"));
                    [claim.claim.clone(), claim.figure.clone(), format!("the comparison failed: {e}"), "—".into(), "—".into(), "not run".into()]
                }
            };
            let _ = writeln!(md, "| {} |", row.iter().map(|c| c.replace('|', "\\|")).collect::<Vec<_>>().join(" | "));
            rows.push(row);
        }
        md.push_str("\n## Comparisons\n");
        let mut sections = Vec::new();
        for c in chosen {
            let plan = c.plan(args);
            let figures: Vec<PathBuf> = ["fig7-error-curves.png"].iter().map(|f| PathBuf::from(&c.id).join(f)).filter(|f| args.out.join(f).exists()).collect();
            let _ = writeln!(
                md,
                "\n### {} ({})\n\n`babble compare --template '{}' --strategies {} --dofs {} --seeds {} --first-seed {}{}{}` — [table]({}/compare.md), [runs]({}/runs.csv)\n",
                c.id,
                c.figure,
                c.template,
                c.strategies.join(","),
                list(&c.dofs),
                plan.seeds,
                args.first_seed,
                plan.steps.map_or(String::new(), |s| format!(" --steps {s}")),
                plan.set.iter().map(|s| format!(" --set {s}")).collect::<String>(),
                c.id,
                c.id
            );
            if let Err(e) = &outcomes[c.id.as_str()] {
                let _ = writeln!(md, "Failed: {e}\n");
            }
            for f in &figures {
                let _ = writeln!(md, "![{}]({})\n", c.figure, f.display());
            }
            sections.push((c.id.clone(), c.figure.clone(), figures));
        }
        Self { markdown: md, verdicts, sections, rows, head }
    }

    /// One self-contained page: the same rows, and the figures inlined, so
    /// that it opens offline and can be sent as one file.
    fn html(&self, out: &Path) -> Result<String> {
        let esc = |s: &str| s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
        let inline = |s: &str| {
            // **bold** and `code` of the head, the only Markdown it holds.
            let mut t = String::new();
            for (i, part) in esc(s).split("**").enumerate() {
                if i % 2 == 1 {
                    let _ = write!(t, "<b>{part}</b>");
                } else {
                    t.push_str(part)
                }
            }
            t.split('`').enumerate().map(|(i, p)| if i % 2 == 1 { format!("<code>{p}</code>") } else { p.to_owned() }).collect::<String>()
        };
        let mut h = String::from(
            "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>babble reproduces the chapter</title><style>body{font:15px/1.45 system-ui,sans-serif;max-width:70rem;margin:2rem auto;padding:0 1rem;color:#1d232a}table{border-collapse:collapse;width:100%;font-size:.9rem}td,th{border:1px solid #d9dcd6;padding:.3rem .5rem;vertical-align:top;text-align:left}th{background:#f2f4f7}.reproduced{background:#d7f0dc}.not-reproduced{background:#f8d7da}.inconclusive{background:#fff1c9}.not-run{background:#e8eaed}img{max-width:100%}code{font-size:.85rem}</style></head><body><h1>babble reproduces the chapter</h1>\n",
        );
        for p in self.head.split("\n").filter(|p| !p.trim().is_empty()) {
            let _ = writeln!(h, "<p>{}</p>", inline(p));
        }
        h.push_str("<h2>Claims</h2><table><tr><th>claim</th><th>figure</th><th>measured (mean ± sd, n)</th><th>test</th><th>p</th><th>verdict</th></tr>\n");
        for row in &self.rows {
            let class = row[5].split(" (").next().unwrap_or("").replace(' ', "-");
            let _ = write!(h, "<tr class=\"{class}\">");
            for cell in row {
                let _ = write!(h, "<td>{}</td>", esc(cell));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table><h2>Comparisons</h2>\n");
        for (id, figure, files) in &self.sections {
            let _ = writeln!(h, "<h3>{} ({})</h3>", esc(id), esc(figure));
            for f in files {
                let bytes = std::fs::read(out.join(f)).with_context(|| format!("reading {}", f.display()))?;
                let _ = writeln!(h, "<img alt=\"{}\" src=\"data:image/png;base64,{}\">", esc(figure), base64::engine::general_purpose::STANDARD.encode(bytes));
            }
        }
        h.push_str("</body></html>\n");
        Ok(h)
    }
}

fn pvalue(p: f64) -> String {
    if p < 0.001 { format!("{p:.1e}") } else { format!("{p:.3}") }
}
