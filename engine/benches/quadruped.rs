//! Speed of the quadruped: `cargo bench -p babble-engine --bench quadruped -- [SECTION…]`
//! with sections `physics` (experimentations/s of the body alone, one core),
//! `share` (a SAGG-RIAC run: time in physics vs in learning), `cores`
//! (independent runs on all cores) and `index` (nearest-neighbour indexes on
//! 3-D outcomes and 24-D synergies). No section runs them all. Results print
//! as Markdown tables (docs/results/quadruped.md reads them).

use std::cell::Cell;
use std::time::{Duration, Instant};

use babble_engine::body::quadruped::{Quadruped, QuadrupedConfig};
use babble_engine::evaluation::EvaluationConfig;
use babble_engine::learner::synergy::{EpisodicBody, SynergyLearner, SynergyParams};
use babble_engine::memory::index::{self, IndexKind, Neighbour};
use babble_engine::space::Bounds;
use babble_engine::strategy::{SaggRiac, Strategy};
use babble_engine::{Config, Rng};
use rand::SeedableRng;
use rayon::prelude::*;

/// The quadruped, counting the time spent in physics.
struct Timed {
    body: Quadruped,
    physics: Cell<Duration>,
}

impl EpisodicBody for Timed {
    fn command_space(&self) -> Bounds {
        self.body.command_space()
    }
    fn rest_outcome(&self) -> Vec<f64> {
        EpisodicBody::rest_outcome(&self.body)
    }
    fn execute(&self, command: &[f64], out: &mut [f64]) {
        let t = Instant::now();
        self.body.execute(command, out);
        self.physics.set(self.physics.get() + t.elapsed());
    }
    fn posture(&self, outcome: &[f64]) -> Vec<[f64; 2]> {
        self.body.posture(outcome)
    }
}

fn config() -> Config {
    toml::from_str(include_str!("../../assets/presets/quadruped-sagg-riac.toml")).expect("preset")
}

/// A SAGG-RIAC learner run for `steps` experimentations without evaluations;
/// returns (wall seconds, physics seconds).
fn sagg_riac(steps: u64, seed: u64) -> (f64, f64) {
    let c = config();
    let body = Timed { body: Quadruped::new(QuadrupedConfig::default()), physics: Cell::new(Duration::ZERO) };
    let mut learner = SynergyLearner::new(
        body,
        c.quadruped.goal_space.clone(),
        SynergyParams::default(),
        c.competence,
        IndexKind::KdTree,
        steps,
        Vec::new(),
        &EvaluationConfig { every: 0, ..EvaluationConfig::default() },
    );
    let mut strategy = SaggRiac::new(c.quadruped.goal_space.clone(), c.modes, c.regions, c.social.island);
    let mut rng = Rng::seed_from_u64(seed);
    let mut events = Vec::new();
    let start = Instant::now();
    while !babble_engine::learner::Learner::exhausted(&learner) {
        strategy.explore(&mut learner, &mut rng, &mut events);
        events.clear();
    }
    (start.elapsed().as_secs_f64(), learner.body().physics.get().as_secs_f64())
}

fn physics() {
    let q = Quadruped::new(QuadrupedConfig::default());
    let space = QuadrupedConfig::synergy_space();
    let mut rng = Rng::seed_from_u64(1);
    let n = 500;
    let synergies: Vec<Vec<f64>> = (0..n).map(|_| space.sample(&mut rng)).collect();
    let start = Instant::now();
    for y in &synergies {
        std::hint::black_box(q.experiment(y));
    }
    let s = start.elapsed().as_secs_f64();
    let steps = QuadrupedConfig::default().steps();
    println!("| physics, one core | experimentations/s | physics steps/s |");
    println!("|---|---|---|");
    println!("| {n} random synergies, {steps} steps each | {:.1} | {:.0} |", n as f64 / s, (n * steps) as f64 / s);
}

fn share() {
    let steps = 2_000;
    let (wall, phys) = sagg_riac(steps, 1);
    println!("| SAGG-RIAC, {steps} experimentations, one core | wall (s) | experimentations/s | physics | learning |");
    println!("|---|---|---|---|---|");
    println!("| seed 1 | {wall:.2} | {:.1} | {:.1} % | {:.1} % |", steps as f64 / wall, 100.0 * phys / wall, 100.0 * (1.0 - phys / wall));
}

fn cores() {
    let threads = rayon::current_num_threads();
    let runs = 2 * threads;
    let steps = 500;
    let start = Instant::now();
    let _: Vec<(f64, f64)> = (0..runs as u64).into_par_iter().map(|seed| sagg_riac(steps, seed)).collect();
    let wall = start.elapsed().as_secs_f64();
    let (one, _) = sagg_riac(steps, 99);
    println!("| independent SAGG-RIAC runs of {steps} | runs | wall (s) | experimentations/s | speed-up over one core |");
    println!("|---|---|---|---|---|");
    println!("| one core | 1 | {one:.2} | {:.1} | 1.00 |", steps as f64 / one);
    println!(
        "| {threads} threads | {runs} | {wall:.2} | {:.1} | {:.2} |",
        (runs as u64 * steps) as f64 / wall,
        (runs as u64 * steps) as f64 / wall / (steps as f64 / one)
    );
}

fn index_bench() {
    let mut rng = Rng::seed_from_u64(7);
    let n = 10_000;
    let synergy = Bounds::new(vec![[0.0, 1.0]; 24]);
    // Outcomes cluster near the origin, as the robot's displacements do.
    let outcome = Bounds::new(vec![[0.45, 0.55], [0.45, 0.55], [0.45, 0.55]]);
    println!("| index | dims | points | k | µs per query |");
    println!("|---|---|---|---|---|");
    for (dims, space, k) in [(3usize, &outcome, 10usize), (24, &synergy, 8)] {
        let points: Vec<Vec<f64>> = (0..n).map(|_| space.sample(&mut rng)).collect();
        let queries: Vec<Vec<f64>> = (0..500).map(|_| space.sample(&mut rng)).collect();
        for kind in [IndexKind::KdTree, IndexKind::BruteForce] {
            let mut idx = index::build(kind, dims);
            for p in &points {
                idx.insert(p);
            }
            let mut out: Vec<Neighbour> = Vec::new();
            let start = Instant::now();
            for q in &queries {
                idx.nearest(q, k, &mut out);
                std::hint::black_box(&out);
            }
            let us = start.elapsed().as_secs_f64() * 1e6 / queries.len() as f64;
            println!("| {kind:?} | {dims} | {n} | {k} | {us:.1} |");
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let want = |s: &str| args.is_empty() || args.iter().any(|a| a == s);
    if want("physics") {
        physics();
        println!();
    }
    if want("share") {
        share();
        println!();
    }
    if want("cores") {
        cores();
        println!();
    }
    if want("index") {
        index_bench();
    }
}
