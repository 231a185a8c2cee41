//! Speed of the arm learner: `cargo bench -p babble-engine --bench arm -- [SECTION…]`
//! with sections `index` (nearest-neighbour indexes on a real run's memory),
//! `search` (the learner's search orders and leaf caps: time and recall),
//! `scaling` (cost per micro-action from 20 000 to 2 000 000 steps), `growth`
//! (the same within one run, interval by interval), `layout` (a learning
//! search on the grown tree and on its packed copy), `eval`
//! (cost of evaluations), `episodic` (goals/s of the episodic arm),
//! `maturation` (McSAGG-RIAC's clock and constraints against SAGG-RIAC),
//! `snapshot` (size and time of a run's snapshot and restore), `work` (a
//! whole run with its evaluations, and how long `Run::work` blocks). No
//! section runs them all. Results print as Markdown tables (docs/results/performance.md
//! reads them).
//! `BABBLE_BENCH_MAX` caps the longest run (and lets `growth` go past its
//! default 2 000 000 steps, to 4 000 000 or 8 000 000); `BABBLE_BENCH_ROWS=1,4`
//! runs only those rows of the `growth` table (1: the preset, 2: its search
//! uncapped, 3: the depth-first search of the arm30 presets, 4: a bounded memory,
//! 5: a search at every estimate, `reaching.candidates = 0`).

use std::time::Instant;

use babble_engine::evaluation::EvaluationPoint;
use babble_engine::learner::Learner;
use babble_engine::learner::arm::{ArmLearner, ReachingParams};
use babble_engine::memory::index::{self, IndexKind, Neighbour};
use babble_engine::memory::{Approximation, Memory, NeighbourCursor, SearchOrder};
use babble_engine::run::Work;
use babble_engine::strategy;
use babble_engine::{Config, Event, Rng, Run};
use rand::{Rng as _, SeedableRng};

fn config(strategy: &str, dofs: usize, steps: u64, index: &str, every: u64, body: &str) -> Config {
    let text = format!(
        "strategy = \"{strategy}\"\nsteps = {steps}\nseed = 1\nbody = \"{body}\"\n[arm]\ndofs = {dofs}\n[memory]\nindex = \"{index}\"\n[evaluation]\nevery = {every}\n"
    );
    toml::from_str(&text).expect("bench config")
}

/// A shipped preset, as `babble run --preset NAME` reads it, evaluating only
/// at its first and last step (none with [`learning_only`]).
fn preset(name: &str, steps: u64) -> Config {
    let path = format!("{}/../assets/presets/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut c: Config = toml::from_str(&text).expect("preset");
    c.steps = steps;
    c.seed = 1;
    c.evaluation.every = 0;
    c
}

fn test_goals() -> Vec<Vec<f64>> {
    babble_engine::evaluation::half_disc_goals(100, 50.0, &mut Rng::seed_from_u64(2012)).into_iter().map(Vec::from).collect()
}

/// Peak resident memory of this process so far (Linux), in MiB.
fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(str::to_owned))
        .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Runs a whole run, evaluating on `test_goals` as its config says, returning
/// (seconds, steps).
fn time_run(config: Config, test_goals: Vec<Vec<f64>>) -> (f64, u64) {
    let start = Instant::now();
    let mut run = Run::new(config, test_goals).expect("valid");
    for _ in run.by_ref() {}
    (start.elapsed().as_secs_f64(), run.steps())
}

/// [`time_run`] without test goals: a run evaluates at its first and last
/// step even when `evaluation.every` is 0, and with no goals those cost nothing.
fn learning_only(config: Config) -> (f64, u64) {
    time_run(config, Vec::new())
}

/// `BABBLE_BENCH_MAX`: the longest run a section makes (default: all of them).
fn bench_max() -> u64 {
    bench_max_or(u64::MAX)
}

/// `BABBLE_BENCH_MAX`, or `default` when it is not set.
fn bench_max_or(default: u64) -> u64 {
    std::env::var("BABBLE_BENCH_MAX").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Ids of 50 runs of 40 consecutive samples of an `n`-sample memory, spread
/// over it: stored trajectories, followed as the controller follows them.
fn trajectory_runs(n: usize) -> impl Iterator<Item = usize> {
    (0..50).flat_map(move |r| {
        let start = (r * 7919) % (n - 40);
        start..start + 40
    })
}

/// A SAGG-RIAC learner driven for `steps` micro-actions, without evaluations.
fn learned_arm(dofs: usize, steps: u64) -> ArmLearner {
    let c = config("sagg-riac", dofs, steps, "kd-tree", 0, "arm");
    let mut learner = ArmLearner::new(&c.arm, ReachingParams::default(), c.competence, &c.memory, steps, vec![], &c.evaluation);
    let mut strategy = strategy::build(&c, &learner);
    let mut rng = Rng::seed_from_u64(1);
    let mut events = Vec::new();
    while !learner.exhausted() {
        events.clear();
        strategy.explore(&mut learner, &mut rng, &mut events);
    }
    learner
}

fn index_section() {
    println!("\n## Nearest-neighbour index (15 DOF, k = 20, keys of a real SAGG-RIAC run)\n");
    println!("Scattered: 2 000 queries at random stored postures, moved by ±0.005 rad.");
    println!("Along paths: 2 000 queries following stored trajectories (50 runs of 40");
    println!("consecutive postures), as the controller asks them: plain, through a cursor,");
    println!("and as the Jacobian asks them (bounded by the previous answer), exact and with");
    println!("ε = {} (`reaching.approximation`, the default; exact indexes ignore it).\n", ReachingParams::default().approximation);
    println!(
        "| samples | index | insert all (ms) | scattered query (µs) | along paths (µs) | with cursor (µs) | cursor hits | bounded (µs) | bounded, ε (µs) | same neighbours as brute force |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for steps in [20_000u64, 200_000] {
        let learner = learned_arm(15, steps);
        let memory = learner.memory();
        let n = memory.len();
        let mut rng = Rng::seed_from_u64(5);
        // Queries like the controller's: a stored posture, slightly moved.
        let queries: Vec<Vec<f64>> = (0..2_000)
            .map(|_| {
                let i = rng.random_range(0..n);
                memory.key(i).iter().map(|k| k + rng.random_range(-0.005..0.005)).collect()
            })
            .collect();
        let mut reference: Vec<Vec<usize>> = Vec::new();
        for kind in [IndexKind::BruteForce, IndexKind::KdtreeCrate, IndexKind::KdTree] {
            let t = Instant::now();
            let mut idx = index::build(kind, 15);
            for i in 0..n {
                idx.insert(memory.key(i));
            }
            let insert_ms = t.elapsed().as_secs_f64() * 1e3;
            let mut out: Vec<Neighbour> = Vec::new();
            let t = Instant::now();
            let mut found = Vec::with_capacity(queries.len());
            for q in &queries {
                idx.nearest(q, 20, &mut out);
                found.push(out.iter().map(|nb| nb.id).collect::<Vec<_>>());
            }
            let query_us = t.elapsed().as_secs_f64() * 1e6 / queries.len() as f64;
            // Along paths, on a memory holding the same keys under this index.
            let mut mem = Memory::new(kind, 15, 1, 1);
            for i in 0..n {
                mem.push(memory.key(i), &[0.0], &[0.0]);
            }
            let path: Vec<usize> = trajectory_runs(n).collect();
            let t = Instant::now();
            for &j in &path {
                mem.nearest(mem.key(j), 20, &mut out);
            }
            let plain_us = t.elapsed().as_secs_f64() * 1e6 / path.len() as f64;
            let mut cursor = NeighbourCursor::new();
            let t = Instant::now();
            for &j in &path {
                mem.nearest_with(&mut cursor, mem.key(j), 20, &mut out);
            }
            let cursor_us = t.elapsed().as_secs_f64() * 1e6 / path.len() as f64;
            let hits = format!("{:.0} %", 100.0 * cursor.hits as f64 / (cursor.hits + cursor.misses) as f64);
            let bounded = |search: Approximation| {
                let (mut previous, mut out) = (Vec::new(), Vec::new());
                let t = Instant::now();
                for &j in &path {
                    mem.nearest_hinted(mem.key(j), 20, search, &previous, &mut out);
                    std::mem::swap(&mut previous, &mut out);
                }
                t.elapsed().as_secs_f64() * 1e6 / path.len() as f64
            };
            let (bounded_us, approx_us) = (bounded(Approximation::EXACT), bounded(ReachingParams::default().search()));
            let same = if reference.is_empty() {
                reference = found;
                "(reference)".to_owned()
            } else {
                let agree = found.iter().zip(&reference).filter(|(a, b)| a == b).count();
                format!("{agree}/{}", queries.len())
            };
            println!(
                "| {n} | {kind:?} | {insert_ms:.1} | {query_us:.2} | {plain_us:.2} | {cursor_us:.2} | {hits} | {bounded_us:.2} | {approx_us:.2} | {same} |"
            );
        }
    }
}

/// Cost per micro-action as the memory grows, with the default neighbour
/// search and with an exact one (ε = 0; up to 200 000 steps, as it is slow).
fn scaling_section() {
    println!("\n## Cost per micro-action, preset arm15-sagg-riac, learning only (no evaluations)\n");
    println!("| reaching.approximation | reaching.max_leaves | steps | seconds | micro-actions/s | µs per micro-action | peak RSS so far (MiB) |");
    println!("|---|---|---|---|---|---|---|");
    let max = bench_max();
    let default = preset("arm15-sagg-riac", 0).reaching;
    // The defaults, then an uncapped and an exact search (those two only up
    // to 200 000 steps: they are the slow ones).
    let variants = [(default.approximation, default.max_leaves), (default.approximation, 0), (0.0, 0)];
    for (i, &(eps, leaves)) in variants.iter().enumerate() {
        if i > 0 && variants[..i].contains(&(eps, leaves)) {
            continue;
        }
        for steps in [20_000, 200_000, 2_000_000] {
            if steps > max || (i > 0 && steps > 200_000) {
                continue;
            }
            let mut c = preset("arm15-sagg-riac", steps);
            c.reaching.approximation = eps;
            c.reaching.max_leaves = leaves;
            let (secs, done) = learning_only(c);
            println!("| {eps} | {leaves} | {done} | {secs:.2} | {:.0} | {:.2} | {:.0} |", done as f64 / secs, secs * 1e6 / done as f64, peak_rss_mib());
        }
    }
}

/// The neighbour search of the arm's Jacobian: the `reaching` fields a
/// section varies.
#[derive(Clone, Copy)]
struct Search {
    order: SearchOrder,
    epsilon: f64,
    max_leaves: usize,
    bounded: bool,
    /// `reaching.candidates`.
    candidates: u32,
}

impl Search {
    fn apply(self, r: &mut ReachingParams) {
        (r.search, r.approximation, r.max_leaves, r.bound_by_previous, r.candidates) =
            (self.order, self.epsilon, self.max_leaves, self.bounded, self.candidates);
    }
}

/// The cost of a micro-action as the memory grows, within one run: the
/// average over each interval between two marks (a whole-run average hides
/// how much the last micro-actions cost), then the work of a neighbour search
/// over the same intervals, which does not depend on the machine's load.
fn growth_section() {
    println!("\n## Marginal cost per micro-action as the memory grows, preset arm15-sagg-riac, learning only\n");
    let max = bench_max_or(2_000_000);
    let marks: Vec<u64> = [20_000, 50_000, 100_000, 200_000, 500_000, 1_000_000, 2_000_000, 4_000_000, 8_000_000].into_iter().filter(|&m| m <= max).collect();
    let default = preset("arm15-sagg-riac", 0);
    let r = &default.reaching;
    let preset_search = Search { order: r.search, epsilon: r.approximation, max_leaves: r.max_leaves, bounded: r.bound_by_previous, candidates: r.candidates };
    let capacity = default.memory.capacity;
    // The preset; without its leaf cap (exact); the depth-first search the
    // arm30 presets and arm3-mcsagg use (ε = 1, 32 leaves, bounded by the
    // previous answer, a search every estimate), whose work grows as a
    // power of n; with (or without) a bounded memory; and with a search at
    // every estimate.
    let other_capacity = if capacity == 0 { 200_000 } else { 0 };
    let previous_default = Search { order: SearchOrder::DepthFirst, epsilon: 1.0, max_leaves: 32, bounded: true, candidates: 0 };
    let variants = [
        (preset_search, capacity),
        (Search { max_leaves: 0, ..preset_search }, capacity),
        (previous_default, capacity),
        (preset_search, other_capacity),
        (Search { candidates: 0, ..preset_search }, capacity),
    ];
    let header: Vec<String> = marks.iter().map(|m| format!("≤ {m}")).collect();
    println!(
        "| reaching.search | approximation | max_leaves | bound_by_previous | candidates | memory.capacity | µs per micro-action over steps {} |",
        header.join(" | ")
    );
    println!("|---|---|---|---|---|---|{}", "---|".repeat(marks.len()));
    // `BABBLE_BENCH_ROWS=1,4`: only those rows (each is a whole run).
    let rows: Option<Vec<usize>> = std::env::var("BABBLE_BENCH_ROWS").ok().map(|v| v.split(',').filter_map(|r| r.trim().parse().ok()).collect());
    let (mut work_rows, mut fit_rows) = (Vec::new(), Vec::new());
    // The memory's mean size over each interval, the x of the fits below.
    let sizes: Vec<f64> = marks
        .iter()
        .scan(0.0, |prev, &m| {
            let mid = (*prev + m as f64) / 2.0;
            *prev = m as f64;
            Some(mid)
        })
        .collect();
    for (row, (search, capacity)) in variants.into_iter().enumerate() {
        if rows.as_ref().is_some_and(|r| !r.contains(&(row + 1))) {
            continue;
        }
        let mut c = preset("arm15-sagg-riac", *marks.last().expect("a mark"));
        search.apply(&mut c.reaching);
        c.memory.capacity = capacity;
        let mut run = Run::new(c, Vec::new()).expect("valid");
        let (mut cells, mut work, mut nodes, mut next) = (Vec::new(), Vec::new(), Vec::new(), 0);
        let (mut t0, mut s0, mut w0) = (Instant::now(), 0, run.learner().search_work());
        while next < marks.len() {
            if run.next().is_none() || run.steps() >= marks[next] {
                let done = run.steps();
                cells.push(format!("{:.1}", t0.elapsed().as_secs_f64() * 1e6 / (done - s0).max(1) as f64));
                let w = run.learner().search_work();
                let d = w - w0;
                let per = |x: u64| x as f64 / d.searches.max(1) as f64;
                let searches = d.searches as f64 / (done - s0).max(1) as f64;
                work.push(format!("{searches:.3} · {:.0} / {:.1}", per(d.nodes), per(d.leaves_read)));
                nodes.push(per(d.nodes));
                (t0, s0, w0) = (Instant::now(), done, w);
                next += 1;
            }
        }
        let Search { order, epsilon, max_leaves, bounded, candidates } = search;
        let setting = format!("| {order:?} | {epsilon} | {max_leaves} | {bounded} | {candidates} | {capacity} |");
        println!("{setting} {} |", cells.join(" | "));
        work_rows.push(format!("{setting} {} |", work.join(" | ")));
        // The first interval is the tree's warm-up; fit the others.
        if nodes.len() >= 4 {
            let log_n: Vec<f64> = sizes[1..nodes.len()].iter().map(|s| s.log2()).collect();
            let (slope, _, log_rms) = least_squares(&log_n, &nodes[1..]);
            let ln_y: Vec<f64> = nodes[1..].iter().map(|y| y.ln()).collect();
            let ln_n: Vec<f64> = log_n.iter().map(|x| x * std::f64::consts::LN_2).collect();
            let (exponent, c, _) = least_squares(&ln_n, &ln_y);
            let power: Vec<f64> = ln_n.iter().map(|x| (c + exponent * x).exp()).collect();
            let power_rms = (nodes[1..].iter().zip(&power).map(|(y, p)| (y - p).powi(2)).sum::<f64>() / power.len() as f64).sqrt();
            let closer = if log_rms < power_rms { "a + b·log n" } else { "c·n^α" };
            fit_rows.push(format!("{setting} {slope:.0} | {log_rms:.1} | {exponent:.2} | {power_rms:.1} | {closer} |"));
        }
    }
    // Counted in the same runs: searches per micro-action, and nodes entered
    // / leaves read per search.
    println!(
        "\n| reaching.search | approximation | max_leaves | bound_by_previous | candidates | memory.capacity | searches per micro-action · tree nodes / leaves read per search over steps {} |",
        header.join(" | ")
    );
    println!("|---|---|---|---|---|---|{}", "---|".repeat(marks.len()));
    for row in work_rows {
        println!("{row}");
    }
    if !fit_rows.is_empty() {
        println!("\nTree nodes per search against the memory's mean size n over each interval after the first, fitted");
        println!("as a + b·log₂ n and as c·n^α (least squares; the exponent's fit in log–log): which is closer.\n");
        println!(
            "| reaching.search | approximation | max_leaves | bound_by_previous | candidates | memory.capacity | b: nodes per doubling | rms | α | rms | closer fit |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for row in fit_rows {
            println!("{row}");
        }
    }
}

/// Least-squares line y ≈ a + b·x: (b, a, rms of the residuals).
fn least_squares(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let rms = (x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum::<f64>() / n).sqrt();
    (b, a, rms)
}

fn eval_section() {
    println!("\n## Evaluations (preset arm15-sagg-riac, 200 000 steps, 100 test goals)\n");
    println!(
        "| evaluation every | evaluations | evaluation.candidates | evaluation.approximation | seconds | share of the run | searches in evaluations | final mean error |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    // Learning alone (no test goals: its evaluations cost nothing), and the searches it makes.
    let start = Instant::now();
    let mut run = Run::new(preset("arm15-sagg-riac", 200_000), Vec::new()).expect("valid");
    for _ in run.by_ref() {}
    let (base, learning_searches) = (start.elapsed().as_secs_f64(), run.learner().search_work().searches);
    for every in [0u64, 20_000] {
        // A search every step, 6 × k candidates provably the nearest, and the default.
        for (candidates, approximation) in [(0, 0.0), (6, 0.0), (3, 0.5)] {
            let mut c = preset("arm15-sagg-riac", 200_000);
            c.evaluation.every = every;
            (c.evaluation.candidates, c.evaluation.approximation) = (candidates, approximation);
            let start = Instant::now();
            let mut run = Run::new(c, test_goals()).expect("valid");
            let last = run.by_ref().filter_map(|e| if let Event::Evaluation(e) = e { Some(e.mean) } else { None }).last();
            let secs = start.elapsed().as_secs_f64();
            let searches = run.learner().search_work().searches - learning_searches;
            let evals = 200_000u64.checked_div(every).map_or(2, |n| n + 1);
            let label = if every == 0 { "first and last step only".into() } else { every.to_string() };
            let last = last.map_or("—".into(), |m| format!("{m:.3}"));
            println!(
                "| {label} | {evals} | {candidates} | {approximation} | {secs:.2} | {:.0} % | {searches} | {last} |",
                100.0 * (secs - base).max(0.0) / secs
            );
        }
    }
}

fn episodic_section() {
    println!("\n## Episodic arm (15 DOF), goals (experimentations) per second\n");
    println!("| strategy | experimentations | seconds | per second |");
    println!("|---|---|---|---|");
    for s in ["sagg-riac", "sagg-random", "actuator-random"] {
        let (secs, done) = learning_only(config(s, 15, 100_000, "kd-tree", 0, "episodic-arm"));
        println!("| {s} | {done} | {secs:.2} | {:.0} |", done as f64 / secs);
    }
}

/// McSAGG-RIAC against SAGG-RIAC, 15 DOF, learning only. With every constraint
/// off McSAGG-RIAC makes exactly SAGG-RIAC's moves (a test checks it), so the
/// difference is the clock's own cost: ψ, stage detection and one event per
/// attempt. With constraints on, the runs differ in what they do, not only in
/// what it costs. Timings are medians of `BABBLE_BENCH_REPEAT` (default 5) runs.
fn maturation_section() {
    let steps: u64 = std::env::var("BABBLE_BENCH_STEPS").ok().and_then(|v| v.parse().ok()).unwrap_or(30_000);
    let repeat: usize = std::env::var("BABBLE_BENCH_REPEAT").ok().and_then(|v| v.parse().ok()).unwrap_or(5);
    println!("\n## Maturation: 15-DOF arm, {steps} micro-actions, no evaluations, median of {repeat} runs\n");
    println!("| strategy | constraints | median seconds | micro-actions/s | min–max seconds |");
    println!("|---|---|---|---|---|");
    let off = "[maturation.period]\nenabled = false\n[maturation.tolerance]\nenabled = false\n[maturation.ranges]\nenabled = false\n[maturation.goal_space]\nenabled = false\n";
    let goal_only = "[maturation.period]\nenabled = false\n[maturation.tolerance]\nenabled = false\n[maturation.ranges]\nenabled = false\n";
    let cases = [("sagg-riac", "—", ""), ("mcsagg-riac", "none (clock only)", off), ("mcsagg-riac", "goal space", goal_only), ("mcsagg-riac", "all four", "")];
    for (strategy, label, extra) in cases {
        let mut times: Vec<f64> = (0..repeat)
            .map(|_| {
                let base = format!("strategy = \"{strategy}\"\nsteps = {steps}\nseed = 1\n[arm]\ndofs = 15\n[evaluation]\nevery = 0\n{extra}");
                learning_only(toml::from_str(&base).expect("bench config")).0
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!("| {strategy} | {label} | {median:.2} | {:.0} | {:.2}–{:.2} |", steps as f64 / median, times[0], times[times.len() - 1]);
    }
}

/// A run's snapshot at the end of the preset arm15-sagg-riac, 200 000 and
/// 2 000 000 steps: its size, and the time to take it and to restore it.
fn snapshot_section() {
    println!("\n## Snapshots, preset arm15-sagg-riac, at the end of the run\n");
    println!("| steps | samples in memory | bytes | bytes per sample | snapshot ms | restore ms |");
    println!("|---|---|---|---|---|---|");
    for steps in [200_000, 2_000_000] {
        if steps > bench_max() {
            continue;
        }
        let mut run = Run::new(preset("arm15-sagg-riac", steps), test_goals()).expect("valid");
        for _ in run.by_ref() {}
        let start = Instant::now();
        let bytes = run.snapshot();
        let saved = start.elapsed().as_secs_f64();
        let (steps_done, samples) = (run.steps(), run.learner().memory_len());
        // A resume restores in a process that holds no other run.
        drop(run);
        let start = Instant::now();
        let restored = Run::restore(&bytes, test_goals()).expect("its own snapshot");
        let read = start.elapsed().as_secs_f64();
        assert_eq!(restored.steps(), steps_done);
        println!("| {steps} | {samples} | {} | {:.0} | {:.0} | {:.0} |", bytes.len(), bytes.len() as f64 / samples as f64, saved * 1e3, read * 1e3);
    }
}

/// A whole run of the preset arm15-sagg-riac with its evaluations (every
/// 20 000 steps, 100 test goals): driven by the iterator, and by
/// `Run::work`, whose longest call while an evaluation is under way is how
/// long a driver that pauses between calls may have to wait; then the same
/// run with a memory bounded above its size, which evaluates at once rather
/// than later on the memory's first samples: the figures must be the same.
/// 200 000 steps, or `BABBLE_BENCH_MAX`; a longer run evaluates every tenth
/// of it and is only driven by `Run::work`.
fn work_section() {
    let steps = bench_max_or(200_000);
    let long = steps > 200_000;
    println!("\n## A whole run with its evaluations, preset arm15-sagg-riac, {steps} steps, 100 test goals\n");
    println!("| driven by | seconds | longest call while evaluating (ms) | mean call while evaluating (ms) | longest round (ms) | calls while evaluating |");
    println!("|---|---|---|---|---|---|");
    let config = || {
        let mut c = preset("arm15-sagg-riac", steps);
        c.evaluation.every = if long { steps / 10 } else { 20_000 };
        c
    };
    if !long {
        let (secs, _) = time_run(config(), test_goals());
        println!("| the iterator | {secs:.2} | | | | |");
    }
    let start = Instant::now();
    let mut run = Run::new(config(), test_goals()).expect("valid");
    let (mut events, mut longest, mut calls, mut evaluating) = (Vec::new(), [0.0f64; 2], 0, 0.0);
    loop {
        let t = Instant::now();
        let w = run.work(&mut events);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        match w {
            Work::Evaluating { .. } => {
                longest[0] = longest[0].max(ms);
                evaluating += ms;
                calls += 1;
            }
            Work::Round => longest[1] = longest[1].max(ms),
            Work::Finished => break,
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!("| `Run::work` | {secs:.2} | {:.0} | {:.1} | {:.0} | {calls} |", longest[0], evaluating / f64::from(calls.max(1)), longest[1]);
    if long {
        return;
    }
    let later: Vec<EvaluationPoint> = events.iter().filter_map(|e| if let Event::Evaluation(p) = e { Some(p.point()) } else { None }).collect();
    let mut c = config();
    c.memory.capacity = steps + 1;
    let at_once: Vec<EvaluationPoint> =
        Run::new(c, test_goals()).expect("valid").filter_map(|e| if let Event::Evaluation(p) = e { Some(p.point()) } else { None }).collect();
    println!("\n| step | mean error, evaluated later (the default) | evaluated at once |");
    println!("|---|---|---|");
    for (a, b) in later.iter().zip(&at_once) {
        println!("| {} | {:.6} | {:.6} |", a.step, a.mean, b.mean);
    }
}

/// The learner's neighbour search, as the search order and leaf cap vary:
/// time, and how near its answer is to the exact one, on a real memory.
fn search_section() {
    println!("\n## Neighbour searches (15 DOF, k = 20, memory of a SAGG-RIAC run with the engine's defaults)\n");
    println!("2 000 queries along stored trajectories (50 runs of 40 consecutive postures, each");
    println!("moved by ±0.005 rad), bounded by the previous answer where bound_by_previous is");
    println!("true, as the controller asks. Recall: share of the exact 20 nearest found; k-th");
    println!("ratio: distance of the 20th returned over the exact 20th (mean).\n");
    println!("| samples | reaching.search | approximation | max_leaves | bound_by_previous | µs per query | recall | k-th ratio |");
    println!("|---|---|---|---|---|---|---|---|");
    let max = bench_max();
    for steps in [20_000u64, 200_000, 2_000_000].into_iter().filter(|&s| s <= max) {
        let learner = learned_arm(15, steps);
        let memory = learner.memory();
        let n = memory.len();
        let mut rng = Rng::seed_from_u64(5);
        let queries: Vec<Vec<f64>> = trajectory_runs(n).map(|j| memory.key(j).iter().map(|k| k + rng.random_range(-0.005..0.005)).collect()).collect();
        let mut exact = Vec::new();
        let reference: Vec<Vec<Neighbour>> = queries
            .iter()
            .map(|q| {
                memory.nearest(q, 20, &mut exact);
                exact.clone()
            })
            .collect();
        let s = |order, epsilon, max_leaves, bounded| Search { order, epsilon, max_leaves, bounded, candidates: 0 };
        let (depth, best) = (SearchOrder::DepthFirst, SearchOrder::BestFirst);
        let variants = [
            s(depth, 1.0, 32, true),
            s(depth, 1.0, 0, true),
            s(best, 1.0, 8, true),
            s(best, 1.0, 32, true),
            s(best, 1.0, 0, true),
            s(best, 0.0, 32, false),
            s(best, 0.0, 64, false),
        ];
        for variant in variants {
            let mut r = ReachingParams::default();
            variant.apply(&mut r);
            let search = r.search();
            let (mut previous, mut out) = (Vec::new(), Vec::new());
            let (mut found, mut ratio) = (0, 0.0);
            let mut answers = Vec::with_capacity(queries.len());
            let t = Instant::now();
            for q in &queries {
                let hints = if variant.bounded { previous.as_slice() } else { &[] };
                memory.nearest_hinted(q, 20, search, hints, &mut out);
                answers.push(out.clone());
                std::mem::swap(&mut previous, &mut out);
            }
            let us = t.elapsed().as_secs_f64() * 1e6 / queries.len() as f64;
            for (got, want) in answers.iter().zip(&reference) {
                found += got.iter().filter(|g| want.iter().any(|w| w.id == g.id)).count();
                ratio += (got[19].dist2 / want[19].dist2.max(f64::MIN_POSITIVE)).sqrt();
            }
            let q = queries.len() as f64;
            let Search { order, epsilon, max_leaves, bounded, .. } = variant;
            println!("| {n} | {order:?} | {epsilon} | {max_leaves} | {bounded} | {us:.2} | {:.3} | {:.3} |", found as f64 / (20.0 * q), ratio / q);
        }
    }
}

/// What the layout of the index costs a learning search as the memory
/// grows: the same searches (the preset's, for `reaching.candidates` ×
/// `reaching.neighbours` samples) on the tree as the learner grows it, its
/// leaves each in their own allocation, and on its packed copy (every
/// node, box, id and point in a few contiguous arrays, in tree order),
/// which evaluations read. Both return the same neighbours. Queries at
/// scattered stored postures (a cold cache, as the learner's searches
/// meet it: one every 12–26 micro-actions, with other work between) and
/// along stored trajectories (a warm one).
fn layout_section() {
    println!("\n## The index's layout and a learning search as the memory grows (15 DOF, the preset's search)\n");
    let r = ReachingParams::default();
    let (k, search) = (r.candidates as usize * babble_engine::learner::arm::neighbours_for(15), r.search());
    println!("{k} neighbours a search, best first, capped at {} leaves; µs per search, median of 3 passes.\n", r.max_leaves);
    println!("| samples | scattered: grown tree | scattered: packed copy | along paths: grown tree | along paths: packed copy |");
    println!("|---|---|---|---|---|");
    let max = bench_max_or(2_000_000);
    for steps in [20_000u64, 200_000, 2_000_000].into_iter().filter(|&s| s <= max) {
        let learner = learned_arm(15, steps);
        let memory = learner.memory();
        let n = memory.len();
        let mut rng = Rng::seed_from_u64(7);
        let scattered: Vec<usize> = (0..2_000).map(|_| rng.random_range(0..n)).collect();
        let paths: Vec<usize> = trajectory_runs(n).collect();
        // The same keys in the same order make the same tree.
        let mut mem = Memory::new(IndexKind::KdTree, 15, 1, 1);
        for i in 0..n {
            mem.push(memory.key(i), &[0.0], &[0.0]);
        }
        let time = |mem: &Memory, ids: &[usize]| {
            let mut out = Vec::new();
            let mut passes: Vec<f64> = (0..3)
                .map(|_| {
                    let t = Instant::now();
                    for &j in ids {
                        mem.nearest_hinted_below(mem.key(j), k, n, search, &[], &mut out);
                    }
                    t.elapsed().as_secs_f64() * 1e6 / ids.len() as f64
                })
                .collect();
            passes.sort_by(f64::total_cmp);
            passes[1]
        };
        let grown = (time(&mem, &scattered), time(&mem, &paths));
        mem.freeze();
        let packed = (time(&mem, &scattered), time(&mem, &paths));
        println!("| {n} | {:.1} | {:.1} | {:.1} | {:.1} |", grown.0, packed.0, grown.1, packed.1);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let want = |s: &str| args.is_empty() || args.iter().any(|a| a == s);
    println!("# babble-engine arm benchmarks ({} build)", if cfg!(debug_assertions) { "debug" } else { "release" });
    if want("index") {
        index_section();
    }
    if want("search") {
        search_section();
    }
    if want("scaling") {
        scaling_section();
    }
    if want("growth") {
        growth_section();
    }
    if want("layout") {
        layout_section();
    }
    if want("eval") {
        eval_section();
    }
    if want("episodic") {
        episodic_section();
    }
    if want("maturation") {
        maturation_section();
    }
    if want("snapshot") {
        snapshot_section();
    }
    if want("work") {
        work_section();
    }
}
