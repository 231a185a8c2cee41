//! Axis-aligned boxes: the goal space S', the motor space S and every region of a region tree.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::Rng;

/// A closed axis-aligned box, one `[lo, hi]` interval per dimension.
///
/// Serialised as a list of intervals, which is how presets write spaces:
/// `goal_space = [[0, 150], [-150, 150]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Bounds(Vec<[f64; 2]>);

impl Bounds {
    /// A box from its intervals; each must satisfy `lo <= hi`.
    pub fn new(intervals: Vec<[f64; 2]>) -> Self {
        debug_assert!(intervals.iter().all(|[lo, hi]| lo <= hi));
        Self(intervals)
    }

    /// The cube `[-half, half]^dims`.
    pub fn symmetric(dims: usize, half: f64) -> Self {
        Self(vec![[-half, half]; dims])
    }

    pub fn dims(&self) -> usize {
        self.0.len()
    }

    pub fn intervals(&self) -> &[[f64; 2]] {
        &self.0
    }

    pub fn lo(&self, dim: usize) -> f64 {
        self.0[dim][0]
    }

    pub fn hi(&self, dim: usize) -> f64 {
        self.0[dim][1]
    }

    pub fn width(&self, dim: usize) -> f64 {
        self.0[dim][1] - self.0[dim][0]
    }

    /// Lebesgue measure (area for 2-D goal spaces).
    pub fn volume(&self) -> f64 {
        (0..self.dims()).map(|d| self.width(d)).product()
    }

    /// Whether `point` lies in the closed box.
    pub fn contains(&self, point: &[f64]) -> bool {
        point.len() == self.dims() && point.iter().zip(&self.0).all(|(x, [lo, hi])| *lo <= *x && *x <= *hi)
    }

    /// The two halves of the box cut at `cut` along `dim`: `(lower, upper)`.
    pub fn split(&self, dim: usize, cut: f64) -> (Bounds, Bounds) {
        let mut lower = self.clone();
        let mut upper = self.clone();
        lower.0[dim][1] = cut;
        upper.0[dim][0] = cut;
        (lower, upper)
    }

    /// Writes a point drawn uniformly in the box into `out` (resized to `dims`).
    pub fn sample_into(&self, rng: &mut Rng, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.0.iter().map(|&[lo, hi]| uniform(rng, lo, hi)));
    }

    /// A point drawn uniformly in the box.
    pub fn sample(&self, rng: &mut Rng) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.dims());
        self.sample_into(rng, &mut out);
        out
    }

    /// Clamps `point` into the box, dimension by dimension.
    pub fn clamp(&self, point: &mut [f64]) {
        for (x, [lo, hi]) in point.iter_mut().zip(&self.0) {
            *x = x.clamp(*lo, *hi);
        }
    }
}

/// Uniform in `[lo, hi]`, and exactly `lo` when the interval is degenerate.
pub(crate) fn uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo { rng.random_range(lo..hi) } else { lo }
}

/// Euclidean distance.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    distance2(a, b).sqrt()
}

/// Squared Euclidean distance (what nearest-neighbour searches compare).
///
/// Summed in four lanes, axis i in lane i mod 4, then the lanes pairwise and
/// the axes past the last multiple of four one by one: the four sums do not
/// wait on each other, so the processor runs them side by side (one sum
/// would wait on every addition before it). Every index sums in this order,
/// so that all of them find the same distances, ties included.
#[inline]
pub fn distance2(a: &[f64], b: &[f64]) -> f64 {
    distance2_within(a, b, f64::INFINITY)
}

/// [`distance2`], or the part of it summed so far once that part passes
/// `limit` (checked every four axes): a search that only needs to know
/// whether a point is nearer than `limit` stops there. The parts are the
/// sums [`distance2`] takes, so a part that passes says what the whole
/// would, and with no limit passed the result is the whole, bit for bit.
#[inline]
pub(crate) fn distance2_within(a: &[f64], b: &[f64], limit: f64) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let (ac, ar) = a.as_chunks::<4>();
    let (bc, br) = b.as_chunks::<4>();
    let mut lanes = [0.0; 4];
    for (x, y) in ac.iter().zip(bc) {
        add_squares(&mut lanes, x, y);
        let part = lanes_sum(&lanes);
        if part > limit {
            return part;
        }
    }
    let mut d2 = lanes_sum(&lanes);
    for (x, y) in ar.iter().zip(br) {
        d2 += (x - y) * (x - y);
    }
    d2
}

/// Adds (x_i − y_i)² to lane i: a step of [`distance2`].
#[inline]
fn add_squares(lanes: &mut [f64; 4], x: &[f64; 4], y: &[f64; 4]) {
    for i in 0..4 {
        let d = x[i] - y[i];
        lanes[i] += d * d;
    }
}

/// The four lanes of [`distance2`], summed pairwise.
#[inline]
pub(crate) fn lanes_sum(lanes: &[f64; 4]) -> f64 {
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Hand-worked: 1 + 4 + … + 36 = 91 over six axes (a chunk of four and
    /// two more); the part past a limit of 20 is the first chunk's 30.
    #[test]
    fn squared_distances_and_their_parts() {
        let (a, b) = ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [0.0; 6]);
        assert_eq!(distance2(&a, &b), 91.0);
        assert_eq!(distance(&[3.0, 0.0], &[0.0, 4.0]), 5.0);
        assert_eq!(distance2_within(&a, &b, 20.0), 30.0);
        assert_eq!(distance2_within(&a, &b, 30.0), 91.0, "a part must pass the limit, not reach it");
        assert_eq!(distance2(&[], &[]), 0.0);
    }

    #[test]
    fn split_and_contains() {
        let b = Bounds::new(vec![[0.0, 150.0], [-150.0, 150.0]]);
        assert_eq!(b.volume(), 150.0 * 300.0);
        let (lo, hi) = b.split(1, 10.0);
        assert_eq!(lo.intervals(), &[[0.0, 150.0], [-150.0, 10.0]]);
        assert_eq!(hi.intervals(), &[[0.0, 150.0], [10.0, 150.0]]);
        assert!(b.contains(&[150.0, -150.0]));
        assert!(!b.contains(&[150.1, 0.0]));
        assert!(!b.contains(&[f64::NAN, 0.0]));
    }

    #[test]
    fn samples_stay_inside() {
        let b = Bounds::new(vec![[0.0, 1.0], [5.0, 5.0]]);
        let mut rng = Rng::seed_from_u64(3);
        for _ in 0..1000 {
            let p = b.sample(&mut rng);
            assert!(b.contains(&p));
            assert_eq!(p[1], 5.0);
        }
    }
}
