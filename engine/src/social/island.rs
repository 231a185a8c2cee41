//! Islands of exploration (§4): "a simple social signal … could be used to
//! start a new local and growing region of exploration around this object".
//!
//! Under McSAGG-RIAC a social goal plants a seed, a sphere of goals that
//! grows with the maturational clock. The other goal-babbling strategies have
//! no clock and no spheres, so an island there is a ball of the goal space
//! around a social goal that takes part in their goal choice:
//!
//! - **SAGG-RIAC**: the island competes with the region tree's leaves in the
//!   interest mode (eq. 3), as one more region, with a **raised interest
//!   that decays**. Its weight in eq. 3 is what its own progress earns (eq.
//!   2 over the competences of the attempts inside it, with the tree's ζ,
//!   above the leaves' least interest, as for a leaf) plus a bonus sized at
//!   every choice so that the bonus alone gives it `share` of the
//!   interest-driven goals, the share halved every `half_life` goals. The
//!   bonus gets the learner started where the person pointed; once it has
//!   faded the island keeps drawing goals only while the learner progresses
//!   there, as any region does. The bonus is sized against the leaves'
//!   interests of the moment rather than fixed when the island opens,
//!   because interests have no fixed scale: early in a run, or where
//!   nothing progresses, every leaf has the same interest, and a bonus fixed
//!   then would be nothing later. A region of the tree itself was not
//!   raised instead: the leaf around a point far from what the learner
//!   reaches is typically a large box of failures, and raising it would
//!   spread the goals over the whole box, not around the point.
//! - **SAGG-Random**, which has no interest: `share` of its goals are drawn
//!   in the island at first, the share halved every `half_life` goals.
//!
//! An island grows: each goal drawn in it widens it by `growth`, up to
//! `max_radius`. Lengths are fractions of the goal space's narrowest side
//! (150 for the arm's S′ = [0, 150] × [−150, 150]), so that one setting suits
//! every body. A person can remove an island; its goals stop at once.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::config::ConfigError;
use crate::region_tree::interest;
use crate::space::{self, Bounds};

/// `[social.island]`: how an island opened by a social goal behaves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IslandParams {
    /// Radius when opened, as a fraction of the goal space's narrowest side.
    pub radius: f64,
    /// Radius gained per goal drawn in the island (same unit).
    pub growth: f64,
    /// The largest radius (same unit).
    pub max_radius: f64,
    /// The island's share of the goals when it opens: of the interest
    /// mode's under SAGG-RIAC, of all goals under SAGG-Random. In [0, 1).
    pub share: f64,
    /// Goals (of the whole run, the island's and the others) after which
    /// the raised interest, or share, is halved.
    pub half_life: u64,
}

impl Default for IslandParams {
    /// A ball of 15 units on the arm, to 45 after 200 goals in it; a third of
    /// the interest-driven goals at first, half of that after 200 goals
    /// (about a fifteenth of a 200 000-step run of the 15-DOF arm). Not tuned.
    fn default() -> Self {
        Self { radius: 0.1, growth: 0.001, max_radius: 0.3, share: 0.33, half_life: 200 }
    }
}

impl IslandParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let fraction = |field: &'static str, v: f64| {
            if (0.0..=10.0).contains(&v) {
                Ok(())
            } else {
                Err(ConfigError::new(field, format!("{v} must be a fraction of the goal space's narrowest side, in [0, 10]")))
            }
        };
        fraction("radius", self.radius)?;
        fraction("growth", self.growth)?;
        fraction("max_radius", self.max_radius)?;
        if self.radius <= 0.0 {
            return Err(ConfigError::new("radius", "must be above 0"));
        }
        if self.max_radius < self.radius {
            return Err(ConfigError::new("max_radius", format!("{} must be at least radius ({})", self.max_radius, self.radius)));
        }
        if !(0.0..1.0).contains(&self.share) {
            return Err(ConfigError::new("share", format!("{} must be in [0, 1)", self.share)));
        }
        if self.half_life == 0 {
            return Err(ConfigError::new("half_life", "must be at least 1 goal"));
        }
        Ok(())
    }
}

/// One open island, as its strategy keeps it (and a snapshot saves it);
/// viewers see [`IslandView`]s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Island {
    pub id: u32,
    pub center: Vec<f64>,
    /// In goal-space units, as it is now.
    pub radius: f64,
    /// The step it opened at.
    pub opened_at: u64,
    /// Goals drawn in it so far.
    pub goals: u64,
    /// The share of the goals its raised interest (SAGG-RIAC) or its turn
    /// (SAGG-Random) gives it when it opens.
    pub share: f64,
    /// The run's goal count when it opened: its age is counted from there.
    opened_goal: u64,
    /// The competences of the latest attempts at goals inside it.
    values: Vec<f64>,
}

/// An island as a viewer sees it now.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IslandView {
    pub id: u32,
    pub center: Vec<f64>,
    pub radius: f64,
    pub opened_at: u64,
    pub goals: u64,
    /// Its share now, after its decay.
    pub share: f64,
    /// Its own progress, eq. 2 over the attempts inside it (the tree's ζ).
    pub progress: f64,
}

/// Competences an island keeps for eq. 2: its window is the tree's ζ, and a
/// larger ζ sees the last KEEP (eq. 2 takes what there is).
const KEEP: usize = 1024;

/// A strategy's islands and the goal count their ages are measured in.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Islands {
    params: IslandParams,
    /// The goal space's narrowest side: the unit of the params' lengths.
    unit: f64,
    list: Vec<Island>,
    next: u32,
    /// Goals the strategy chose or was given so far.
    goals: u64,
}

impl Islands {
    pub fn new(params: IslandParams, space: &Bounds) -> Self {
        let unit = space.intervals().iter().map(|[lo, hi]| hi - lo).fold(f64::INFINITY, f64::min);
        Self { params, unit, list: Vec::new(), next: 0, goals: 0 }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The open islands, oldest first.
    pub fn list(&self) -> &[Island] {
        &self.list
    }

    pub fn get(&self, id: u32) -> Option<&Island> {
        self.list.iter().find(|i| i.id == id)
    }

    /// Counts one more goal of the run (each ages every island).
    pub fn count_goal(&mut self) {
        self.goals += 1;
    }

    /// Opens an island around `center`; returns it.
    pub fn open(&mut self, center: &[f64], step: u64) -> &Island {
        let id = self.next;
        self.next += 1;
        let radius = self.params.radius * self.unit;
        let share = self.params.share;
        self.list.push(Island { id, center: center.to_vec(), radius, opened_at: step, goals: 0, share, opened_goal: self.goals, values: Vec::new() });
        self.list.last().expect("just pushed")
    }

    /// Closes island `id`; false if there is none.
    pub fn remove(&mut self, id: u32) -> bool {
        let before = self.list.len();
        self.list.retain(|i| i.id != id);
        self.list.len() < before
    }

    /// 2^(−age / half_life), the age in goals since the island opened.
    pub fn decay(&self, island: &Island) -> f64 {
        let age = self.goals.saturating_sub(island.opened_goal) as f64;
        (-age / self.params.half_life as f64).exp2()
    }

    /// The island's share now: its opening share halved every half life.
    pub fn share_now(&self, island: &Island) -> f64 {
        island.share * self.decay(island)
    }

    /// Each island's interest for eq. 3 beside leaves of interests `leaves`
    /// (see the module documentation): with m their least interest and Σ
    /// their spread above it, max(progress, m) + s/(1 − s)·Σ, which alone
    /// gives one island the share s of the draw, (s/(1 − s))Σ / (Σ/(1 − s)).
    pub fn interests(&self, zeta: usize, leaves: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let m = leaves.iter().copied().fold(f64::INFINITY, f64::min);
        let m = if m.is_finite() { m } else { 0.0 };
        let spread: f64 = leaves.iter().map(|i| i - m).sum();
        out.extend(self.list.iter().map(|i| {
            let s = self.share_now(i);
            interest(&i.values, zeta).max(m) + s / (1.0 - s) * spread
        }));
    }

    /// Under SAGG-Random: the island whose turn it is, if `u` (uniform in
    /// [0, 1)) falls within the islands' decayed shares (scaled down to 1
    /// in all when they add up to more).
    pub fn pick_by_share(&self, u: f64) -> Option<usize> {
        let shares: Vec<f64> = self.list.iter().map(|i| self.share_now(i)).collect();
        let total: f64 = shares.iter().sum();
        let scale = if total > 1.0 { 1.0 / total } else { 1.0 };
        let mut acc = 0.0;
        for (k, s) in shares.iter().enumerate() {
            acc += s * scale;
            if u < acc {
                return Some(k);
            }
        }
        None
    }

    /// Draws a goal uniform in island `k` (the k-th open one) ∩ `space` into
    /// `out`, and grows the island.
    pub fn sample(&mut self, k: usize, space: &Bounds, rng: &mut Rng, out: &mut Vec<f64>) {
        let island = &self.list[k];
        // Uniform in the ball by rejection from its bounding cube, kept
        // inside S′; the centre is in S′, so at least 2^−dims of the ball is.
        let mut found = false;
        for _ in 0..1000 {
            out.clear();
            out.extend(island.center.iter().map(|c| c + island.radius * (2.0 * rng.random::<f64>() - 1.0)));
            if space::distance(out, &island.center) <= island.radius && space.contains(out) {
                found = true;
                break;
            }
        }
        if !found {
            out.clear();
            out.extend_from_slice(&island.center);
        }
        let (grown, most) = (self.params.growth * self.unit, self.params.max_radius * self.unit);
        let island = &mut self.list[k];
        island.goals += 1;
        island.radius = (island.radius + grown).min(most);
    }

    /// Files an attempt's competence in every island that holds its goal.
    pub fn observe(&mut self, goal: &[f64], competence: f64) {
        for i in &mut self.list {
            if space::distance(goal, &i.center) <= i.radius {
                if i.values.len() == KEEP {
                    i.values.remove(0);
                }
                i.values.push(competence);
            }
        }
    }

    /// Every open island as a viewer sees it, progress over `zeta`.
    pub fn views(&self, zeta: usize) -> Vec<IslandView> {
        let view = |i: &Island| IslandView {
            id: i.id,
            center: i.center.clone(),
            radius: i.radius,
            opened_at: i.opened_at,
            goals: i.goals,
            share: self.share_now(i),
            progress: self.progress(i, zeta),
        };
        self.list.iter().map(view).collect()
    }

    /// The island's own progress (eq. 2), without its bonus.
    pub fn progress(&self, island: &Island, zeta: usize) -> f64 {
        interest(&island.values, zeta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn arm_space() -> Bounds {
        Bounds::new(vec![[0.0, 150.0], [-150.0, 150.0]])
    }

    /// Eq. 3 by hand: leaves of interests 0.1, 0.3, 0.6 spread 0.7 above
    /// their minimum; a share of 1/3 asks a bonus of 0.35 on top of 0.1, and
    /// eq. 3 then gives the island 0.35 / 1.05 = 1/3. Its own progress adds
    /// to that once it is above the least interest.
    #[test]
    fn the_bonus_gives_the_island_its_share_of_eq3() {
        let mut islands = Islands::new(IslandParams { share: 1.0 / 3.0, half_life: 10, ..Default::default() }, &arm_space());
        islands.open(&[50.0, 0.0], 0);
        let leaves = [0.1, 0.3, 0.6];
        let mut out = Vec::new();
        islands.interests(20, &leaves, &mut out);
        assert!((out[0] - 0.45).abs() < 1e-12, "{out:?}");
        let mut p = Vec::new();
        crate::goal_selection::region_probabilities(&[0.1, 0.3, 0.6, out[0]], &mut p);
        assert!((p[3] - 1.0 / 3.0).abs() < 1e-12, "{p:?}");
        // Ten goals on, the share is 1/6: a bonus of 0.7/5.
        for _ in 0..10 {
            islands.count_goal();
        }
        islands.interests(20, &leaves, &mut out);
        assert!((out[0] - (0.1 + 0.14)).abs() < 1e-12, "{out:?}");
        // Competence rising inside: progress 0.5 (ζ = 2: −1 then 0).
        islands.observe(&[50.0, 1.0], -1.0);
        islands.observe(&[50.0, 1.0], 0.0);
        islands.interests(2, &leaves, &mut out);
        assert!((out[0] - (0.5 + 0.14)).abs() < 1e-12, "{out:?}");
        // Every leaf alike: no bonus, the island is one more region.
        islands.interests(2, &[0.2, 0.2], &mut out);
        assert!((out[0] - 0.5).abs() < 1e-12, "{out:?}");
    }

    #[test]
    fn the_bonus_halves_every_half_life_and_goals_stay_in_the_ball_and_space() {
        let mut islands = Islands::new(IslandParams { half_life: 10, ..Default::default() }, &arm_space());
        let id = islands.open(&[140.0, 0.0], 7).id;
        assert_eq!(islands.list()[0].radius, 15.0);
        for _ in 0..20 {
            islands.count_goal();
        }
        assert!((islands.decay(&islands.list()[0]) - 0.25).abs() < 1e-12);
        let mut rng = Rng::seed_from_u64(1);
        let mut goal = Vec::new();
        let space = arm_space();
        for _ in 0..100 {
            let r = islands.list()[0].radius;
            islands.sample(0, &space, &mut rng, &mut goal);
            assert!(space.contains(&goal) && space::distance(&goal, &[140.0, 0.0]) <= r, "{goal:?}");
        }
        // 15 + 100 × 0.15, below the cap of 45.
        assert!((islands.list()[0].radius - 30.0).abs() < 1e-9);
        assert_eq!(islands.list()[0].goals, 100);
        assert!(islands.remove(id) && !islands.remove(id) && islands.is_empty());
    }

    #[test]
    fn shares_pick_an_island_or_none() {
        let mut islands = Islands::new(IslandParams { share: 0.25, ..Default::default() }, &arm_space());
        islands.open(&[10.0, 0.0], 0);
        islands.open(&[20.0, 0.0], 0);
        assert_eq!(islands.pick_by_share(0.1), Some(0));
        assert_eq!(islands.pick_by_share(0.4), Some(1));
        assert_eq!(islands.pick_by_share(0.6), None);
    }

    #[test]
    fn attempts_inside_feed_the_island_s_progress() {
        let mut islands = Islands::new(IslandParams::default(), &arm_space());
        islands.open(&[50.0, 0.0], 0);
        // Competence rising from −1 to 0 over 20 attempts inside, and
        // attempts outside that must not count.
        for k in 0..20 {
            islands.observe(&[52.0, 1.0], -1.0 + k as f64 / 19.0);
            islands.observe(&[100.0, 100.0], -1.0);
        }
        let i = &islands.list()[0];
        assert_eq!(i.values.len(), 20);
        // Eq. 2: the newer ten sum 100/19 more than the older ten, over ζ = 20.
        assert!((islands.progress(i, 20) - 100.0 / 19.0 / 20.0).abs() < 1e-12, "{}", islands.progress(i, 20));
    }
}
