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

/// Ridge added to the normal equations, relative to their mean diagonal: keeps
/// them solvable when samples are collinear, and shrinks to zero the directions
/// the samples barely excite (σ below ~1e-3 of the typical σ). Of 1e-12, 1e-6
/// and 1e-3 tried on two 20 000-step 15-DOF runs, 1e-6 gave the lowest errors.
const RIDGE: f64 = 1e-6;

/// Scratch space and result of one Jacobian estimate.
#[derive(Debug)]
pub struct LocalJacobian {
    neighbours: Vec<Neighbour>,
    /// The previous estimate's neighbours: θ moves little between two
    /// estimates, so they bound the next search (same answer, faster).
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
        }
    }

    /// This estimator, seeing only the first `samples` samples of a memory
    /// that only appends: the memory as it was when it held that many.
    pub fn among_first(mut self, samples: usize) -> Self {
        self.among = samples;
        self
    }

    /// Estimates J at `key` from the `k` nearest samples (Δθ_i, Δx_i) of `memory`,
    /// minimising Σ‖J Δθ_i − Δx_i‖², the minimum-norm solution when the samples
    /// do not determine J (fewer than n of them: q = 20 explorations of a
    /// 30-joint arm), so that J stays within the span that was explored.
    /// The neighbours may be approximate (see [`Approximation`]); with
    /// `bounded`, the previous estimate's neighbours bound the search.
    /// Returns false when the memory holds fewer than `min_samples` samples.
    pub fn estimate(&mut self, memory: &Memory, key: &[f64], k: usize, approximation: Approximation, bounded: bool, min_samples: usize) -> bool {
        if memory.len().min(self.among) < min_samples.max(1) {
            return false;
        }
        std::mem::swap(&mut self.previous, &mut self.neighbours);
        let hints = if bounded { self.previous.as_slice() } else { &[] };
        memory.nearest_hinted_below(key, k, self.among, approximation, hints, &mut self.neighbours);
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
            let mut g = self.a.tr_mul(&self.a);
            regularise(&mut g);
            let Some(ch) = g.cholesky() else { return false };
            ch.solve(&self.a.tr_mul(&self.b))
        } else {
            let mut g = &self.a * self.a.transpose();
            regularise(&mut g);
            let Some(ch) = g.cholesky() else { return false };
            self.a.tr_mul(&ch.solve(&self.b))
        };
        self.j = jt.transpose();
        self.pseudo_inverse()
    }

    /// J⁺ = Jᵀ (J Jᵀ)⁺ through the eigen-decomposition of the small m × m J Jᵀ,
    /// dropping directions whose singular value is below RCOND of the largest.
    fn pseudo_inverse(&mut self) -> bool {
        let jjt = &self.j * self.j.transpose();
        let eig = jjt.symmetric_eigen();
        let top = eig.eigenvalues.max();
        if !(top.is_finite() && top > 0.0) {
            return false;
        }
        let cutoff = RCOND * RCOND * top;
        let mut inv = DMatrix::zeros(eig.eigenvalues.len(), eig.eigenvalues.len());
        for (i, &l) in eig.eigenvalues.iter().enumerate() {
            if l > cutoff {
                let u = eig.eigenvectors.column(i);
                inv += (u * u.transpose()) / l;
            }
        }
        self.j_pinv = self.j.tr_mul(&inv);
        true
    }

    /// Δθ = J⁺ Δx, written into `out`.
    pub fn command(&self, dx: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = dx.iter().enumerate().map(|(c, d)| self.j_pinv[(r, c)] * d).sum();
        }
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
        let mut jacobian = Self::new(n, m).among_first(saved.among);
        jacobian.neighbours = saved.neighbours;
        jacobian.previous = saved.previous;
        jacobian.j = DMatrix::from_vec(m, n, saved.j);
        jacobian.j_pinv = DMatrix::from_vec(n, m, saved.j_pinv);
        Ok(jacobian)
    }
}

fn regularise(g: &mut DMatrix<f64>) {
    let n = g.nrows();
    let lambda = RIDGE * g.trace() / n as f64 + f64::MIN_POSITIVE;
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

    /// On samples of an exact linear map the estimate recovers it, and J⁺ gives
    /// a command whose predicted effect is the wanted displacement.
    #[test]
    fn recovers_a_linear_map() {
        let truth = DMatrix::from_row_slice(2, 3, &[1.0, -2.0, 0.5, 0.0, 3.0, 1.0]);
        let mut memory = Memory::new(IndexKind::BruteForce, 3, 3, 2);
        let mut rng = crate::Rng::seed_from_u64(5);
        for _ in 0..40 {
            let dt: Vec<f64> = (0..3).map(|_| rng.random_range(-0.1..0.1)).collect();
            let dx = &truth * DVector::from_column_slice(&dt);
            memory.push(&[0.0, 0.0, 0.0], &dt, dx.as_slice());
        }
        let mut jac = LocalJacobian::new(3, 2);
        assert!(jac.estimate(&memory, &[0.0; 3], 20, Approximation::EXACT, true, 5));
        assert!((jac.matrix() - &truth).abs().max() < 1e-5);
        let mut dtheta = [0.0; 3];
        jac.command(&[0.3, -0.4], &mut dtheta);
        let mut dx = [0.0; 2];
        jac.predict(&dtheta, &mut dx);
        assert!((dx[0] - 0.3).abs() < 1e-9 && (dx[1] + 0.4).abs() < 1e-9, "{dx:?}");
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
        assert!(jac.estimate(&memory, &[0.0; 6], 20, Approximation::EXACT, true, 1));
        let mut dx = [0.0; 2];
        for (dt, want) in &samples {
            jac.predict(dt, &mut dx);
            assert!((dx[0] - want[0]).abs() < 1e-6 && (dx[1] - want[1]).abs() < 1e-6);
        }
    }

    #[test]
    fn empty_memory_gives_no_estimate() {
        let memory = Memory::new(IndexKind::KdTree, 3, 3, 2);
        assert!(!LocalJacobian::new(3, 2).estimate(&memory, &[0.0; 3], 20, Approximation::EXACT, true, 1));
    }
}
