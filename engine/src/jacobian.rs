//! The local linear model of the arm's kinematics (§2.3): J(θ) estimated by
//! least squares from the stored micro-actions nearest to θ, and its
//! Moore–Penrose pseudo-inverse, which turns a wanted hand displacement into a
//! joint command.

use nalgebra::{DMatrix, DVector};

use crate::memory::{Memory, Neighbour};

/// Singular values of J below this fraction of the largest are treated as zero
/// in J⁺: directions the local data barely excites (the radial direction of the
/// straight arm at rest, say) would otherwise ask for huge joint moves.
const RCOND: f64 = 1e-2;

/// Scratch space and result of one Jacobian estimate.
#[derive(Debug)]
pub struct LocalJacobian {
    neighbours: Vec<Neighbour>,
    /// m × n estimate.
    j: DMatrix<f64>,
    /// n × m pseudo-inverse of `j`.
    j_pinv: DMatrix<f64>,
}

impl LocalJacobian {
    pub fn new(joints: usize, outcome_dims: usize) -> Self {
        Self {
            neighbours: Vec::new(),
            j: DMatrix::zeros(outcome_dims, joints),
            j_pinv: DMatrix::zeros(joints, outcome_dims),
        }
    }

    /// Estimates J at `key` from the `k` nearest samples (Δθ_i, Δx_i) of `memory`,
    /// minimising Σ‖J Δθ_i − Δx_i‖². Returns false when the memory holds fewer
    /// than `min_samples` samples: there is nothing to estimate from yet.
    pub fn estimate(&mut self, memory: &Memory, key: &[f64], k: usize, min_samples: usize) -> bool {
        if memory.len() < min_samples.max(1) {
            return false;
        }
        memory.nearest(key, k, &mut self.neighbours);
        let (m, n) = self.j.shape();
        let rows = self.neighbours.len();
        let a = DMatrix::from_fn(rows, n, |r, c| memory.command(self.neighbours[r].id)[c]);
        let b = DMatrix::from_fn(rows, m, |r, c| memory.outcome(self.neighbours[r].id)[c]);
        // Minimum-norm least squares Jᵀ = A⁺ B: with fewer samples than joints
        // (q = 20 explorations for 30 joints) J stays within the explored span.
        let Ok(jt) = a.svd(true, true).solve(&b, 1e-12) else { return false };
        self.j = jt.transpose();
        let svd = self.j.clone().svd(true, true);
        let cutoff = RCOND * svd.singular_values.max();
        match svd.pseudo_inverse(cutoff.max(f64::MIN_POSITIVE)) {
            Ok(p) => {
                self.j_pinv = p;
                true
            }
            Err(_) => false,
        }
    }

    /// Δθ = J⁺ Δx, written into `out`.
    pub fn command(&self, dx: &[f64], out: &mut [f64]) {
        let dx = DVector::from_column_slice(dx);
        let dtheta = &self.j_pinv * dx;
        out.copy_from_slice(dtheta.as_slice());
    }

    /// The predicted outcome J Δθ, written into `out`.
    pub fn predict(&self, dtheta: &[f64], out: &mut [f64]) {
        let dt = DVector::from_column_slice(dtheta);
        let dx = &self.j * dt;
        out.copy_from_slice(dx.as_slice());
    }

    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.j
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::IndexKind;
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
        assert!(jac.estimate(&memory, &[0.0; 3], 20, 5));
        assert!((jac.matrix() - &truth).abs().max() < 1e-9);
        let mut dtheta = [0.0; 3];
        jac.command(&[0.3, -0.4], &mut dtheta);
        let mut dx = [0.0; 2];
        jac.predict(&dtheta, &mut dx);
        assert!((dx[0] - 0.3).abs() < 1e-9 && (dx[1] + 0.4).abs() < 1e-9);
    }

    #[test]
    fn empty_memory_gives_no_estimate() {
        let memory = Memory::new(IndexKind::Kiddo, 3, 3, 2);
        assert!(!LocalJacobian::new(3, 2).estimate(&memory, &[0.0; 3], 20, 1));
    }
}
