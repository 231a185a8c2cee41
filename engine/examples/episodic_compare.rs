//! Compares exploration strategies on the episodic arm, headless:
//!
//! ```text
//! cargo run --release -p babble-engine --example episodic_compare -- \
//!     [--strategies sagg-riac,sagg-random,actuator-random] [--dofs 7,15,30] \
//!     [--seeds 1-10] [--steps 10000] [--set episodic.bootstrap=100 …] [--runs]
//! ```
//!
//! Each run reads the preset `assets/presets/arm{dofs}-episodic-{strategy}.toml`
//! (or the 15-DOF one with `arm.dofs` overridden when that DOF has none), sets
//! its steps and seed, applies the `--set` overrides (dotted TOML keys, TOML
//! values), evaluates only at its start and end on the preset's test goals
//! (`assets/test-goals/`), and reports the final mean reaching error. `--runs`
//! prints each run's error; the summary gives, per DOF and strategy, mean ± sd
//! over the seeds, experimentations per second (the whole run, its two
//! evaluations included: they cost milliseconds), the fraction of goals that
//! lay in the arm's reachable half disc (NaN for the ACTUATOR strategies,
//! which choose none), then for the first strategy against each other
//! Welch's t (negative: the first strategy's error is lower), its degrees of
//! freedom and two-sided p. Runs are one after another on one thread, so
//! the speeds are those of one core (as loaded as the machine is).
//!
//! The episodic defaults were chosen with it on seeds 11–20; report on others.

use std::time::Instant;

use babble_engine::{Config, Event, Run};
use statrs::distribution::{ContinuousCDF, StudentsT};

struct Options {
    strategies: Vec<String>,
    dofs: Vec<usize>,
    seeds: Vec<u64>,
    steps: u64,
    sets: Vec<(String, toml::Value)>,
    runs: bool,
}

fn list<T: std::str::FromStr>(s: &str) -> Vec<T> {
    s.split(',').map(|v| v.trim().parse().unwrap_or_else(|_| panic!("bad list item {v:?}"))).collect()
}

fn seeds(s: &str) -> Vec<u64> {
    s.split(',')
        .flat_map(|part| match part.split_once('-') {
            Some((a, b)) => (a.parse::<u64>().expect("seed")..=b.parse::<u64>().expect("seed")).collect::<Vec<_>>(),
            None => vec![part.parse().expect("seed")],
        })
        .collect()
}

fn options() -> Options {
    let mut o = Options {
        strategies: list("sagg-riac,sagg-random,actuator-random"),
        dofs: vec![7, 15, 30],
        seeds: (1..=10).collect(),
        steps: 10_000,
        sets: Vec::new(),
        runs: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--strategies" => o.strategies = list(&value()),
            "--dofs" => o.dofs = list(&value()),
            "--seeds" => o.seeds = seeds(&value()),
            "--steps" => o.steps = value().parse().expect("steps"),
            "--set" => {
                let v = value();
                let (key, text) = v.split_once('=').unwrap_or_else(|| panic!("--set KEY=VALUE, not {v:?}"));
                let parsed: toml::Table = toml::from_str(&format!("v = {text}")).unwrap_or_else(|e| panic!("{text}: {e}"));
                o.sets.push((key.to_owned(), parsed["v"].clone()));
            }
            "--runs" => o.runs = true,
            _ => panic!("unknown argument {a}; see the doc comment of examples/episodic_compare.rs"),
        }
    }
    o
}

fn assets() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// The preset of (`strategy`, `dofs`) as a TOML table, with the overrides applied.
fn config(strategy: &str, dofs: usize, seed: u64, o: &Options) -> Config {
    let own = assets().join(format!("presets/arm{dofs}-episodic-{strategy}.toml"));
    let path = if own.exists() { own } else { assets().join(format!("presets/arm15-episodic-{strategy}.toml")) };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut table: toml::Table = toml::from_str(&text).expect("preset TOML");
    let mut sets = vec![
        ("arm.dofs".to_owned(), toml::Value::Integer(dofs as i64)),
        ("steps".to_owned(), toml::Value::Integer(o.steps as i64)),
        ("seed".to_owned(), toml::Value::Integer(seed as i64)),
        ("evaluation.every".to_owned(), toml::Value::Integer(0)),
    ];
    sets.extend(o.sets.iter().cloned());
    for (key, value) in sets {
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().expect("a key");
        let mut t = &mut table;
        for p in parts {
            t = t.entry(p).or_insert_with(|| toml::Value::Table(toml::Table::new())).as_table_mut().expect("a table");
        }
        t.insert(last.to_owned(), value);
    }
    table.try_into().unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn test_goals(config: &Config) -> Vec<Vec<f64>> {
    let path = assets().join("test-goals").join(&config.evaluation.test_goals);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().skip(1).filter(|l| !l.trim().is_empty()).map(|l| l.split(',').map(|v| v.trim().parse().expect("a number")).collect()).collect()
}

/// One run's final mean error, its steps per second and the fraction of its
/// goals that lay in the arm's reach (NaN for strategies without goals).
fn run(config: Config) -> (f64, f64, f64) {
    let goals = test_goals(&config);
    let reach = config.reach().expect("the arm's reach");
    let start = Instant::now();
    let mut run = Run::new(config, goals).expect("a valid config");
    let (mut last, mut attempts, mut within) = (f64::NAN, 0u64, 0u64);
    for e in run.by_ref() {
        match e {
            Event::Evaluation(p) => last = p.mean,
            Event::AttemptFinished { goal, .. } => {
                attempts += 1;
                within += u64::from(goal[0] >= 0.0 && goal[0].hypot(goal[1]) <= reach);
            }
            _ => {}
        }
    }
    (last, run.steps() as f64 / start.elapsed().as_secs_f64(), within as f64 / attempts as f64)
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// Welch's t of `a` against `b`, its degrees of freedom and two-sided p.
fn welch(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let ((ma, sa), (mb, sb)) = (mean_sd(a), mean_sd(b));
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let t = (ma - mb) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (a.len() as f64 - 1.0) + vb * vb / (b.len() as f64 - 1.0));
    let p = StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |d| 2.0 * d.cdf(-t.abs()));
    (t, df, p)
}

fn main() {
    let o = options();
    println!("steps {} seeds {:?} overrides {:?}", o.steps, o.seeds, o.sets);
    println!("| DOF | strategy | mean error ± sd | exp/s | goals in reach | Welch t vs {} | df | p |", o.strategies[0]);
    println!("|---|---|---|---|---|---|---|---|");
    for &dofs in &o.dofs {
        let mut errors: Vec<Vec<f64>> = Vec::new();
        for s in &o.strategies {
            let mut e = Vec::new();
            let (mut rate, mut inside) = (Vec::new(), Vec::new());
            for &seed in &o.seeds {
                let (err, r, within) = run(config(s, dofs, seed, &o));
                if o.runs {
                    eprintln!("{s} dofs {dofs} seed {seed}: {err:.4} ({r:.0}/s, goals in reach {within:.3})");
                }
                e.push(err);
                rate.push(r);
                inside.push(within);
            }
            let (m, sd) = mean_sd(&e);
            let (r, _) = mean_sd(&rate);
            let (within, _) = mean_sd(&inside);
            let vs = if errors.is_empty() {
                " |  | ".to_owned()
            } else {
                let (t, df, p) = welch(&errors[0], &e);
                format!("{t:.2} | {df:.1} | {p:.2e} ")
            };
            println!("| {dofs} | {s} | {m:.3} ± {sd:.3} | {r:.0} | {within:.2} | {vs}|");
            errors.push(e);
        }
    }
}
