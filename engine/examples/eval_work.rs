//! What an arm run's evaluations cost and measure under other evaluation
//! settings: the neighbour searches its evaluations make (counted by the
//! k-d tree, so the same on any machine), the tree nodes and leaves they
//! read, the final error and the mean error over the evaluations after
//! step 0. Learning is the same whatever the evaluation settings, so one
//! run without test goals gives the learning's own searches, which are
//! subtracted.
//!
//! ```sh
//! cargo run --release -p babble-engine --example eval_work -- SEED SETTING...
//! cargo run --release -p babble-engine --example eval_work -- 5 cand=6,approx=0 cand=3
//! PRESET=arm30-sagg-riac cargo run --release -p babble-engine --example eval_work -- 1 cand=3 cand=6
//! ```
//!
//! A SETTING is `key=value[,key=value]` with keys `cand`
//! (`evaluation.candidates`), `approx` (`evaluation.approximation`),
//! `timeout` (`evaluation.timeout`) and `lcand`
//! (`reaching.candidates`, which changes the learning, and so the
//! learning's own searches: only the errors are comparable then); the
//! preset is `arm15-sagg-riac` unless `PRESET` names another.

use babble_engine::{Config, Event, Rng, Run};
use rand::SeedableRng;
use std::time::Instant;

fn preset(seed: u64) -> Config {
    let name = std::env::var("PRESET").unwrap_or("arm15-sagg-riac".into());
    let path = format!("{}/../assets/presets/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut c: Config = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    c.seed = seed;
    c
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).expect("usage: eval_work SEED SETTING...");
    let goals: Vec<Vec<f64>> = babble_engine::evaluation::half_disc_goals(100, 50.0, &mut Rng::seed_from_u64(2012)).into_iter().map(Vec::from).collect();
    let mut run = Run::new(preset(seed), Vec::new()).unwrap();
    for _ in run.by_ref() {}
    let base = run.learner().search_work();
    for spec in &args[2..] {
        let mut c = preset(seed);
        for kv in spec.split(',') {
            let (k, v) = kv.split_once('=').unwrap();
            match k {
                "cand" => c.evaluation.candidates = v.parse().unwrap(),
                "approx" => c.evaluation.approximation = v.parse().unwrap(),
                "timeout" => c.evaluation.timeout = v.parse().unwrap(),
                "lcand" => c.reaching.candidates = v.parse().unwrap(),
                _ => panic!("unknown setting {k}: cand, approx, timeout or lcand"),
            }
        }
        let t = Instant::now();
        let mut run = Run::new(c, goals.clone()).unwrap();
        let evals: Vec<f64> = run.by_ref().filter_map(|e| if let Event::Evaluation(e) = e { Some(e.mean) } else { None }).collect();
        let w = run.learner().search_work();
        let (s, n, l) = (w.searches - base.searches, w.nodes - base.nodes, w.leaves_read - base.leaves_read);
        let mean = evals[1..].iter().sum::<f64>() / (evals.len() - 1) as f64;
        println!(
            "seed {seed} {spec}: final {:.3} mean-of-evals {mean:.3} searches {s} nodes {n} leaves {l} ({:.1} s)",
            evals.last().unwrap(),
            t.elapsed().as_secs_f64()
        );
    }
}
