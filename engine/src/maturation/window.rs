//! The control-space window of McSAGG-RIAC In&Out (§3.1.5): synergy value i
//! may only be taken within [μ_i − s_i·σ(ψ), μ_i + s_i·σ(ψ)], σ growing with
//! the clock. For the quadruped s_i = 4π for the 12 phases and 1 for the 12
//! amplitudes, as in the chapter; μ is a seed per dimension, taken (as the
//! chapter does, in place of an evolutionary process) from the histogram of
//! the synergies an Out run used — see [`seed_from_histogram`].

use serde::{Deserialize, Serialize};

use crate::space::Bounds;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindowParams {
    pub enabled: bool,
    /// μ: the window's centre, one value per command dimension.
    pub mu: Vec<f64>,
    /// s_i: the half-width per unit of σ of each dimension.
    pub scale: Vec<f64>,
    /// σ at ψ = 0. Default 0.05: amplitudes within ±0.05 of their seed,
    /// phases within ±0.2π.
    pub sigma_min: f64,
    /// σ at ψ_max. Default 1: the whole of S (±4π covers [−2π, 2π] from any μ in it).
    pub sigma_max: f64,
}

impl Default for WindowParams {
    fn default() -> Self {
        Self { enabled: false, mu: Vec::new(), scale: Vec::new(), sigma_min: 0.05, sigma_max: 1.0 }
    }
}

impl WindowParams {
    /// σ(ψ), linear from `sigma_min` at ψ = 0 to `sigma_max` at ψ_max.
    pub fn sigma(&self, psi: f64, psi_max: f64) -> f64 {
        self.sigma_min + (self.sigma_max - self.sigma_min) * (psi / psi_max).clamp(0.0, 1.0)
    }

    /// The window at ψ (not yet intersected with S).
    pub fn window(&self, psi: f64, psi_max: f64) -> Bounds {
        let s = self.sigma(psi, psi_max);
        Bounds::new(self.mu.iter().zip(&self.scale).map(|(m, k)| [m - k * s, m + k * s]).collect())
    }
}

/// μ from the commands of a run: for each dimension, the centre of the
/// fullest of `bins` equal bins over `space` (ties: the lowest bin).
pub fn seed_from_histogram<'a>(commands: impl IntoIterator<Item = &'a [f64]>, space: &Bounds, bins: usize) -> Vec<f64> {
    let n = space.dims();
    let mut counts = vec![vec![0u64; bins]; n];
    for c in commands {
        for d in 0..n {
            let f = (c[d] - space.lo(d)) / space.width(d);
            counts[d][((f * bins as f64) as usize).min(bins - 1)] += 1;
        }
    }
    counts
        .iter()
        .enumerate()
        .map(|(d, row)| {
            let best = row.iter().enumerate().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0))).map_or(0, |(i, _)| i);
            space.lo(d) + space.width(d) * (best as f64 + 0.5) / bins as f64
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn quadruped_window() -> WindowParams {
        let mut scale = vec![4.0 * PI; 12];
        scale.extend([1.0; 12]);
        WindowParams { enabled: true, mu: vec![0.5; 24], scale, ..WindowParams::default() }
    }

    #[test]
    fn sigma_at_zero_half_and_max() {
        let w = quadruped_window();
        assert_eq!(w.sigma(0.0, 10.0), 0.05);
        assert!((w.sigma(5.0, 10.0) - 0.525).abs() < 1e-12);
        assert_eq!(w.sigma(10.0, 10.0), 1.0);
        assert_eq!(w.sigma(12.0, 10.0), 1.0, "ψ never passes ψ_max, and σ neither");
        // At ψ = 0 a phase window is μ ± 4π·0.05 = 0.5 ± 0.2π, an amplitude μ ± 0.05.
        let b = w.window(0.0, 10.0);
        assert!((b.lo(0) - (0.5 - 0.2 * PI)).abs() < 1e-12 && (b.hi(0) - (0.5 + 0.2 * PI)).abs() < 1e-12);
        assert!((b.lo(12) - 0.45).abs() < 1e-12 && (b.hi(12) - 0.55).abs() < 1e-12);
        // At ψ_max the window holds all of S.
        let b = w.window(10.0, 10.0);
        assert!(b.lo(0) <= -2.0 * PI && b.hi(0) >= 2.0 * PI && b.lo(12) <= 0.0 && b.hi(12) >= 1.0);
    }

    #[test]
    fn the_seed_is_the_fullest_bin() {
        let space = Bounds::new(vec![[0.0, 1.0], [-2.0, 2.0]]);
        let commands = [[0.05, 1.9], [0.12, 1.7], [0.11, -1.0], [0.9, 1.6]];
        let mu = seed_from_histogram(commands.iter().map(|c| &c[..]), &space, 10);
        // Dimension 0: bin [0.1, 0.2) holds two; dimension 1: bin [1.6, 2.0] holds three.
        assert!((mu[0] - 0.15).abs() < 1e-12 && (mu[1] - 1.8).abs() < 1e-12, "{mu:?}");
    }
}
