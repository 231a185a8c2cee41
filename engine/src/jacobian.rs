//! The local linear model of the arm's kinematics (§2.3): J(θ) estimated by
//! least squares from the stored micro-actions nearest to θ, and its
//! Moore–Penrose pseudo-inverse, which turns a wanted hand displacement into a
//! joint command.

use nalgebra::DMatrix;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::memory::{Approximation, Memory, Neighbour};

/// Singular values of J below this fraction of the largest are treated as zero
/// in J⁺: directions the local data barely excites (the radial direction of the
/// straight arm at rest, say) would otherwise ask for huge joint moves.
const RCOND: f64 = 1e-2;

/// How a Jacobian is fitted: from which neighbours, and how regularised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// k, the samples the fit uses (nearest in θ).
    pub neighbours: usize,
    /// The neighbour search (exact or approximate, capped or not).
    pub search: Approximation,
    /// Whether the previous estimate's neighbours bound the search, when
    /// it is one of k (not of [`LocalJacobian::reusing`]'s candidates).
    pub bounded: bool,
    /// λ of the ridge, relative to the mean diagonal of the normal
    /// equations (see [`LocalJacobian::estimate`]).
    pub ridge: f64,
}

/// Scratch space and result of one Jacobian estimate.
#[derive(Debug)]
pub struct LocalJacobian {
    /// The k neighbours of the last estimate, nearest first.
    neighbours: Vec<Neighbour>,
    /// The previous estimate's neighbours: θ moves little between two
    /// estimates, so they bound the next search (same answer, faster), when
    /// it is one of k (see [`Self::reusing`]).
    previous: Vec<Neighbour>,
    /// k × n: the neighbours' Δθ, one per row.
    a: DMatrix<f64>,
    /// k × m: their Δx.
    b: DMatrix<f64>,
    /// m × n estimate.
    j: DMatrix<f64>,
    /// n × m pseudo-inverse of `j`.
    j_pinv: DMatrix<f64>,
    /// Estimates use the samples of ids below this only (see [`Self::among_first`]).
    among: usize,
    /// How many neighbours a search gathers as candidates for the estimates
    /// after it (0: none; see [`Self::reusing`]), and those of the last search.
    candidates: usize,
    cache: Option<Candidates>,
    /// ε of the reused candidates (see [`Self::approximate`]); 0: exact.
    epsilon: f64,
    /// Whether the last fit succeeded: the answer again for the same neighbours.
    fitted: bool,
    /// The ridge of the last fit, if any since this estimator was made or
    /// restored (a restored one fits its first neighbours again, to the
    /// same bits).
    ridge: Option<f64>,
}

/// The `c` nearest samples to `key` of the memory's first `since`, and
/// `reach`, the distance to the farthest of them: no other of those samples
/// is nearer to `key`, so none is nearer than `reach − ‖θ − key‖` to a
/// posture θ. The samples stored since (ids from `since` on, in a memory
/// that only appends) are candidates too. Where the k nearest candidates to
/// θ lie within that distance, they are θ's k nearest samples, found
/// without a search.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Candidates {
    key: Vec<f64>,
    ids: Vec<usize>,
    reach: f64,
    since: usize,
    /// [`Memory::stored`] at the search: a memory that lets samples go
    /// holds other samples under the candidates' ids once it stored more.
    stored: u64,
}

impl LocalJacobian {
    pub fn new(joints: usize, outcome_dims: usize) -> Self {
        Self {
            neighbours: Vec::new(),
            previous: Vec::new(),
            a: DMatrix::zeros(0, joints),
            b: DMatrix::zeros(0, outcome_dims),
            j: DMatrix::zeros(outcome_dims, joints),
            j_pinv: DMatrix::zeros(joints, outcome_dims),
            among: usize::MAX,
            candidates: 0,
            cache: None,
            epsilon: 0.0,
            fitted: false,
            ridge: None,
        }
    }

    /// This estimator gathering `c` > k neighbours per search: the
    /// estimates after a search are made from its candidates and the
    /// samples stored since while they provably hold the k nearest samples
    /// (no other sample is nearer than the farthest candidate's distance
    /// minus how far θ has moved; or within ε of them, with
    /// [`Self::approximate`]), and J is kept as it is when those are
    /// the previous estimate's. Each estimate then has the k neighbours a
    /// search of `c` would have given it, exactly when that search is exact;
    /// with a capped search (the default), as nearly as the search gets the
    /// c nearest. On a memory that lets samples go, the candidates last
    /// until it stores the next one.
    pub fn reusing(mut self, c: usize) -> Self {
        self.set_candidates(c);
        self
    }

    /// This estimator taking the k nearest of its candidates as θ's
    /// neighbours while each is at most 1 + ε times as far as the sample of
    /// its rank can be, instead of only while they are provably the k
    /// nearest (ε = 0, the default). No sample outside the candidates is
    /// nearer than `reach − moved`, so where the k-th candidate lies within
    /// (1 + ε)(reach − moved), the i-th is within 1 + ε of the i-th nearest
    /// sample, for every i: the guarantee of an ε-approximate search
    /// ([`crate::memory::Approximation`]), kept for more estimates per
    /// search.
    pub fn approximate(mut self, epsilon: f64) -> Self {
        self.epsilon = epsilon;
        self
    }

    /// [`Self::reusing`] on this estimator: from its next search on.
    pub fn set_candidates(&mut self, c: usize) {
        if c != self.candidates {
            self.candidates = c;
            self.cache = None;
        }
    }

    /// This estimator, seeing only the first `samples` samples of a memory
    /// that only appends: the memory as it was when it held that many.
    pub fn among_first(mut self, samples: usize) -> Self {
        self.among = samples;
        self
    }

    /// Estimates J at `key` from the k nearest samples (Δθ_i, Δx_i) of `memory`,
    /// minimising Σ‖J Δθ_i − Δx_i‖² + λ‖J‖², which is the minimum-norm
    /// solution as λ → 0 when the samples do not determine J (fewer than n
    /// of them: q = 20 explorations of a 30-joint arm), so that J stays
    /// within the span that was explored.
    ///
    /// The ridge λ matters most where k ≈ n: there the k Δθ_i barely span
    /// the joint space, the least-squares fit amplifies the spread of the
    /// neighbours' Jacobians by 1/σ_min of their Δθ, and an arm of 18–22
    /// joints learnt with k = 20 no better than random (docs/results/arm.md,
    /// "The Jacobian's ridge"). It also shrinks to zero the directions the
    /// samples barely excite.
    ///
    /// The neighbours may be approximate (see [`Approximation`]); with
    /// `fit.bounded`, the previous estimate's neighbours bound a search of k.
    /// Returns false when the memory holds fewer than `min_samples` samples.
    pub fn estimate(&mut self, memory: &Memory, key: &[f64], fit: Fit, min_samples: usize) -> bool {
        if memory.len().min(self.among) < min_samples.max(1) {
            return false;
        }
        std::mem::swap(&mut self.previous, &mut self.neighbours);
        if self.candidates > fit.neighbours {
            if !self.take_candidates(memory, key, fit.neighbours) {
                let mut found = Vec::with_capacity(self.candidates);
                memory.nearest_hinted_below(key, self.candidates, self.among, fit.search, &[], &mut found);
                let reach = if found.len() < self.candidates { f64::INFINITY } else { found.last().map_or(f64::INFINITY, |n| n.dist2.sqrt()) };
                self.neighbours.clear();
                self.neighbours.extend_from_slice(&found[..found.len().min(fit.neighbours)]);
                let since = memory.len().min(self.among);
                self.cache = Some(Candidates { key: key.to_vec(), ids: found.iter().map(|n| n.id).collect(), reach, since, stored: memory.stored() });
            }
        } else {
            let hints = if fit.bounded { self.previous.as_slice() } else { &[] };
            memory.nearest_hinted_below(key, fit.neighbours, self.among, fit.search, hints, &mut self.neighbours);
        }
        // The same samples in the same order, fitted the same way, give the
        // same J and J⁺: the last ones (a memory that lets samples go may
        // hold others under the same ids once full).
        let same = self.neighbours.iter().map(|n| n.id).eq(self.previous.iter().map(|n| n.id));
        if same && memory.holds_every_sample() && self.ridge == Some(fit.ridge) {
            return self.fitted;
        }
        self.ridge = Some(fit.ridge);
        self.fitted = false;
        let (m, n) = self.j.shape();
        let rows = self.neighbours.len();
        self.a.resize_mut(rows, n, 0.0);
        self.b.resize_mut(rows, m, 0.0);
        for (r, nb) in self.neighbours.iter().enumerate() {
            for (c, v) in memory.command(nb.id).iter().enumerate() {
                self.a[(r, c)] = *v;
            }
            for (c, v) in memory.outcome(nb.id).iter().enumerate() {
                self.b[(r, c)] = *v;
            }
        }
        // Normal equations on the smaller side: (AᵀA + λI) Jᵀ = AᵀB when there
        // are at least as many samples as joints, else J = Bᵀ(AAᵀ + λI)⁻¹A —
        // the same ridge solution either way (push-through identity).
        let jt = if rows >= n {
            let mut g = gram(&self.a);
            regularise(&mut g, fit.ridge);
            let Some(ch) = g.cholesky() else { return false };
            ch.solve(&self.a.tr_mul(&self.b))
        } else {
            let mut g = &self.a * self.a.transpose();
            regularise(&mut g, fit.ridge);
            let Some(ch) = g.cholesky() else { return false };
            self.a.tr_mul(&ch.solve(&self.b))
        };
        self.j = jt.transpose();
        self.fitted = self.pseudo_inverse();
        self.fitted
    }

    /// Sets the k nearest candidates to `key` as the neighbours when they are
    /// provably its k nearest samples, or within ε of them (see
    /// [`Self::approximate`]).
    fn take_candidates(&mut self, memory: &Memory, key: &[f64], k: usize) -> bool {
        let Some(c) = &self.cache else { return false };
        if !memory.holds_every_sample() && memory.stored() != c.stored {
            return false;
        }
        // Past as many new samples as candidates, a search costs less than
        // testing them all at every step.
        let fresh = c.since..memory.len().min(self.among);
        if fresh.len() > c.ids.len() {
            return false;
        }
        let moved = crate::space::distance(key, &c.key);
        if moved >= c.reach {
            return false;
        }
        self.neighbours.clear();
        self.neighbours.extend(c.ids.iter().copied().chain(fresh).map(|id| Neighbour { id, dist2: crate::space::distance2(memory.key(id), key) }));
        // The k nearest by (distance, id), a total order: the same k in the
        // same order as a sort of all candidates, without sorting the rest.
        if k < self.neighbours.len() {
            self.neighbours.select_nth_unstable_by(k, nearer);
            self.neighbours.truncate(k);
        }
        self.neighbours.sort_unstable_by(nearer);
        let limit = (c.reach - moved) * (1.0 + self.epsilon);
        self.neighbours.last().is_some_and(|n| n.dist2 <= limit * limit)
    }

    /// Sets J⁺ from J; false when J has none.
    fn pseudo_inverse(&mut self) -> bool {
        match pseudo_inverse(&self.j) {
            Some(p) => {
                self.j_pinv = p;
                true
            }
            None => false,
        }
    }

    /// Δθ = J⁺ Δx, written into `out`.
    pub fn command(&self, dx: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = dx.iter().enumerate().map(|(c, d)| self.j_pinv[(r, c)] * d).sum();
        }
    }

    /// Δθ = J⁺ Δx as [`Self::command`] gives it, unless that moves a joint
    /// the way `blocked` says it is stopped (`blocked[i]` the sign of the
    /// direction joint i cannot move in, 0 when free): then those joints are
    /// left out, and the others take the whole Δx, Δθ = J_f⁺ Δx with J_f
    /// the columns of the joints kept. Returns whether any was left out.
    pub fn command_avoiding(&self, dx: &[f64], blocked: &[i8], out: &mut [f64]) -> bool {
        self.command(dx, out);
        let stopped = |(o, b): (&f64, &i8)| *b != 0 && *o != 0.0 && (*o > 0.0) == (*b > 0);
        // Most steps stop no joint: nothing to allocate then.
        if !out.iter().zip(blocked).any(stopped) {
            return false;
        }
        let mut kept = self.j.clone();
        for (c, _) in out.iter().zip(blocked).enumerate().filter(|(_, joint)| stopped(*joint)) {
            kept.column_mut(c).fill(0.0);
        }
        match pseudo_inverse(&kept) {
            Some(p) => {
                for (r, o) in out.iter_mut().enumerate() {
                    *o = dx.iter().enumerate().map(|(c, d)| p[(r, c)] * d).sum();
                }
            }
            // Every joint that could move Δx's way is stopped.
            None => out.fill(0.0),
        }
        true
    }

    /// The predicted outcome J Δθ, written into `out`.
    pub fn predict(&self, dtheta: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = dtheta.iter().enumerate().map(|(c, d)| self.j[(r, c)] * d).sum();
        }
    }

    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.j
    }
}

/// J⁺ = Jᵀ (J Jᵀ)⁺ through the eigen-decomposition of the small m × m J Jᵀ,
/// dropping directions whose singular value is below RCOND of the largest;
/// `None` when J is zero or not finite.
fn pseudo_inverse(j: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let eig = (j * j.transpose()).symmetric_eigen();
    let top = eig.eigenvalues.max();
    if !(top.is_finite() && top > 0.0) {
        return None;
    }
    let cutoff = RCOND * RCOND * top;
    let mut inv = DMatrix::zeros(eig.eigenvalues.len(), eig.eigenvalues.len());
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l > cutoff {
            let u = eig.eigenvectors.column(i);
            inv += (u * u.transpose()) / l;
        }
    }
    Some(j.tr_mul(&inv))
}

/// What a [`LocalJacobian`] carries from one estimate to the next: the
/// neighbours (which may bound the next search) and the last J and J⁺, as
/// shapes and column-major values; the rest is rewritten by every estimate.
#[derive(Serialize, Deserialize)]
struct Saved {
    neighbours: Vec<Neighbour>,
    previous: Vec<Neighbour>,
    shape: (usize, usize),
    j: Vec<f64>,
    j_pinv: Vec<f64>,
    among: usize,
    candidates: usize,
    cache: Option<Candidates>,
    epsilon: f64,
    fitted: bool,
}

impl Serialize for LocalJacobian {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Saved {
            neighbours: self.neighbours.clone(),
            previous: self.previous.clone(),
            shape: self.j.shape(),
            j: self.j.as_slice().to_vec(),
            j_pinv: self.j_pinv.as_slice().to_vec(),
            among: self.among,
            candidates: self.candidates,
            cache: self.cache.clone(),
            epsilon: self.epsilon,
            fitted: self.fitted,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for LocalJacobian {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let saved = Saved::deserialize(d)?;
        let (m, n) = saved.shape;
        if saved.j.len() != m * n || saved.j_pinv.len() != m * n {
            return Err(serde::de::Error::custom("a Jacobian's values do not fill its shape"));
        }
        if !(saved.epsilon.is_finite() && saved.epsilon >= 0.0) {
            return Err(serde::de::Error::custom("a Jacobian's candidates' ε is not a finite number ≥ 0"));
        }
        let mut jacobian = Self::new(n, m).among_first(saved.among).reusing(saved.candidates).approximate(saved.epsilon);
        (jacobian.cache, jacobian.fitted) = (saved.cache, saved.fitted);
        jacobian.neighbours = saved.neighbours;
        jacobian.previous = saved.previous;
        jacobian.j = DMatrix::from_vec(m, n, saved.j);
        jacobian.j_pinv = DMatrix::from_vec(n, m, saved.j_pinv);
        Ok(jacobian)
    }
}

/// The order of neighbours by (distance, id): a total order, so that the
/// k nearest candidates are the same k, in the same order, however the
/// candidates were listed.
fn nearer(a: &Neighbour, b: &Neighbour) -> std::cmp::Ordering {
    a.dist2.total_cmp(&b.dist2).then(a.id.cmp(&b.id))
}

/// AᵀA, each entry below the diagonal computed once and mirrored: the
/// numbers of `a.tr_mul(a)`, which takes every entry as the dot product of
/// two columns, for half its work.
fn gram(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.ncols();
    let mut g = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let v = a.column(i).dot(&a.column(j));
            g[(i, j)] = v;
            g[(j, i)] = v;
        }
    }
    g
}

/// Adds λ = `ridge` × the mean diagonal of `g` (AᵀA or AAᵀ, whichever is
/// solved) to its diagonal, and the smallest positive number, so that a
/// zero `ridge` still leaves `g` positive definite wherever its samples
/// are not all zero.
fn regularise(g: &mut DMatrix<f64>, ridge: f64) {
    let n = g.nrows();
    let lambda = ridge * g.trace() / n as f64 + f64::MIN_POSITIVE;
    for i in 0..n {
        g[(i, i)] += lambda;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::IndexKind;
    use nalgebra::DVector;
    use rand::{Rng as _, SeedableRng};

    fn fit(neighbours: usize, ridge: f64) -> Fit {
        Fit { neighbours, search: Approximation::EXACT, bounded: true, ridge }
    }

    /// On a memory that does not change, estimates from the candidates of an
    /// earlier search are those of a search at every step, when the search
    /// is exact: the same neighbours, in the same order, and so bit for bit
    /// the same J. Along a walk of small steps most estimates need no search.
    #[test]
    fn reused_candidates_give_the_estimates_of_a_search_each_time() {
        let (n, k) = (6, 8);
        let mut rng = crate::Rng::seed_from_u64(5);
        let mut memory = Memory::new(IndexKind::KdTree, n, n, 2);
        for _ in 0..3000 {
            let key: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let dt: Vec<f64> = (0..n).map(|_| rng.random_range(-0.05..0.05)).collect();
            let dx = [dt.iter().sum::<f64>() + rng.random_range(-0.01..0.01), dt[0] - dt[1]];
            memory.push(&key, &dt, &dx);
        }
        let fit = Fit { neighbours: k, search: Approximation::EXACT, bounded: false, ridge: 1e-3 };
        let mut plain = LocalJacobian::new(n, 2).among_first(memory.len());
        let mut reusing = LocalJacobian::new(n, 2).among_first(memory.len()).reusing(3 * k);
        let mut theta = vec![0.0; n];
        let searches = |m: &Memory| m.search_work().searches;
        let mut reused = 0;
        for _ in 0..400 {
            theta.iter_mut().for_each(|t| *t += rng.random_range(-0.01..0.01));
            assert!(plain.estimate(&memory, &theta, fit, 1));
            let before = searches(&memory);
            assert!(reusing.estimate(&memory, &theta, fit, 1));
            reused += usize::from(searches(&memory) == before);
            let ids = |j: &LocalJacobian| j.neighbours.iter().map(|nb| nb.id).collect::<Vec<_>>();
            assert_eq!(ids(&reusing), ids(&plain));
            assert_eq!(reusing.matrix(), plain.matrix());
        }
        assert!(reused > 200, "{reused} of 400 estimates without a search");
    }

    /// While learning the memory grows between estimates, and the samples
    /// stored since a search are candidates too: the estimates are still
    /// those of a search each time, and most need none. A memory that lets
    /// samples go holds others under the candidates' ids once full: there
    /// every estimate after a store searches again, with the same answers.
    #[test]
    fn reused_candidates_hold_while_the_memory_grows() {
        let (n, k) = (6, 8);
        for capacity in [0, 1200] {
            let mut rng = crate::Rng::seed_from_u64(8);
            let mut memory = Memory::with_capacity(IndexKind::KdTree, n, n, 2, if capacity == 0 { usize::MAX } else { capacity });
            let store = |memory: &mut Memory, key: &[f64], rng: &mut crate::Rng| {
                let dt: Vec<f64> = (0..n).map(|_| rng.random_range(-0.05..0.05)).collect();
                let dx = [dt.iter().sum::<f64>() + rng.random_range(-0.01..0.01), dt[0] - dt[1]];
                memory.push(key, &dt, &dx);
            };
            for _ in 0..1000 {
                let key: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                store(&mut memory, &key, &mut rng);
            }
            let fit = Fit { neighbours: k, search: Approximation::EXACT, bounded: false, ridge: 1e-3 };
            let (mut plain, mut reusing) = (LocalJacobian::new(n, 2), LocalJacobian::new(n, 2).reusing(4 * k));
            let mut theta = vec![0.0; n];
            let (mut reused, steps) = (0, 1200);
            for step in 0..steps {
                theta.iter_mut().for_each(|t| *t += rng.random_range(-0.01..0.01));
                // Samples along the walk, as a learner stores them: the
                // nearest of the next estimates.
                if step % 3 == 0 {
                    store(&mut memory, &theta, &mut rng);
                }
                assert!(plain.estimate(&memory, &theta, fit, 1));
                let before = memory.search_work().searches;
                assert!(reusing.estimate(&memory, &theta, fit, 1));
                reused += usize::from(memory.search_work().searches == before);
                let ids = |j: &LocalJacobian| j.neighbours.iter().map(|nb| nb.id).collect::<Vec<_>>();
                assert_eq!(ids(&reusing), ids(&plain), "capacity {capacity}, step {step}");
                assert_eq!(reusing.matrix(), plain.matrix());
            }
            // Full from step 600 on (a third of the steps store), the
            // bounded memory then reuses only between two stores.
            let least = if capacity == 0 { steps / 2 } else { steps / 4 };
            assert!(reused > least, "capacity {capacity}: {reused} of {steps} estimates without a search");
        }
    }

    /// Candidates taken within ε: along a walk on a memory that does not
    /// change (an evaluation's), every estimate's i-th neighbour is at most
    /// 1 + ε times as far as the i-th nearest sample (found by brute force),
    /// for every i, with fewer searches than ε = 0 makes; and some steps do
    /// take neighbours that are not the nearest, so the bound is what holds
    /// them, not the walk.
    #[test]
    fn candidates_taken_within_epsilon_keep_its_guarantee() {
        let (n, k, eps) = (6, 8, 0.5);
        let mut rng = crate::Rng::seed_from_u64(9);
        let mut memory = Memory::new(IndexKind::KdTree, n, n, 2);
        for _ in 0..2000 {
            let key: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let dt: Vec<f64> = (0..n).map(|_| rng.random_range(-0.05..0.05)).collect();
            memory.push(&key, &dt, &[dt.iter().sum::<f64>(), dt[0] - dt[1]]);
        }
        let fit = Fit { neighbours: k, search: Approximation::EXACT, bounded: false, ridge: 1e-3 };
        let searches = |eps: f64, check: &mut dyn FnMut(&[f64], &LocalJacobian)| {
            let mut jacobian = LocalJacobian::new(n, 2).reusing(4 * k).approximate(eps);
            let mut walk = crate::Rng::seed_from_u64(10);
            let mut theta = vec![0.0f64; n];
            let before = memory.search_work().searches;
            for _ in 0..1500 {
                theta.iter_mut().for_each(|t| *t = (*t + walk.random_range(-0.01..0.01)).clamp(-1.0, 1.0));
                assert!(jacobian.estimate(&memory, &theta, fit, 1));
                check(&theta, &jacobian);
            }
            memory.search_work().searches - before
        };
        let mut inexact = 0;
        let within = searches(eps, &mut |theta, jacobian| {
            let mut exact: Vec<f64> = (0..memory.len()).map(|id| crate::space::distance(memory.key(id), theta)).collect();
            exact.sort_by(f64::total_cmp);
            for (i, nb) in jacobian.neighbours.iter().enumerate() {
                let d = nb.dist2.sqrt();
                assert!(d <= (1.0 + eps) * exact[i] + 1e-12, "rank {i}: {d} against {}", exact[i]);
                inexact += usize::from(d > exact[i]);
            }
        });
        let exact = searches(0.0, &mut |_, _| {});
        assert!(inexact > 0, "every neighbour was the exact one: the walk never tested the bound");
        assert!(within * 2 < exact, "{within} searches within ε against {exact} without");
    }

    /// The Gram matrix is AᵀA as nalgebra computes it, bit for bit.
    #[test]
    fn the_gram_matrix_is_a_transpose_times_a() {
        let mut rng = crate::Rng::seed_from_u64(3);
        for (rows, cols) in [(20, 15), (7, 7), (40, 3), (1, 1)] {
            let a = DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0));
            assert_eq!(gram(&a), a.tr_mul(&a), "{rows} x {cols}");
        }
    }

    /// One joint, one sample (Δθ = 2, Δx = 3): J minimises (2J − 3)² + λJ²
    /// with λ = ridge · 2², so J = 6 / (4 + 4 · ridge): 1.5 without the
    /// ridge, 0.75 with ridge 1.
    #[test]
    fn the_ridge_shrinks_as_worked_by_hand() {
        let mut memory = Memory::new(IndexKind::BruteForce, 1, 1, 1);
        memory.push(&[0.0], &[2.0], &[3.0]);
        let mut jac = LocalJacobian::new(1, 1);
        for (ridge, want) in [(0.0, 1.5), (1.0, 0.75), (0.5, 1.0)] {
            assert!(jac.estimate(&memory, &[0.0], fit(1, ridge), 1));
            assert!((jac.matrix()[(0, 0)] - want).abs() < 1e-12, "ridge {ridge}: {}", jac.matrix()[(0, 0)]);
        }
    }

    /// As many samples as joints (k = n = 20), each seeing a Jacobian a
    /// little off the true one (as neighbours at other postures do): the
    /// plain least-squares fit is far off, by the amplification 1/σ_min of
    /// the nearly singular Δθ, and a ridge of 1e-3 brings it back near.
    #[test]
    fn a_ridge_holds_the_fit_where_samples_barely_span_the_joints() {
        let n = 20;
        let mut rng = crate::Rng::seed_from_u64(21);
        let truth: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (mut worse, trials) = (0, 20);
        let mut errors = [0.0; 2];
        for _ in 0..trials {
            let mut memory = Memory::new(IndexKind::BruteForce, n, n, 2);
            for _ in 0..n {
                let dt: Vec<f64> = (0..n).map(|_| rng.random_range(-0.01..0.01)).collect();
                let dx: Vec<f64> = (0..2).map(|r| (0..n).map(|c| (truth[r * n + c] + rng.random_range(-0.2..0.2)) * dt[c]).sum()).collect();
                memory.push(&[0.0; 20], &dt, &dx);
            }
            let mut e = [0.0; 2];
            for (i, ridge) in [0.0, 1e-3].into_iter().enumerate() {
                let mut jac = LocalJacobian::new(n, 2);
                assert!(jac.estimate(&memory, &[0.0; 20], fit(n, ridge), 1));
                e[i] = jac.matrix().iter().zip(&truth_matrix(&truth, n)).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            }
            worse += usize::from(e[1] >= e[0]);
            errors[0] += e[0] / f64::from(trials);
            errors[1] += e[1] / f64::from(trials);
        }
        assert!(worse <= 2 && errors[1] < 0.5 * errors[0], "{worse} of {trials} worse; mean errors {errors:?}");
    }

    /// `truth` (row-major, 2 × n) in nalgebra's column-major order.
    fn truth_matrix(truth: &[f64], n: usize) -> Vec<f64> {
        DMatrix::from_row_slice(2, n, truth).as_slice().to_vec()
    }

    /// J = [1 −2 0.5; 0 3 1], and its estimate from 40 samples of it at θ = 0.
    fn linear_map() -> (DMatrix<f64>, LocalJacobian) {
        let truth = DMatrix::from_row_slice(2, 3, &[1.0, -2.0, 0.5, 0.0, 3.0, 1.0]);
        let mut memory = Memory::new(IndexKind::BruteForce, 3, 3, 2);
        let mut rng = crate::Rng::seed_from_u64(5);
        for _ in 0..40 {
            let dt: Vec<f64> = (0..3).map(|_| rng.random_range(-0.1..0.1)).collect();
            let dx = &truth * DVector::from_column_slice(&dt);
            memory.push(&[0.0, 0.0, 0.0], &dt, dx.as_slice());
        }
        let mut jac = LocalJacobian::new(3, 2);
        assert!(jac.estimate(&memory, &[0.0; 3], fit(20, 1e-9), 5));
        (truth, jac)
    }

    /// On samples of an exact linear map the estimate recovers it, and J⁺ gives
    /// a command whose predicted effect is the wanted displacement.
    #[test]
    fn recovers_a_linear_map() {
        let (truth, jac) = linear_map();
        assert!((jac.matrix() - &truth).abs().max() < 1e-5);
        let mut dtheta = [0.0; 3];
        jac.command(&[0.3, -0.4], &mut dtheta);
        let mut dx = [0.0; 2];
        jac.predict(&dtheta, &mut dx);
        assert!((dx[0] - 0.3).abs() < 1e-9 && (dx[1] + 0.4).abs() < 1e-9, "{dx:?}");
    }

    /// A joint stopped the way J⁺ would move it is left out and the others
    /// take the whole Δx; one stopped the other way changes nothing. With
    /// J = [1 −2 0.5; 0 3 1] and joint 1 left out, J_f J_fᵀ = [1.25 0.5;
    /// 0.5 1], whose inverse is [1 −0.5; −0.5 1.25], so Δx = (0.3, −0.4)
    /// gives (0.5, −0.65) and Δθ = J_fᵀ (0.5, −0.65) = (0.5, 0, −0.4).
    #[test]
    fn a_stopped_joint_is_left_out_as_worked_by_hand() {
        let (_, jac) = linear_map();
        let (dx, mut free, mut avoiding) = ([0.3, -0.4], [0.0; 3], [0.0; 3]);
        jac.command(&dx, &mut free);
        let way = if free[1] > 0.0 { 1 } else { -1 };
        assert!(!jac.command_avoiding(&dx, &[0, -way, 0], &mut avoiding));
        assert_eq!(avoiding, free);
        assert!(jac.command_avoiding(&dx, &[0, way, 0], &mut avoiding));
        for (got, want) in avoiding.iter().zip([0.5, 0.0, -0.4]) {
            assert!((got - want).abs() < 1e-6, "{avoiding:?}");
        }
        // Every joint stopped: no move at all.
        jac.command(&dx, &mut free);
        let all: Vec<i8> = free.iter().map(|f| if *f > 0.0 { 1 } else { -1 }).collect();
        assert!(jac.command_avoiding(&dx, &all, &mut avoiding));
        assert_eq!(avoiding, [0.0; 3]);
    }

    /// Fewer samples than joints: J is the minimum-norm fit, and still reproduces
    /// every sample it was fitted on.
    #[test]
    fn underdetermined_fit_is_exact_on_its_samples() {
        let mut memory = Memory::new(IndexKind::BruteForce, 6, 6, 2);
        let mut rng = crate::Rng::seed_from_u64(9);
        let mut samples = Vec::new();
        for _ in 0..4 {
            let dt: Vec<f64> = (0..6).map(|_| rng.random_range(-0.1..0.1)).collect();
            let dx = [dt[0] + dt[5], dt[1] - dt[2]];
            memory.push(&[0.0; 6], &dt, &dx);
            samples.push((dt, dx));
        }
        let mut jac = LocalJacobian::new(6, 2);
        assert!(jac.estimate(&memory, &[0.0; 6], fit(20, 1e-9), 1));
        let mut dx = [0.0; 2];
        for (dt, want) in &samples {
            jac.predict(dt, &mut dx);
            assert!((dx[0] - want[0]).abs() < 1e-6 && (dx[1] - want[1]).abs() < 1e-6);
        }
    }

    #[test]
    fn empty_memory_gives_no_estimate() {
        let memory = Memory::new(IndexKind::KdTree, 3, 3, 2);
        assert!(!LocalJacobian::new(3, 2).estimate(&memory, &[0.0; 3], fit(20, 1e-9), 1));
    }
}
