//! The journal of a run found on disk after a restart, rebuilt from its files,
//! so that the dashboard draws an earlier run as it drew it live: goals (and
//! their regions' interest) from `goals.csv`, splits and leaves from `regions.json`, the curve from
//! `evaluation.csv`, demonstrations from `demonstrations.csv`, the
//! playground's behaviour from `primitives.csv` (its stages from
//! `summary.json` once it is finished), the interventions from the log.

use std::path::Path;

use anyhow::{Context, Result};
use babble_engine::body::PlanarArm;
use babble_engine::config::BodyKind;
use babble_engine::developmental_stages::Frequencies;
use babble_engine::evaluation::Evaluation;
use babble_engine::event::TreeSpace;
use babble_engine::goal_selection::Mode;
use babble_engine::social::Demonstrator;
use babble_engine::{Config, Event};

use super::live::{Leaf, Live};
use crate::intervention::Intervention;
use crate::run_folder::{RegionsFile, RunFolder, Summary, csv_reader};

/// Fills `live` with what the folder `dir` recorded; `config` is the run's
/// (None when its config.toml cannot be read).
pub fn load(dir: &Path, log: &[Intervention], config: Option<&Config>, live: &mut Live) -> Result<()> {
    let goal_tree = config.is_some_and(|c| c.strategy.is_goal_babbling());
    // (step, order within a step, JSON): goals before the splits they caused.
    let mut entries: Vec<(u64, u8, String)> = Vec::new();
    let goals = dir.join("goals.csv");
    if goals.is_file() {
        let mut reader = csv_reader(&goals)?;
        let header: Vec<String> = reader.headers()?.iter().map(str::to_owned).collect();
        let col = |name: &str| header.iter().position(|h| h == name);
        let cols = |what: &str| (0..).map_while(|d| col(&format!("{what}_{d}"))).collect::<Vec<_>>();
        let (goal, start, reached) = (cols("goal"), cols("start"), cols("reached"));
        let need = |name: &str| col(name).with_context(|| format!("goals.csv has no `{name}` column"));
        let (step, subgoal, mode, region, competence) = (need("step")?, need("subgoal")?, need("mode")?, need("region")?, need("competence")?);
        // Folders written before attempts carried their region's interest have no column.
        let interest = col("interest");
        for row in reader.records() {
            let row = row?;
            if !row[subgoal].is_empty() {
                continue;
            }
            let num = |i: usize| row[i].parse::<f64>().unwrap_or(f64::NAN);
            let e = Event::AttemptFinished {
                step: row[step].parse()?,
                goal: goal.iter().map(|&i| num(i)).collect(),
                start: start.iter().map(|&i| num(i)).collect(),
                reached: reached.iter().map(|&i| num(i)).collect(),
                competence: num(competence),
                subgoal: None,
                mode: serde_json::from_value::<Mode>(serde_json::Value::String(row[mode].to_owned()))?,
                region: row[region].parse().ok(),
                interest: interest.and_then(|i| row[i].parse().ok()),
            };
            entries.push((e.step(), 0, serde_json::to_string(&e)?));
        }
    }
    let regions = dir.join("regions.json");
    let mut leaves = Vec::new();
    if regions.is_file() {
        let file: RegionsFile = serde_json::from_slice(&std::fs::read(&regions)?).context("reading regions.json")?;
        // Files written before the tree was named: the config's kind.
        let space = file.tree.unwrap_or(if goal_tree { TreeSpace::Goal } else { TreeSpace::Motor });
        for r in &file.regions {
            match (r.split_at, r.split_dim, r.split_cut, r.children) {
                (Some(step), Some(dim), Some(cut), Some(children)) => {
                    let e = Event::RegionSplit { step, space, parent: r.id, dim, cut, children };
                    entries.push((step, 1, serde_json::to_string(&e)?));
                }
                // The dashboard draws S′'s leaves and SM(t)'s, not the motor space's.
                _ if space != TreeSpace::Motor => {
                    leaves.push(Leaf { id: r.id, bounds: r.bounds.clone(), interest: r.interest, samples: r.samples, created_at: r.created_at })
                }
                _ => {}
            }
        }
    }
    let evaluation = dir.join("evaluation.csv");
    if evaluation.is_file() {
        let mut reader = csv_reader(&evaluation)?;
        for row in reader.deserialize::<(u64, f64, f64)>() {
            let (step, mean, median) = row?;
            // The curve only: the dashboard draws no test goal's outcome.
            let e = Event::Evaluation(Evaluation { step, mean, median, reached: Vec::new(), errors: Vec::new() });
            entries.push((step, 2, serde_json::to_string(&e)?));
        }
    }
    // Demonstrations: the marker where each took the hand, and for the arm
    // bodies the posture given, ghosted (its joints from the command).
    let demonstrations = dir.join("demonstrations.csv");
    if demonstrations.is_file() {
        let arm = config.filter(|c| matches!(c.body, BodyKind::Arm | BodyKind::EpisodicArm)).map(|c| PlanarArm::new(&c.arm));
        let mut reader = csv_reader(&demonstrations)?;
        let header: Vec<String> = reader.headers()?.iter().map(str::to_owned).collect();
        let cols = |what: &str| header.iter().enumerate().filter(|(_, h)| h.starts_with(what)).map(|(i, _)| i).collect::<Vec<_>>();
        let (command, reached) = (cols("command_"), cols("reached_"));
        for row in reader.records() {
            let row = row?;
            let nums = |at: &[usize]| at.iter().map(|&i| row[i].parse::<f64>()).collect::<Result<Vec<_>, _>>();
            let (command, reached) = (nums(&command)?, nums(&reached)?);
            let e = Event::Demonstration {
                step: row[0].parse()?,
                steps: 0,
                by: serde_json::from_value::<Demonstrator>(serde_json::Value::String(row[1].to_owned()))?,
                posture: arm.as_ref().filter(|a| a.dofs() == command.len()).map(|a| a.joints(&command)).unwrap_or_default(),
                command,
                reached,
                mimicry: Vec::new(),
            };
            entries.push((e.step(), 2, serde_json::to_string(&e)?));
        }
    }
    // The playground's behaviour curves, and its stages once the run is finished.
    let primitives = dir.join("primitives.csv");
    if primitives.is_file() {
        let mut reader = csv_reader(&primitives)?;
        for row in reader.deserialize::<Vec<f64>>() {
            let v = row?;
            if v.len() < 12 {
                continue;
            }
            let e = Event::Behaviour(Frequencies {
                step: v[0] as u64,
                primitives: [v[1], v[2], v[3], v[4]],
                looking: [v[5], v[6], v[7], v[8]],
                patterns: [v[9], v[10], v[11]],
            });
            entries.push((e.step(), 2, serde_json::to_string(&e)?));
        }
        if let Some(Summary { playground: Some(p), .. }) = RunFolder::new(dir).read_summary()? {
            for s in p.stages {
                let e = Event::DevelopmentalStage(s);
                entries.push((e.step(), 2, serde_json::to_string(&e)?));
            }
        }
    }
    for x in log {
        let mut v = serde_json::to_value(x)?;
        v["type"] = "intervention".into();
        entries.push((x.step, 3, v.to_string()));
    }
    entries.sort_by_key(|(step, order, _)| (*step, *order));
    for (_, _, json) in entries {
        live.push_json(json);
    }
    live.set_leaves(serde_json::to_string(&leaves)?);
    Ok(())
}
