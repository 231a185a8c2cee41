//! The goal space as a union of growing spheres (eq. 8): goals are drawn only
//! within R = R_0 + (ψ − ψ_s)·G_const of some seed s, where ψ_s is the clock's
//! value when the seed was planted. The first seed is the rest position's hand
//! (ψ_s = 0, so R = R_0 + ψ·G_const: eq. 8 with an intercept); a social goal
//! plants another, which starts small and grows with the clock from then on —
//! a new island of exploration (§4: "start a new local and growing region of
//! exploration around this object").
//!
//! The intercept R_0 exists for the same reason as the ranges' r_0: with
//! R = 0 every goal is the rest hand itself, every attempt succeeds, CP stays
//! 0 and ψ never moves.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::goal_selection::GoalDomain;
use crate::space::{Bounds, distance2, uniform};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GoalSpaceParams {
    pub enabled: bool,
    /// G_const: growth of the radius per unit of ψ. Default 10: at ψ_max = 10
    /// the first sphere (radius 110 around the rest hand (50, 0)) holds the
    /// whole reachable half disc, whose farthest point from the rest hand,
    /// (0, ±50), is 71 away.
    pub g_const: f64,
    /// R_0: a seed's radius when planted. Default 10, twice ε_Dmax, so that
    /// some goals need a move the learner can still perceive as failed.
    pub initial_radius: f64,
}

impl Default for GoalSpaceParams {
    fn default() -> Self {
        Self { enabled: true, g_const: 10.0, initial_radius: 10.0 }
    }
}

/// A centre of exploration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Seed {
    pub point: Vec<f64>,
    /// ψ when the seed was planted.
    pub born: f64,
}

/// The explorable part of S': spheres around the seeds, at the current ψ.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GoalSpheres {
    params: GoalSpaceParams,
    seeds: Vec<Seed>,
    psi: f64,
}

/// Rejection draws before falling back to the point of the box nearest a
/// sphere's centre (reached only when a box barely touches a sphere).
const MAX_TRIES: u32 = 10_000;

impl GoalSpheres {
    /// The spheres with their first seed.
    pub fn new(params: GoalSpaceParams, first_seed: Vec<f64>) -> Self {
        Self { params, seeds: vec![Seed { point: first_seed, born: 0.0 }], psi: 0.0 }
    }

    pub fn seeds(&self) -> &[Seed] {
        &self.seeds
    }

    /// Follows the clock.
    pub fn set_psi(&mut self, psi: f64) {
        self.psi = psi;
    }

    /// Plants a seed at the current ψ.
    pub fn add_seed(&mut self, point: Vec<f64>) {
        self.seeds.push(Seed { point, born: self.psi });
    }

    /// The radius of seed `s`'s sphere now.
    pub fn radius_of(&self, s: &Seed) -> f64 {
        self.params.initial_radius + (self.psi - s.born).max(0.0) * self.params.g_const
    }

    /// R_goal of eq. 8: the first seed's radius.
    pub fn radius(&self) -> f64 {
        self.radius_of(&self.seeds[0])
    }

    pub fn contains(&self, x: &[f64]) -> bool {
        self.covering(x) > 0
    }

    /// How many spheres hold `x`.
    fn covering(&self, x: &[f64]) -> usize {
        self.seeds.iter().filter(|s| distance2(&s.point, x) <= self.radius_of(s).powi(2)).count()
    }

    /// Whether seed `s`'s sphere meets box `b`: the box point nearest the centre is inside.
    fn sphere_meets(&self, s: &Seed, b: &Bounds) -> bool {
        let d2: f64 = s.point.iter().enumerate().map(|(d, c)| (c - c.clamp(b.lo(d), b.hi(d))).powi(2)).sum();
        d2 <= self.radius_of(s).powi(2)
    }

    /// Volume of `b` ∩ the bounding box of seed `s`'s sphere (0 if they miss).
    fn proposal_volume(&self, s: &Seed, b: &Bounds) -> f64 {
        if !self.sphere_meets(s, b) {
            return 0.0;
        }
        let r = self.radius_of(s);
        s.point.iter().enumerate().map(|(d, c)| ((c + r).min(b.hi(d)) - (c - r).max(b.lo(d))).max(0.0)).product()
    }
}

impl GoalDomain for GoalSpheres {
    fn meets(&self, b: &Bounds) -> bool {
        self.seeds.iter().any(|s| self.sphere_meets(s, b))
    }

    /// Uniform in b ∩ (∪ spheres): pick a sphere with probability ∝ the volume
    /// of b ∩ its bounding box, draw uniformly there, keep the point if the
    /// sphere holds it, and then only with probability 1 / (spheres holding
    /// it), so that overlaps are not counted twice. No allocation.
    fn sample_in(&self, b: &Bounds, rng: &mut Rng, out: &mut Vec<f64>) {
        let total: f64 = self.seeds.iter().map(|s| self.proposal_volume(s, b)).sum();
        let first = self.seeds.iter().find(|s| self.sphere_meets(s, b)).unwrap_or(&self.seeds[0]);
        if total > 0.0 {
            for _ in 0..MAX_TRIES {
                let mut u = rng.random::<f64>() * total;
                let mut chosen = first;
                for s in &self.seeds {
                    let v = self.proposal_volume(s, b);
                    if v > 0.0 {
                        chosen = s;
                        if u < v {
                            break;
                        }
                        u -= v;
                    }
                }
                let r = self.radius_of(chosen);
                out.clear();
                for (d, c) in chosen.point.iter().enumerate() {
                    out.push(uniform(rng, (c - r).max(b.lo(d)), (c + r).min(b.hi(d))));
                }
                if distance2(out, &chosen.point) > r * r {
                    continue;
                }
                let m = self.covering(out);
                if m == 1 || rng.random::<f64>() * (m as f64) < 1.0 {
                    return;
                }
            }
        }
        // Degenerate (zero-volume) intersection: the box point nearest the centre.
        out.clear();
        out.extend(first.point.iter().enumerate().map(|(d, c)| c.clamp(b.lo(d), b.hi(d))));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn space() -> Bounds {
        Bounds::new(vec![[0.0, 150.0], [-150.0, 150.0]])
    }

    #[test]
    fn eq8_radius_at_zero_half_and_max() {
        let p = GoalSpaceParams { enabled: true, g_const: 10.0, initial_radius: 0.0 };
        let mut g = GoalSpheres::new(p, vec![50.0, 0.0]);
        let mut at = |psi| {
            g.set_psi(psi);
            g.radius()
        };
        assert_eq!([at(0.0), at(5.0), at(10.0)], [0.0, 50.0, 100.0]);
        let mut h = GoalSpheres::new(GoalSpaceParams::default(), vec![50.0, 0.0]);
        h.set_psi(5.0);
        assert_eq!(h.radius(), 60.0);
    }

    #[test]
    fn a_goal_outside_every_sphere_is_never_drawn() {
        let mut g = GoalSpheres::new(GoalSpaceParams::default(), vec![50.0, 0.0]);
        g.set_psi(1.0); // R = 20
        let mut rng = Rng::seed_from_u64(1);
        let mut x = Vec::new();
        let (mut left, mut n) = (0, 20_000);
        for _ in 0..n {
            g.sample_in(&space(), &mut rng, &mut x);
            assert!(space().contains(&x));
            assert!(distance2(&x, &[50.0, 0.0]) <= 400.0 + 1e-9, "{x:?} outside the sphere");
            left += usize::from(x[0] < 50.0);
        }
        // Uniform in the disc: half of it on each side of x = 50 (4σ ≈ 0.014).
        assert!((left as f64 / n as f64 - 0.5).abs() < 0.014);
        // A leaf far from the sphere is not met; one that clips it is, and its
        // goals fall in the overlap.
        assert!(!g.meets(&Bounds::new(vec![[100.0, 150.0], [-150.0, 150.0]])));
        let clip = Bounds::new(vec![[65.0, 150.0], [-150.0, 150.0]]);
        assert!(g.meets(&clip));
        n = 2000;
        for _ in 0..n {
            g.sample_in(&clip, &mut rng, &mut x);
            assert!(clip.contains(&x) && g.contains(&x), "{x:?}");
        }
    }

    #[test]
    fn adding_a_seed_makes_goals_appear_around_it() {
        let mut g = GoalSpheres::new(GoalSpaceParams::default(), vec![50.0, 0.0]);
        g.set_psi(2.0); // first sphere R = 30
        let mut rng = Rng::seed_from_u64(2);
        let mut x = Vec::new();
        let near_new = |x: &[f64]| distance2(x, &[120.0, 100.0]) <= 100.0;
        for _ in 0..5000 {
            g.sample_in(&space(), &mut rng, &mut x);
            assert!(!near_new(&x));
        }
        g.add_seed(vec![120.0, 100.0]);
        assert_eq!(g.radius_of(&g.seeds()[1]), 10.0, "a new seed starts at R_0");
        let mut near = 0;
        for _ in 0..5000 {
            g.sample_in(&space(), &mut rng, &mut x);
            assert!(g.contains(&x));
            near += usize::from(near_new(&x));
        }
        // Areas: π·30² and π·10² (disjoint): 10 % of the goals by the new seed.
        let share = near as f64 / 5000.0;
        assert!((share - 0.1).abs() < 0.02, "{share}");
        // It grows from its own birth: ψ 2 → 3 adds G_const to both radii.
        g.set_psi(3.0);
        assert_eq!((g.radius(), g.radius_of(&g.seeds()[1])), (40.0, 20.0));
    }

    #[test]
    fn overlapping_spheres_are_uniform_over_the_union() {
        // Two spheres of radius 10 with centres 10 apart.
        let p = GoalSpaceParams { enabled: true, g_const: 1.0, initial_radius: 10.0 };
        let mut g = GoalSpheres::new(p, vec![50.0, 0.0]);
        g.add_seed(vec![60.0, 0.0]);
        let mut rng = Rng::seed_from_u64(3);
        let mut x = Vec::new();
        let n = 40_000;
        let mut both = 0;
        for _ in 0..n {
            g.sample_in(&space(), &mut rng, &mut x);
            both += usize::from(g.covering(&x) == 2);
        }
        // Lens area 2r²·acos(d/2r) − (d/2)·√(4r² − d²) with r = 10, d = 10;
        // union area 2πr² − lens.
        let (r, d) = (10.0f64, 10.0f64);
        let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - d / 2.0 * (4.0 * r * r - d * d).sqrt();
        let expect = lens / (2.0 * std::f64::consts::PI * r * r - lens);
        let got = both as f64 / n as f64;
        assert!((got - expect).abs() < 0.01, "{got} vs {expect}");
    }

    #[test]
    fn a_zero_radius_sphere_gives_its_centre() {
        let p = GoalSpaceParams { enabled: true, g_const: 10.0, initial_radius: 0.0 };
        let g = GoalSpheres::new(p, vec![50.0, 0.0]);
        let mut x = Vec::new();
        g.sample_in(&space(), &mut Rng::seed_from_u64(1), &mut x);
        assert_eq!(x, vec![50.0, 0.0]);
    }
}
