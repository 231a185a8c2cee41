//! The figures of a run with a maturational clock, drawn from its run folder:
//! `fig10a-constraints` (each constraint over ψ, the chapter's Fig. 10a) and
//! `fig10b-clock` (ψ over time with its stages, Fig. 10b).

use std::path::Path;

use anyhow::{Context, Result};
use babble_engine::maturation::StageKind;

use super::plots::{self, StageSpan};
use crate::run_folder::MaturationSummary;

/// Draws both figures into `dir` from `dir/maturation.csv` and `m`.
pub fn figures(dir: &Path, m: &MaturationSummary, title: &str) -> Result<()> {
    let mut reader = csv::Reader::from_path(dir.join("maturation.csv")).context("reading maturation.csv")?;
    let header: Vec<String> = reader.headers()?.iter().map(str::to_owned).collect();
    let cell = |s: &str| if s.is_empty() { None } else { s.parse::<f64>().ok() };
    // (step, ψ) and, per constraint column, (ψ, value) where ψ changed.
    let mut psi_t: Vec<(f64, f64)> = Vec::new();
    let mut over_psi: Vec<Vec<(f64, f64)>> = vec![Vec::new(); header.len()];
    for row in reader.records() {
        let row = row?;
        let (Some(step), Some(psi)) = (cell(&row[0]), cell(&row[1])) else { continue };
        let changed = psi_t.last().is_none_or(|p| p.1 != psi);
        psi_t.push((step, psi));
        if changed {
            for (col, series) in over_psi.iter_mut().enumerate().skip(2) {
                if let Some(v) = cell(&row[col]) {
                    series.push((psi, v));
                }
            }
        }
    }
    if psi_t.is_empty() {
        return Ok(());
    }
    let label = |col: &str| match col {
        "period" => "f⁻¹ (time steps)".to_owned(),
        "tolerance" => "ε_D".to_owned(),
        "radius" => "R_goal / 10".to_owned(),
        "sigma" => "σ (control window)".to_owned(),
        r => r.strip_prefix("r_").and_then(|i| i.parse::<usize>().ok()).map_or(r.to_owned(), |i| format!("r_{} (rad)", i + 1)),
    };
    let series: Vec<(String, Vec<(f64, f64)>)> = header
        .iter()
        .zip(over_psi)
        .skip(2)
        .filter(|(_, s)| !s.is_empty())
        .map(|(h, s)| {
            // The goal radius is ~10× the others; scaled to share the axis.
            let s = if h == "radius" { s.into_iter().map(|(p, v)| (p, v / 10.0)).collect() } else { s };
            (label(h), s)
        })
        .collect();
    if !series.is_empty() {
        plots::line_plot(&dir.join("fig10a-constraints"), &format!("{title}: constraints over ψ"), "ψ", "constraint value", &series)?;
    }
    let stages: Vec<StageSpan> =
        m.stages.iter().map(|s| StageSpan { from: s.from as f64, to: s.to as f64, evolution: s.kind == StageKind::Evolution }).collect();
    plots::maturation_clock(&dir.join("fig10b-clock"), &format!("{title}: maturational clock ψ(t)"), &psi_t, m.psi_max, &stages)
}
