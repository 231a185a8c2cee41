//! End-to-end tests of the `babble` command line: they run the real binary on
//! small experiments (a few thousand micro-actions of the 7-DOF arm) and read
//! the run folders it writes.
//!
//! Run them with `cargo test -p babble --release --test cli`: a debug build
//! of the engine is about 100× slower.

use std::collections::BTreeSet;
use std::path::Path;

mod common;

use common::*;
use serde_json::Value;

const STEPS: &str = "3000";
const EVERY: &str = "evaluation.every=1000";

/// `babble run` of the 7-DOF SAGG-RIAC preset, 3000 steps, into `out`.
fn small_run(tmp: &TempDir, out: &Path, seed: &str, extra: &[&str]) {
    let out = out.to_str().unwrap();
    let mut args = vec!["run", "--preset", "arm7-sagg-riac", "--steps", STEPS, "--seed", seed, "--set", EVERY];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out, "--quiet"]);
    ok(&tmp.0, &args);
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

#[test]
fn same_preset_and_seed_give_byte_identical_run_folders() {
    let tmp = TempDir::new("determinism");
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    small_run(&tmp, &a, "1", &[]);
    small_run(&tmp, &b, "1", &[]);
    assert_eq!(files_in(&a), folder_files());
    assert_eq!(files_in(&a), files_in(&b));
    assert_same_run_files(&a, &b, "differs between two runs with the same seed");
}

#[test]
fn a_different_seed_gives_different_goals() {
    let tmp = TempDir::new("seeds");
    let (a, b) = (tmp.join("s1"), tmp.join("s2"));
    small_run(&tmp, &a, "1", &[]);
    small_run(&tmp, &b, "2", &[]);
    assert_ne!(read(&a.join("goals.csv")), read(&b.join("goals.csv")), "seeds 1 and 2 chose the same goals");
    assert!(read_str(&b.join("config.toml")).lines().any(|l| l.trim() == "seed = 2"), "config.toml does not record seed 2");
}

// ---------------------------------------------------------------------------
// The run folder
// ---------------------------------------------------------------------------

#[test]
fn run_folder_holds_the_documented_files() {
    let tmp = TempDir::new("folder");
    let dir = tmp.join("run");
    small_run(&tmp, &dir, "1", &[]);

    // goals.csv: one row per reaching attempt; 2-D goal space of the arm.
    let (header, rows) = read_csv(&dir.join("goals.csv"));
    assert_eq!(header, ["step", "subgoal", "mode", "region", "goal_0", "goal_1", "start_0", "start_1", "reached_0", "reached_1", "competence", "interest"]);
    assert!(!rows.is_empty(), "no reaching attempt in 3000 steps");
    let mut last_step = 0;
    for r in &rows {
        let step: u64 = r[0].parse().expect("step is an integer");
        assert!(step >= last_step && step <= 3000, "steps not increasing within 0..=3000: {step} after {last_step}");
        last_step = step;
        let c: f64 = r[10].parse().expect("competence is a number");
        assert!((-1.0..=0.0).contains(&c), "competence {c} outside [min_C, 0] = [-1, 0]");
        let interest: f64 = r[11].parse().expect("SAGG-RIAC gives every attempt its region's interest");
        assert!((0.0..=1.0).contains(&interest), "interest {interest} outside [0, max − min competence]");
        for v in &r[4..10] {
            assert!(v.parse::<f64>().expect("coordinates are numbers").is_finite());
        }
    }

    // evaluation.csv: every 1000 steps, 0 included, the last step included.
    let (header, rows) = read_csv(&dir.join("evaluation.csv"));
    assert_eq!(header, ["step", "mean_error", "median_error"]);
    let steps: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(steps, ["0", "1000", "2000", "3000"]);
    for r in &rows {
        let mean: f64 = r[1].parse().unwrap();
        let median: f64 = r[2].parse().unwrap();
        assert!(mean.is_finite() && mean >= 0.0 && median.is_finite() && median >= 0.0, "bad errors {r:?}");
    }

    // evaluation-goals.csv: each evaluation's 100 test goals, in the order of
    // the test-goal file, whose errors give evaluation.csv's mean again.
    let (header, goal_rows) = read_csv(&dir.join("evaluation-goals.csv"));
    assert_eq!(header, ["step", "goal", "goal_0", "goal_1", "reached_0", "reached_1", "error"]);
    assert_eq!(goal_rows.len(), 100 * rows.len());
    let test_goals = read_str(&assets().join("test-goals/arm-half-disc-100.csv"));
    let first_goal: Vec<&str> = test_goals.lines().nth(1).unwrap().split(',').collect();
    for (r, g) in rows.iter().zip(goal_rows.chunks(100)) {
        assert!(g.iter().enumerate().all(|(i, x)| x[0] == r[0] && x[1] == i.to_string()), "rows of step {} out of order", r[0]);
        let num = |s: &str| s.parse::<f64>().unwrap();
        assert_eq!((num(&g[0][2]), num(&g[0][3])), (num(first_goal[0]), num(first_goal[1])), "the first test goal");
        for x in g {
            let error = (num(&x[2]) - num(&x[4])).hypot(num(&x[3]) - num(&x[5]));
            assert!((error - num(&x[6])).abs() < 1e-9, "error is the goal–reached distance: {x:?}");
        }
        let mean = g.iter().map(|x| num(&x[6])).sum::<f64>() / 100.0;
        assert!((mean - num(&r[1])).abs() < 1e-9, "step {}: mean {mean} against {}", r[0], r[1]);
    }

    // summary.json
    let s = read_json(&dir.join("summary.json"));
    assert_eq!(s["name"], "arm7-sagg-riac");
    assert_eq!(s["strategy"], "sagg-riac");
    assert_eq!(s["body"], "arm");
    assert_eq!(s["dofs"], 7);
    assert_eq!(s["seed"], 1);
    assert_eq!(s["steps"], 3000);
    assert_eq!(s["final_evaluation"]["step"], 3000);
    let final_mean = s["final_evaluation"]["mean"].as_f64().expect("final_evaluation.mean");
    let last_mean: f64 = rows.last().unwrap()[1].parse().unwrap();
    assert_eq!(final_mean, last_mean, "summary's final mean differs from evaluation.csv's last row");
    for field in ["goals", "social_goals", "attempts", "regions", "leaves", "memory_samples"] {
        assert!(s[field].is_u64(), "summary.json: `{field}` missing or not a count: {}", s[field]);
    }
    assert_eq!(s["memory_samples"], 3000, "one memory sample per micro-action");
    let attempts = read_csv(&dir.join("goals.csv")).1.len() as u64;
    assert_eq!(s["attempts"].as_u64().unwrap(), attempts, "summary attempts vs goals.csv rows");

    // regions.json
    let regions = read_json(&dir.join("regions.json"));
    check_regions(&regions, 3000, &s);

    // config.toml is the resolved config, overrides and --steps included.
    let config = read_str(&dir.join("config.toml"));
    assert!(config.lines().any(|l| l.trim() == "steps = 3000"), "config.toml:\n{config}");
    assert!(config.lines().any(|l| l.trim() == "every = 1000"), "config.toml:\n{config}");
}

/// Checks the region tree: ids, parents and children agree, every region was
/// created (and split) within the run, and the counts match summary.json.
fn check_regions(regions: &Value, steps: u64, summary: &Value) {
    let list = regions["regions"].as_array().expect("regions.json: `regions` array");
    assert!(!list.is_empty(), "no region at all");
    assert_eq!(regions["space"].as_array().map(Vec::len), Some(2), "the arm's goal space is 2-D");
    let mut leaves = 0;
    for (i, r) in list.iter().enumerate() {
        assert_eq!(r["id"].as_u64(), Some(i as u64), "regions are listed by id");
        let created = r["created_at"].as_u64().expect("created_at");
        assert!(created <= steps, "region {i} created at {created} > {steps}");
        if let Some(split) = r["split_at"].as_u64() {
            assert!(created <= split && split <= steps, "region {i} split at {split}");
        }
        match r["children"].as_array() {
            None => leaves += 1,
            Some(children) => {
                assert_eq!(children.len(), 2, "region {i}: a split makes two children");
                for c in children {
                    let c = &list[c.as_u64().unwrap() as usize];
                    assert_eq!(c["parent"].as_u64(), Some(i as u64));
                    assert_eq!(c["created_at"], r["split_at"], "children are created when their parent splits");
                }
            }
        }
        match r["parent"].as_u64() {
            None => assert_eq!(i, 0, "only the root has no parent"),
            Some(p) => assert!(p < i as u64, "region {i}'s parent {p} is listed after it"),
        }
    }
    assert_eq!(summary["regions"].as_u64(), Some(list.len() as u64), "summary regions vs regions.json");
    assert_eq!(summary["leaves"].as_u64(), Some(leaves), "summary leaves vs regions.json");
}

#[test]
fn regions_split_and_keep_their_history() {
    // A small g_max makes the tree split within 3000 steps.
    let tmp = TempDir::new("regions");
    let dir = tmp.join("run");
    small_run(&tmp, &dir, "1", &["--set", "regions.g_max=5"]);
    let s = read_json(&dir.join("summary.json"));
    let regions = read_json(&dir.join("regions.json"));
    assert_eq!(regions["g_max"], 5);
    check_regions(&regions, 3000, &s);
    assert!(s["regions"].as_u64().unwrap() >= 3, "no split with g_max = 5: {s}");
    // goals.csv names the leaf each attempt went to: an existing region.
    let n = s["regions"].as_u64().unwrap();
    let modes: BTreeSet<String> = read_csv(&dir.join("goals.csv"))
        .1
        .into_iter()
        .map(|r| {
            if !r[3].is_empty() {
                assert!(r[3].parse::<u64>().unwrap() < n, "goals.csv region {} not in regions.json", r[3]);
            }
            r[2].clone()
        })
        .collect();
    let known: BTreeSet<String> = ["uniform", "interest", "random", "lowest-competence"].iter().map(|s| s.to_string()).collect();
    assert!(modes.is_subset(&known), "unexpected goal modes {modes:?}");
    assert!(modes.contains("interest"), "mode 1 (interest) never used after splits: {modes:?}");
}

#[test]
fn every_listed_preset_loads_with_show() {
    let tmp = TempDir::new("presets");
    let list = ok(&tmp.0, &["presets"]);
    let names: Vec<&str> = list.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    for expected in ["arm7-sagg-riac", "arm15-sagg-riac", "arm30-sagg-riac", "arm15-actuator-random"] {
        assert!(names.contains(&expected), "`babble presets` does not list {expected}:\n{list}");
    }
    for name in &names {
        let toml = ok(&tmp.0, &["show", name]);
        assert!(toml.lines().any(|l| l.trim() == format!("name = \"{name}\"")), "`babble show {name}` does not print its name:\n{toml}");
        assert!(toml.contains("[modes]") && toml.contains("[evaluation]"), "`babble show {name}`:\n{toml}");
    }
}

#[test]
fn show_applies_overrides() {
    let tmp = TempDir::new("show");
    let toml = ok(&tmp.0, &["show", "arm15-sagg-riac", "--set", "modes.p1=0.5", "--set", "modes.p2=0.4"]);
    let lines: Vec<&str> = toml.lines().map(str::trim).collect();
    assert!(lines.contains(&"p1 = 0.5") && lines.contains(&"p2 = 0.4") && lines.contains(&"p3 = 0.1"), "{toml}");
}

#[test]
fn custom_assets_folder() {
    // --assets points at another folder with its own presets and test goals.
    let tmp = TempDir::new("assets");
    let custom = tmp.join("my-assets");
    std::fs::create_dir_all(custom.join("presets")).unwrap();
    std::fs::create_dir_all(custom.join("test-goals")).unwrap();
    std::fs::copy(assets().join("presets/arm7-sagg-riac.toml"), custom.join("presets/mini.toml")).unwrap();
    let goals = ok(&tmp.0, &["test-goals", "--n", "10", "--seed", "7"]);
    std::fs::write(custom.join("test-goals/arm-half-disc-100.csv"), goals).unwrap();
    let a = custom.to_str().unwrap();
    assert_eq!(ok(&tmp.0, &["presets", "--assets", a]).trim(), "mini");
    let out = tmp.join("run");
    ok(&tmp.0, &["run", "--assets", a, "--preset", "mini", "--steps", "500", "--set", "evaluation.every=250", "--out", out.to_str().unwrap(), "-q"]);
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["name"], "mini");
    assert_eq!(s["final_evaluation"]["step"], 500);
}

// ---------------------------------------------------------------------------
// Bad input is refused, naming what is wrong
// ---------------------------------------------------------------------------

/// `babble run --preset arm7-sagg-riac EXTRA` must fail, say `needle` on
/// stderr, and leave no run folder behind. `--steps 1000` keeps a run that is
/// wrongly accepted short (it would override `--set steps=…`, so the tests of
/// `steps` pass `with_steps = false`).
fn refused_with(with_steps: bool, extra: &[&str], needle: &str) -> String {
    let tmp = TempDir::new("refused");
    let out = tmp.join("run");
    let mut args = vec!["run", "--preset", "arm7-sagg-riac", "-q", "--out", out.to_str().unwrap()];
    if with_steps {
        args.extend_from_slice(&["--steps", "1000"]);
    }
    args.extend_from_slice(extra);
    let err = fails(&tmp.0, &args);
    assert!(err.contains(needle), "stderr of `babble {}` does not mention `{needle}`:\n{err}", args.join(" "));
    assert!(!out.join("summary.json").exists() && !out.join("config.toml").exists(), "a refused run wrote files");
    err
}

fn refused(extra: &[&str], needle: &str) -> String {
    refused_with(true, extra, needle)
}

#[test]
fn unknown_preset_is_refused_with_the_known_ones() {
    let tmp = TempDir::new("unknown-preset");
    let err = fails(&tmp.0, &["run", "--preset", "arm7-no-such-strategy", "--steps", "10", "-q", "--out", tmp.join("r").to_str().unwrap()]);
    assert!(err.contains("arm7-no-such-strategy"), "{err}");
    assert!(err.contains("arm7-sagg-riac") && err.contains("arm15-sagg-riac"), "known presets not listed:\n{err}");
    let err = fails(&tmp.0, &["show", "nope"]);
    assert!(err.contains("nope") && err.contains("arm15-sagg-riac"), "{err}");
}

#[test]
fn a_mistyped_preset_gets_the_one_it_was_likely_meant_to_be_and_a_bad_step_budget_a_word_about_steps() {
    let tmp = TempDir::new("did-you-mean");
    let out = tmp.join("r");
    let out = out.to_str().unwrap();
    let err = fails(&tmp.0, &["run", "--preset", "arm15-sagg-riax", "--steps", "10", "-q", "--out", out]);
    assert!(err.contains("did you mean `arm15-sagg-riac`?"), "{err}");
    for (steps, needle) in [("-5", "at least 1, not -5"), ("0", "at least 1, not 0"), ("lots", "whole number of steps")] {
        let err = fails(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", steps, "-q", "--out", out]);
        assert!(err.contains(needle), "--steps {steps}: {err}");
        let err = fails(&tmp.0, &["compare", "--strategies", "sagg-riac", "--dofs", "7", "--steps", steps, "--out", out]);
        assert!(err.contains(needle), "compare --steps {steps}: {err}");
    }
}

#[test]
fn mode_probabilities_must_sum_to_one() {
    refused(&["--set", "modes.p3=0.5"], "modes");
    refused(&["--set", "modes.p3=0.5"], "set the three together");
}

#[test]
fn negative_steps_are_refused() {
    refused_with(false, &["--set", "steps=-5"], "steps");
}

#[test]
fn zero_steps_are_refused() {
    refused_with(false, &["--set", "steps=0"], "steps");
    refused_with(false, &["--steps", "0"], "steps");
}

#[test]
fn nan_velocity_is_refused() {
    refused(&["--set", "reaching.velocity=nan"], "reaching.velocity");
}

#[test]
fn too_many_dofs_are_refused() {
    refused(&["--set", "arm.dofs=1000"], "arm.dofs");
}

#[test]
fn unknown_fields_are_refused() {
    refused(&["--set", "stepz=3"], "stepz");
    refused(&["--set", "arm.foo=1"], "foo");
}

#[test]
fn malformed_override_is_refused() {
    refused(&["--set", "modes.p1"], "modes.p1");
}

#[test]
fn bad_overrides_are_refused_by_show_too() {
    let tmp = TempDir::new("show-bad");
    let err = fails(&tmp.0, &["show", "arm7-sagg-riac", "--set", "modes.p3=0.5"]);
    assert!(err.contains("modes"), "{err}");
}

#[test]
fn an_existing_run_is_kept_without_force_and_replaced_with_it() {
    let tmp = TempDir::new("force");
    let dir = tmp.join("run");
    small_run(&tmp, &dir, "1", &[]);
    let before: Vec<Vec<u8>> = RUN_FILES.iter().map(|f| read(&dir.join(f))).collect();

    let d = dir.to_str().unwrap();
    let err = fails(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", "1000", "--seed", "2", "--out", d, "-q"]);
    assert!(err.contains("--force"), "the refusal does not say how to overwrite:\n{err}");
    for (f, old) in RUN_FILES.iter().zip(&before) {
        assert!(&read(&dir.join(f)) == old, "{f} changed although the run was refused");
    }

    // With --force the folder holds the new run, identical to a fresh one.
    ok(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", "1000", "--seed", "2", "--out", d, "-q", "--force"]);
    let fresh = tmp.join("fresh");
    ok(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", "1000", "--seed", "2", "--out", fresh.to_str().unwrap(), "-q"]);
    assert_eq!(files_in(&dir), files_in(&fresh));
    assert_same_run_files(&dir, &fresh, "--force left traces of the old run");
}

// ---------------------------------------------------------------------------
// compare
// ---------------------------------------------------------------------------

#[test]
fn compare_writes_table_curves_and_figures() {
    let tmp = TempDir::new("compare");
    let out = tmp.join("cmp");
    let o = out.to_str().unwrap();
    let args = [
        "compare",
        "--strategies",
        "sagg-riac,actuator-random",
        "--dofs",
        "7",
        "--seeds",
        "2",
        "--steps",
        "2000",
        "--set",
        EVERY,
        "--jobs",
        "2",
        "--out",
        o,
        "--quiet",
    ];
    ok(&tmp.0, &args);

    let table = read_str(&out.join("compare.md"));
    for s in ["sagg-riac", "actuator-random"] {
        assert!(table.lines().any(|l| l.starts_with("| 7 |") && l.contains(&format!(" {s} "))), "{s} missing:\n{table}");
    }
    // The last column: the share of a strategy's own goals in the reachable
    // area, a number in [0, 1] for SAGG-RIAC; ACTUATOR-Random chooses none.
    let last_cell = |s: &str| {
        let row = table.lines().find(|l| l.contains(&format!(" {s} "))).unwrap();
        row.trim_end_matches('|').rsplit('|').next().unwrap().trim().to_owned()
    };
    let share: f64 = last_cell("sagg-riac").split(' ').next().unwrap().parse().expect("a share");
    assert!((0.0..=1.0).contains(&share), "{table}");
    assert_eq!(last_cell("actuator-random"), "—", "{table}");

    let (header, rows) = read_csv(&out.join("runs.csv"));
    assert_eq!(&header[..4], ["strategy", "dofs", "seed", "steps"]);
    assert_eq!(rows.len(), 4, "2 strategies × 1 DOF × 2 seeds");
    let cells: BTreeSet<(String, String)> = rows.iter().map(|r| (r[0].clone(), r[2].clone())).collect();
    assert_eq!(cells.len(), 4, "duplicate rows in runs.csv: {rows:?}");
    assert!(rows.iter().all(|r| r[1] == "7" && r[3] == "2000"), "{rows:?}");

    let (header, rows) = read_csv(&out.join("curves.csv"));
    assert_eq!(&header[..3], ["strategy", "dofs", "step"]);
    assert_eq!(rows.len(), 2 * 3, "2 strategies × evaluation at 0, 1000, 2000");

    for f in ["fig7-error-curves.png", "fig7-error-curves.svg", "fig6-goals-7dof.png"] {
        let p = out.join(f);
        assert!(p.is_file() && std::fs::metadata(&p).unwrap().len() > 0, "{f} missing or empty");
    }
    assert!(read(&out.join("fig7-error-curves.png")).starts_with(b"\x89PNG"), "not a PNG");
    assert!(read_str(&out.join("fig7-error-curves.svg")).contains("<svg"), "not an SVG");

    // Each run of the grid is an ordinary run folder, the same as `babble run`.
    let one = out.join("runs/arm7-sagg-riac-s2");
    assert_eq!(files_in(&one), folder_files());
    let single = tmp.join("single");
    ok(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", "2000", "--seed", "2", "--set", EVERY, "--out", single.to_str().unwrap(), "-q"]);
    assert_same_run_files(&one, &single, "compare's run differs from `babble run`'s");
}

/// `--first-seed` moves the whole seed range: held-out seeds for tuning.
#[test]
fn compare_runs_the_seed_range_from_first_seed() {
    let tmp = TempDir::new("compare-seeds");
    let out = tmp.join("cmp");
    let o = out.to_str().unwrap();
    ok(&tmp.0, &["compare", "--strategies", "sagg-riac", "--dofs", "7", "--seeds", "2", "--first-seed", "11", "--steps", "2000", "--out", o, "-q"]);
    let (_, rows) = read_csv(&out.join("runs.csv"));
    let seeds: BTreeSet<String> = rows.iter().map(|r| r[2].clone()).collect();
    assert_eq!(seeds, ["11", "12"].map(String::from).into(), "{rows:?}");
    assert!(out.join("runs/arm7-sagg-riac-s11").is_dir() && !out.join("runs/arm7-sagg-riac-s1").exists());
    assert!(out.join("fig6-goals-7dof.png").is_file(), "Fig. 6 is drawn from the first seed of the range");
    let err = fails(&tmp.0, &["compare", "--dofs", "7", "--seeds", "2", "--first-seed", &u64::MAX.to_string(), "--out", o, "-q"]);
    assert!(err.contains("--first-seed"), "{err}");
}

/// A template without {dofs} serves every size: --dofs sets `arm.dofs` on
/// it, each size its own run folders and rows.
#[test]
fn compare_sizes_one_preset_when_the_template_has_no_dofs() {
    let tmp = TempDir::new("compare-sized");
    let out = tmp.join("cmp");
    let o = out.to_str().unwrap();
    ok(
        &tmp.0,
        &["compare", "--template", "arm15-{strategy}", "--strategies", "sagg-riac", "--dofs", "3,20", "--seeds", "1", "--steps", "300", "--out", o, "-q"],
    );
    let (_, rows) = read_csv(&out.join("runs.csv"));
    let dofs: BTreeSet<String> = rows.iter().map(|r| r[1].clone()).collect();
    assert_eq!(dofs, ["20", "3"].map(String::from).into(), "{rows:?}");
    for d in [3, 20] {
        let config = std::fs::read_to_string(out.join(format!("runs/arm15-sagg-riac-{d}dof-s1/config.toml"))).unwrap();
        assert!(config.contains(&format!("dofs = {d}\n")), "{config}");
    }
}

#[test]
fn compare_refuses_unknown_strategy_and_missing_presets() {
    let tmp = TempDir::new("compare-bad");
    let o = tmp.join("cmp");
    let o = o.to_str().unwrap();
    let err = fails(&tmp.0, &["compare", "--strategies", "bogus", "--dofs", "7", "--seeds", "1", "--steps", "10", "--out", o, "-q"]);
    assert!(err.contains("bogus"), "{err}");
    // There are no 3-DOF presets.
    let err = fails(&tmp.0, &["compare", "--strategies", "sagg-riac", "--dofs", "3", "--seeds", "1", "--steps", "10", "--out", o, "-q"]);
    assert!(err.contains("arm3-sagg-riac"), "{err}");
}

// ---------------------------------------------------------------------------
// McSAGG-RIAC
// ---------------------------------------------------------------------------

fn mcsagg_run(tmp: &TempDir, out: &Path, seed: &str) {
    let out = out.to_str().unwrap();
    ok(&tmp.0, &["run", "--preset", "arm3-mcsagg", "--steps", "4000", "--seed", seed, "--out", out, "--quiet"]);
}

#[test]
fn mcsagg_run_writes_the_clock_and_its_figures_deterministically() {
    let tmp = TempDir::new("mcsagg");
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    mcsagg_run(&tmp, &a, "3");
    mcsagg_run(&tmp, &b, "3");
    let mut expect = folder_files();
    for f in ["maturation.csv", "fig10a-constraints.png", "fig10a-constraints.svg", "fig10b-clock.png", "fig10b-clock.svg"] {
        expect.insert(f.to_owned());
    }
    assert_eq!(files_in(&a), expect);
    assert_same_run_files(&a, &b, "differs between two McSAGG-RIAC runs with the same seed");
    for f in ["maturation.csv", "fig10a-constraints.svg", "fig10b-clock.svg"] {
        assert!(read(&a.join(f)) == read(&b.join(f)), "{f} differs between two runs with the same seed");
    }
    assert!(read(&a.join("fig10b-clock.png")).starts_with(b"\x89PNG"));

    // maturation.csv: one row per reaching attempt, ψ never falling, within
    // [0, ψ_max], each constraint the preset's formula of ψ.
    let (header, rows) = read_csv(&a.join("maturation.csv"));
    assert_eq!(header, ["step", "psi", "period", "tolerance", "radius", "sigma", "r_0", "r_1", "r_2"]);
    let attempts = read_csv(&a.join("goals.csv")).1.len();
    assert_eq!(rows.len(), attempts);
    let num = |s: &str| s.parse::<f64>().unwrap_or_else(|_| panic!("`{s}` is not a number"));
    let mut last = 0.0;
    for r in &rows {
        let psi = num(&r[1]);
        assert!(psi >= last && psi <= 10.0, "ψ {psi} after {last}");
        last = psi;
        let period = if psi < 5.0 {
            3.0
        } else if psi < 10.0 {
            2.0
        } else {
            1.0
        };
        assert_eq!(num(&r[2]), period, "{r:?}");
        assert!((num(&r[3]) - (5.0 - 0.4 * psi)).abs() < 1e-9, "{r:?}");
        assert!((num(&r[4]) - (10.0 + 10.0 * psi)).abs() < 1e-9, "{r:?}");
        assert_eq!(r[5], "", "the arm has no control window: σ is empty");
        let ranges: Vec<f64> = r[6..].iter().map(|v| num(v)).collect();
        for (i, k) in [0.6, 0.45, 0.3].iter().enumerate() {
            assert!((ranges[i] - (0.2 + k * psi).min(std::f64::consts::PI)).abs() < 1e-9, "{r:?}");
        }
    }
    assert!(last > 0.0, "ψ never moved in 4000 steps");
    // ψ cannot move before the clock's window of ζ = 40 attempts is full.
    assert!(rows[..39].iter().all(|r| num(&r[1]) == 0.0));

    // summary.json: stages tile the run, the rest hand is the first seed.
    let s = read_json(&a.join("summary.json"));
    let m = &s["maturation"];
    // (serde_json's default float parser may be one ulp off the CSV's value.)
    assert!((m["final_psi"].as_f64().unwrap() - last).abs() < 1e-12);
    let stages = m["stages"].as_array().expect("stages");
    assert_eq!(stages[0]["from"], 0);
    assert_eq!(stages[0]["kind"], "stationary");
    for w in stages.windows(2) {
        assert_eq!(w[0]["to"], w[1]["from"]);
        assert_ne!(w[0]["kind"], w[1]["kind"], "stages alternate");
    }
    assert_eq!(stages.last().unwrap()["to"], 4000);
    let seeds = m["seeds"].as_array().expect("seeds");
    assert_eq!(seeds.len(), 1);
    assert!((seeds[0]["point"][0].as_f64().unwrap() - 50.0).abs() < 1e-9 && seeds[0]["social"] == false);
    // Goals are drawn only around the seed: within R(ψ_final) of the rest hand.
    let (_, goals) = read_csv(&a.join("goals.csv"));
    for g in goals.iter().filter(|g| g[1].is_empty()) {
        let (x, y) = (num(&g[4]), num(&g[5]));
        assert!((x - 50.0).hypot(y) <= 10.0 + 10.0 * last + 1e-9, "goal ({x}, {y}) outside the sphere");
    }
}

#[test]
fn other_strategies_write_no_maturation_file() {
    let tmp = TempDir::new("no-maturation");
    let dir = tmp.join("run");
    small_run(&tmp, &dir, "1", &[]);
    assert!(!dir.join("maturation.csv").exists());
    assert!(read_json(&dir.join("summary.json")).get("maturation").is_none());
}

#[test]
fn bad_maturation_fields_are_named() {
    let err = refused(&["--set", "maturation.clock.window=7"], "maturation.clock.window");
    assert!(err.contains("even"), "{err}");
    refused(&["--set", "maturation.ranges.k_first=0.01", "--set", "maturation.ranges.k_last=0.2"], "maturation.ranges.k_first");
}

// ---------------------------------------------------------------------------
// test-goals
// ---------------------------------------------------------------------------

#[test]
fn test_goals_are_reproducible_and_in_the_half_disc() {
    let tmp = TempDir::new("test-goals");
    let a = ok(&tmp.0, &["test-goals", "--n", "50", "--radius", "50", "--seed", "3"]);
    let b = ok(&tmp.0, &["test-goals", "--n", "50", "--radius", "50", "--seed", "3"]);
    assert_eq!(a, b);
    let c = ok(&tmp.0, &["test-goals", "--n", "50", "--radius", "50", "--seed", "4"]);
    assert_ne!(a, c);
    let mut lines = a.lines();
    assert_eq!(lines.next(), Some("x,y"));
    let points: Vec<(f64, f64)> = lines
        .map(|l| {
            let (x, y) = l.split_once(',').expect("x,y");
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    assert_eq!(points.len(), 50);
    for (x, y) in points {
        assert!(x >= 0.0 && x.hypot(y) <= 50.0, "({x}, {y}) outside the half disc");
    }
    // --out writes the same as standard output.
    let f = tmp.join("g.csv");
    ok(&tmp.0, &["test-goals", "--n", "50", "--radius", "50", "--seed", "3", "--out", f.to_str().unwrap()]);
    assert_eq!(read_str(&f), a);
    // The default set is the one shipped in assets/.
    let default = ok(&tmp.0, &["test-goals"]);
    assert_eq!(default, read_str(&assets().join("test-goals/arm-half-disc-100.csv")));
}

#[test]
fn set_seed_is_honoured_by_run() {
    let tmp = TempDir::new("set-seed");
    let dir = tmp.join("run");
    ok(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--steps", "500", "--set", "seed=5", "--out", dir.to_str().unwrap(), "-q"]);
    let s = read_json(&dir.join("summary.json"));
    assert_eq!(s["seed"], 5, "--set seed=5 was ignored");
}

#[test]
fn test_goals_refuses_a_bad_radius() {
    let tmp = TempDir::new("radius");
    fails(&tmp.0, &["test-goals", "--n", "3", "--radius=nan"]);
    fails(&tmp.0, &["test-goals", "--n", "3", "--radius", "-1"]);
    fails(&tmp.0, &["test-goals", "--n", "0"]);
}

// ---------------------------------------------------------------------------
// The quadruped: same command line, same run folder
// ---------------------------------------------------------------------------

/// A short quadruped run: 60 experimentations, evaluated at 0, 30 and 60
/// (each evaluation is 100 more experimentations: ~5 s in all).
fn quadruped_run(tmp: &TempDir, preset: &str, out: &Path, extra: &[&str]) {
    let out = out.to_str().unwrap();
    let mut args = vec!["run", "--preset", preset, "--steps", "60", "--seed", "3", "--set", "evaluation.every=30"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out, "--quiet"]);
    ok(&tmp.0, &args);
}

#[test]
fn quadruped_runs_are_byte_identical_and_write_3d_goals() {
    let tmp = TempDir::new("quadruped");
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    quadruped_run(&tmp, "quadruped-sagg-riac", &a, &[]);
    quadruped_run(&tmp, "quadruped-sagg-riac", &b, &[]);
    assert_same_run_files(&a, &b, "differs between two quadruped runs with the same seed");
    let (header, rows) = read_csv(&a.join("goals.csv"));
    for col in ["goal_0", "goal_1", "goal_2", "reached_2", "competence"] {
        assert!(header.iter().any(|h| h == col), "goals.csv lacks {col}: {header:?}");
    }
    // One experimentation per attempt: the attempts are the steps.
    assert_eq!(rows.len(), 60);
    let (_, evals) = read_csv(&a.join("evaluation.csv"));
    assert_eq!(evals.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(), ["0", "30", "60"]);
    let summary = read_json(&a.join("summary.json"));
    assert_eq!((summary["body"].as_str(), summary["dofs"].as_u64()), (Some("quadruped"), Some(12)));
    let config = read_str(&a.join("config.toml"));
    assert!(config.contains("[quadruped]") && config.contains("stiffness = 2000.0"), "the body file's values are in config.toml");
}

#[test]
fn mcsagg_in_out_keeps_its_window_and_writes_sigma() {
    let tmp = TempDir::new("in-out");
    let out = tmp.join("io");
    quadruped_run(&tmp, "quadruped-mcsagg-in-out", &out, &[]);
    let (header, rows) = read_csv(&out.join("maturation.csv"));
    let sigma = header.iter().position(|h| h == "sigma").expect("a sigma column");
    let first: f64 = rows[0][sigma].parse().unwrap();
    assert_eq!(first, 0.05, "σ starts at sigma_min");
    assert!(!header.iter().any(|h| h.starts_with("r_")), "a quadruped has no joint-range columns: {header:?}");
}

#[test]
fn window_seed_prints_a_mu_per_synergy_value() {
    let tmp = TempDir::new("window-seed");
    let text = ok(&tmp.0, &["window-seed", "--steps", "40", "--set", "evaluation.every=0"]);
    let line = text.lines().find(|l| l.starts_with("mu = [")).unwrap_or_else(|| panic!("no mu line:\n{text}"));
    let mu: toml::Table = line.parse().unwrap();
    let mu = mu["mu"].as_array().unwrap();
    assert_eq!(mu.len(), 24);
    for (i, v) in mu.iter().enumerate() {
        let v = v.as_float().unwrap();
        let (lo, hi) = if i < 12 { (-std::f64::consts::TAU, std::f64::consts::TAU) } else { (0.0, 1.0) };
        assert!((lo..=hi).contains(&v), "μ_{i} = {v} outside [{lo}, {hi}]");
    }
    assert!(text.contains("babble window-seed --preset quadruped-mcsagg-out"), "the snippet names its command:\n{text}");
    let err = fails(&tmp.0, &["window-seed", "--preset", "arm7-sagg-riac", "--steps", "50"]);
    assert!(err.contains("synergy body"), "{err}");
}

#[test]
fn bad_quadruped_bodies_are_refused_naming_the_field() {
    let tmp = TempDir::new("bad-quadruped");
    for (set, field) in [
        ("quadruped.trunk=[50.0, 0.05, 0.12]", "quadruped.trunk"),
        ("quadruped.timestep=nan", "quadruped.timestep"),
        ("quadruped.duration=100000.0", "quadruped.duration"),
        ("synergy.m=1", "synergy.m"),
        ("maturation.window.mu=[1.0]", "maturation.window.mu"),
    ] {
        let out = tmp.join("q");
        let preset = if set.starts_with("maturation") { "quadruped-mcsagg-in-out" } else { "quadruped-sagg-riac" };
        let err = fails(&tmp.0, &["run", "--preset", preset, "--steps", "10", "--set", set, "--out", out.to_str().unwrap(), "-q"]);
        assert!(err.contains(field), "`--set {set}` is refused without naming {field}:\n{err}");
        assert!(!out.join("summary.json").exists());
    }
}

#[test]
fn test_goals_in_a_box() {
    let tmp = TempDir::new("box-goals");
    let text = ok(&tmp.0, &["test-goals", "--n", "50", "--box=-5,5,-4,4,-1,1"]);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("u,v,theta"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 50);
    assert!(rows.iter().all(|r| r[0].abs() <= 5.0 && r[1].abs() <= 4.0 && r[2].abs() <= 1.0));
    let shipped = read_str(&assets().join("test-goals/quadruped-100.csv"));
    let again = ok(&tmp.0, &["test-goals", "--n", "100", "--seed", "2012", "--box=-5,5,-4,4,-1,1"]);
    assert_eq!(shipped, again, "assets/test-goals/quadruped-100.csv is what its command makes");
    assert!(fails(&tmp.0, &["test-goals", "--box=1,0"]).contains("--box"));
}

// ---------------------------------------------------------------------------
// Replay
// ---------------------------------------------------------------------------

/// Motor babbling reports no event for most rounds; a replay must still run
/// every round of the budget, not stop at the first quiet one.
#[test]
fn a_replayed_motor_babbling_run_runs_its_whole_budget() {
    let tmp = TempDir::new("replay-actuator");
    for preset in ["arm7-actuator-random", "arm7-actuator-riac"] {
        let (run, replay) = (tmp.join(preset), tmp.join(&format!("{preset}-replay")));
        ok(&tmp.0, &["run", "--preset", preset, "--steps", "1000", "--set", "evaluation.every=500", "--out", run.to_str().unwrap(), "-q"]);
        let err = String::from_utf8(babble_in(&tmp.0, &["replay", run.to_str().unwrap()]).stderr).unwrap();
        assert!(err.contains("replayed 1000 steps"), "{preset}: {err}");
        assert_eq!(read_json(&replay.join("summary.json"))["steps"], 1000, "{preset}");
        assert_same_run_files(&run, &replay, "a replay differs from its run");
    }
}

#[test]
fn a_headless_run_records_to_rerun_unless_told_not_to() {
    let tmp = TempDir::new("run-recording");
    let (with, without) = (tmp.join("with"), tmp.join("without"));
    small_run(&tmp, &with, "1", &[]);
    small_run(&tmp, &without, "1", &["--no-recording"]);
    assert!(read(&with.join("recording.rrd")).len() > 1000, "a recording of 3000 steps");
    assert!(!without.join("recording.rrd").exists());
    assert_same_run_files(&with, &without, "recording changed the run");
}

/// A recording's stores and its blueprint's entity paths, read back with
/// Rerun's own decoder: (recordings, blueprints, activated, blueprint paths).
fn recording_layout(path: &Path) -> (usize, usize, bool, BTreeSet<String>) {
    use rerun::log::LogMsg;
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (mut recordings, mut blueprints, mut activated, mut paths) = (BTreeSet::new(), BTreeSet::new(), false, BTreeSet::new());
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        match msg.expect("a well-formed recording") {
            LogMsg::SetStoreInfo(info) => {
                let id = info.info.store_id;
                if id.kind() == rerun::StoreKind::Blueprint {
                    blueprints.insert(format!("{id:?}"))
                } else {
                    recordings.insert(format!("{id:?}"))
                };
            }
            LogMsg::ArrowMsg(id, arrow) if id.kind() == rerun::StoreKind::Blueprint => {
                paths.insert(rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk").entity_path().to_string().trim_start_matches('/').to_owned());
            }
            LogMsg::BlueprintActivationCommand(cmd) => activated |= cmd.make_active && cmd.make_default,
            _ => {}
        }
    }
    (recordings.len(), blueprints.len(), activated, paths)
}

#[test]
fn a_recording_opens_in_babble_s_layout_with_the_goal_space_s_whole_history() {
    let tmp = TempDir::new("recording-layout");
    // The arm: goal space, arm; test error, competence, interest; interventions.
    let arm = tmp.join("arm");
    small_run(&tmp, &arm, "1", &[]);
    // McSAGG-RIAC adds ψ(t); the playground under IAC shows SM(t), the mat, its prediction error and behaviour.
    let mcsagg = tmp.join("mcsagg");
    ok(&tmp.0, &["run", "--preset", "arm3-mcsagg", "--steps", "2000", "--out", mcsagg.to_str().unwrap(), "--quiet"]);
    let playground = tmp.join("playground");
    playground_run(&tmp, "playground-iac", &playground, "400");
    for (dir, views) in [(&arm, 6), (&mcsagg, 7), (&playground, 6)] {
        let (recordings, blueprints, activated, paths) = recording_layout(&dir.join("recording.rrd"));
        assert_eq!((recordings, blueprints, activated), (1, 1, true), "{}: one recording, one blueprint, made active", dir.display());
        let view = |p: &&String| p.starts_with("view/") && p.matches('/').count() == 1;
        assert_eq!(paths.iter().filter(view).count(), views, "{}: {paths:?}", dir.display());
        let whole = paths.iter().filter(|p| p.ends_with("/VisibleTimeRanges")).count();
        assert_eq!(whole, 1, "{}: the space explored shows its whole history: {paths:?}", dir.display());
        assert!(paths.contains("viewport"), "{}", dir.display());
    }
}

// ---------------------------------------------------------------------------
// The Playground Experiment: IAC, its behaviour curves and stages
// ---------------------------------------------------------------------------

fn playground_run(tmp: &TempDir, preset: &str, out: &Path, steps: &str) {
    ok(&tmp.0, &["run", "--preset", preset, "--steps", steps, "--seed", "4", "--set", "evaluation.every=2000", "--out", out.to_str().unwrap(), "--quiet"]);
}

#[test]
fn playground_runs_write_their_behaviour_stages_and_fig2_deterministically() {
    let tmp = TempDir::new("playground");
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    playground_run(&tmp, "playground-iac", &a, "8000");
    playground_run(&tmp, "playground-iac", &b, "8000");
    assert_same_run_files(&a, &b, "differs between two playground runs with the same seed");
    assert_eq!(read(&a.join("primitives.csv")), read(&b.join("primitives.csv")), "primitives.csv differs");
    for f in ["primitives.csv", "experimentations.csv", "fig2-behaviour.png", "fig2-behaviour.svg"] {
        assert!(a.join(f).is_file(), "{f} missing: {:?}", files_in(&a));
    }
    let (header, rows) = read_csv(&a.join("primitives.csv"));
    assert_eq!(
        header,
        [
            "step",
            "bash",
            "bite",
            "turn_head",
            "vocalize",
            "look_none",
            "look_ear",
            "look_toy",
            "look_adult",
            "individuation",
            "affordance",
            "vocal_interaction"
        ]
    );
    // A row every 100 actions; every frequency in [0, 1], the gaze shares summing to 1.
    assert_eq!(rows.len(), 80);
    for r in &rows {
        let v: Vec<f64> = r.iter().map(|x| x.parse().unwrap()).collect();
        assert!(v[1..].iter().all(|f| (0.0..=1.0).contains(f)), "{r:?}");
        assert!((v[5..9].iter().sum::<f64>() - 1.0).abs() < 1e-9, "{r:?}");
    }
    let summary = read_json(&a.join("summary.json"));
    assert_eq!((summary["strategy"].as_str(), summary["body"].as_str(), summary["steps"].as_u64()), (Some("iac"), Some("playground"), Some(8000)));
    let p = &summary["playground"];
    assert_eq!(p["actions"].as_u64(), Some(8000));
    assert!((p["chance"]["individuation"].as_f64().unwrap() - 0.5).abs() < 0.01, "{p}");
    // IAC's first stage, individuation, comes within the first few thousand actions.
    let stages = p["stages"].as_array().unwrap();
    let first = stages.iter().find(|s| s["stage"] == 1).unwrap_or_else(|| panic!("no stage 1 in {p}"));
    assert!(first["frequency"].as_f64() > first["chance"].as_f64(), "{first}");
    assert!(summary["regions"].as_u64().unwrap() > 1, "IAC's regions split: {summary}");
    // The evaluation reaches the test effects with the learned model: better at the end than at 0.
    let (_, evals) = read_csv(&a.join("evaluation.csv"));
    let (start, end): (f64, f64) = (evals[0][1].parse().unwrap(), evals.last().unwrap()[1].parse().unwrap());
    assert!(end < start / 2.0, "test error {start} → {end}");
}

#[test]
fn compare_reports_the_playgrounds_stages_per_strategy() {
    let tmp = TempDir::new("compare-playground");
    let out = tmp.join("cmp");
    #[rustfmt::skip]
    ok(&tmp.0, &["compare", "--template", "playground-{strategy}", "--strategies", "iac,random", "--seeds", "2",
        "--steps", "6000", "--no-recording", "--quiet", "--out", out.to_str().unwrap()]);
    // One run per strategy and seed, not one per default DOF.
    assert_eq!(
        files_in(&out.join("runs")),
        BTreeSet::from(["playground-iac-s1".into(), "playground-iac-s2".into(), "playground-random-s1".into(), "playground-random-s2".into()])
    );
    let table = read_str(&out.join("compare.md"));
    assert!(table.contains("Developmental stages (Table 1)"), "{table}");
    assert!(table.contains("| random | 2 | 0 (0 %) | 0 | 0 | 0 | none ×2 |"), "random choice shows no stage:\n{table}");
    let (header, rows) = read_csv(&out.join("stages.csv"));
    assert_eq!(header[..4], ["strategy", "seed", "actions", "stage_1_from"]);
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().filter(|r| r[0] == "iac").all(|r| !r[3].is_empty()), "IAC runs reach stage 1: {rows:?}");
    assert!(!out.join("fig14-reached.png").exists(), "Fig. 14 is the quadruped's");
    let curves = read_str(&out.join("fig7-error-curves.svg"));
    assert!(curves.contains("actions"), "the x axis counts actions");
}

#[test]
fn iac_needs_a_body_commanded_one_action_at_a_time_and_valid_parameters() {
    let tmp = TempDir::new("bad-iac");
    let out = tmp.join("x");
    let out = out.to_str().unwrap();
    let err = fails(&tmp.0, &["run", "--preset", "arm7-sagg-riac", "--set", "strategy=iac", "--steps", "10", "--out", out]);
    assert!(err.contains("strategy") && err.contains("playground"), "{err}");
    for (set, field) in [
        ("iac.epsilon=1.5", "iac.epsilon"),
        ("iac.c1=1", "iac.c1"),
        ("playground.field_of_view=nan", "playground.field_of_view"),
        ("playground.pan=[1.0, -1.0]", "playground.pan"),
    ] {
        let err = fails(&tmp.0, &["run", "--preset", "playground-iac", "--set", set, "--steps", "10", "--out", out]);
        assert!(err.contains(field), "--set {set}: {err}");
    }
}

// ---------------------------------------------------------------------------
// reproduce
// ---------------------------------------------------------------------------

/// The shipped claims file parses, every claim names a comparison of the file,
/// two of its strategies and one of its sizes (`Claims::load` checks that),
/// and every comparison's presets exist.
#[test]
fn the_claims_file_names_comparisons_and_presets_that_exist() {
    let claims = babble::cli::Claims::load(&assets().join("reproduce/claims.toml")).expect("claims.toml");
    let presets = babble::assets::preset_names(&assets()).unwrap();
    assert!(claims.claims.len() >= 10, "{} claims", claims.claims.len());
    for c in &claims.comparisons {
        for s in &c.strategies {
            for d in &c.dofs {
                let name = c.template.replace("{strategy}", s).replace("{dofs}", &d.to_string());
                assert!(presets.contains(&name), "comparison {}: no preset {name}", c.id);
            }
        }
        assert!(claims.claims.iter().any(|x| x.comparison == c.id), "comparison {} backs no claim", c.id);
    }
    // A claim naming what does not exist is refused with what it named.
    let tmp = TempDir::new("claims-bad");
    let text = std::fs::read_to_string(assets().join("reproduce/claims.toml")).unwrap().replacen("comparison = \"arm-7dof\"", "comparison = \"arm-8dof\"", 1);
    let bad = tmp.join("claims.toml");
    std::fs::write(&bad, text).unwrap();
    let err = babble::cli::Claims::load(&bad).unwrap_err();
    assert!(format!("{err:#}").contains("names comparison `arm-8dof`"), "{err:#}");
}

/// A smoke reproduction runs every comparison, and its report gives every
/// claim a verdict; run again, it runs nothing and writes the same report.
#[test]
fn a_smoke_reproduction_reports_every_claim_and_resumes_without_running_anything() {
    let tmp = TempDir::new("reproduce");
    let out = tmp.join("repro");
    let o = out.to_str().unwrap();
    let args = ["reproduce", "--scale", "smoke", "--out", o];
    let first = babble_in(&tmp.0, &args);
    assert!(first.status.success(), "{}", describe(&args, &first));
    let claims = babble::cli::Claims::load(&assets().join("reproduce/claims.toml")).unwrap();
    let runs: u64 = claims.comparisons.iter().map(|c| c.strategies.len() as u64 * c.dofs.len() as u64 * c.smoke.seeds).sum();
    let said = String::from_utf8_lossy(&first.stderr);
    assert!(said.contains(&format!("{runs} runs ({runs} run now, 0 found finished)")), "{said}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for claim in &claims.claims {
        let row = report.lines().find(|l| l.starts_with(&format!("| {} |", claim.claim))).unwrap_or_else(|| panic!("no row for {}:\n{report}", claim.id));
        assert!(
            ["| reproduced (smoke) |", "| not reproduced (smoke) |", "| inconclusive (smoke) |"].iter().any(|v| row.ends_with(v)),
            "a smoke verdict for {}: {row}",
            claim.id
        );
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("data:image/png;base64,") && html.contains(&claims.claims[0].claim), "a self-contained page");
    let again = babble_in(&tmp.0, &args);
    assert!(again.status.success(), "{}", describe(&args, &again));
    let said = String::from_utf8_lossy(&again.stderr);
    assert!(said.contains(&format!("{runs} runs (0 run now, {runs} found finished)")), "{said}");
    assert_eq!(std::fs::read_to_string(out.join("report.md")).unwrap(), report, "the same report from the same runs");
}

/// `--slurm-dry-run` writes a job array of one `babble run` per run and runs
/// nothing; a task's command line, run by hand as Slurm would run it, writes
/// the very run the comparison expects (it is then found finished).
#[test]
fn compare_for_slurm_writes_a_task_per_run_whose_run_the_comparison_takes_as_its_own() {
    let tmp = TempDir::new("slurm-dry-run");
    let out = tmp.join("cmp");
    let o = out.to_str().unwrap();
    let grid =
        ["compare", "--strategies", "sagg-riac,actuator-random", "--dofs", "7", "--seeds", "2", "--steps", "2000", "--set", EVERY, "--out", o, "--quiet"];
    let mut dry = grid.to_vec();
    dry.extend(["--slurm-dry-run", "--partition", "short", "--time", "00:10:00", "--no-recording"]);
    ok(&tmp.0, &dry);
    let script = std::fs::read_to_string(out.join("slurm/array.sh")).unwrap();
    for line in
        ["#SBATCH --array=0-3", "#SBATCH --partition=short", "#SBATCH --time=00:10:00", "#SBATCH --mem=2G", "#SBATCH --cpus-per-task=1", "SLURM_ARRAY_TASK_ID"]
    {
        assert!(script.contains(line), "{line} in\n{script}");
    }
    let tasks = std::fs::read_to_string(out.join("slurm/tasks.txt")).unwrap();
    assert_eq!(tasks.lines().count(), 4, "{tasks}");
    assert!(tasks.lines().all(|l| l.contains(" run --preset arm7-") && l.contains("--no-recording")), "{tasks}");
    assert!(!out.join("runs/arm7-sagg-riac-s1/summary.json").exists(), "a dry run runs nothing");
    let first = tasks.lines().next().unwrap();
    let ran = std::process::Command::new("bash").arg("-c").arg(first).env("BABBLE_ASSETS", assets()).output().unwrap();
    assert!(ran.status.success(), "{first}: {}", String::from_utf8_lossy(&ran.stderr));
    let mut resume = grid.to_vec();
    resume.extend(["--resume", "--no-recording"]);
    let said = babble_in(&tmp.0, &resume);
    assert!(said.status.success(), "{}", describe(&resume, &said));
    assert!(String::from_utf8_lossy(&said.stderr).contains("4 runs (1 reused)"), "{}", describe(&resume, &said));
}
