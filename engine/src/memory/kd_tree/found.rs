//! The k nearest points a search has found so far.
//!
//! A search offers every point it reads and asks, again and again, how far
//! the k-th nearest found is. A vector kept sorted answers at once but moves
//! up to k entries for each point it takes in: with the 120 candidates of
//! an evaluation's search that move was 4–5 % of a whole run. A max-heap
//! takes a point in O(log k) and keeps the farthest on top, which is all
//! the search asks; it is sorted once, when the search ends.
//!
//! The heap orders by (squared distance, order of arrival), the order in
//! which a vector kept sorted (a point after those as near) holds them: it
//! keeps the same k points and hands them out in the same order, ties
//! included.

use std::collections::BinaryHeap;

use super::super::index::Neighbour;

/// The k nearest offered so far.
#[derive(Default)]
pub(super) struct Found {
    k: usize,
    heap: BinaryHeap<Entry>,
    arrivals: u32,
}

/// A point held: the bits of its squared distance (≥ 0, so they order as
/// the numbers do, and integer comparisons are cheaper than float ones),
/// its arrival and its id. The arrival is unique, so the id never decides.
type Entry = (u64, u32, u32);

impl Found {
    /// Empties it for a search of the `k` nearest, keeping its allocation.
    pub(super) fn start(&mut self, k: usize) {
        self.heap.clear();
        self.k = k;
        self.arrivals = 0;
    }

    /// Whether it holds k points.
    #[inline]
    pub(super) fn full(&self) -> bool {
        self.heap.len() == self.k
    }

    /// The squared distance of the farthest held (∞ when empty).
    #[inline]
    pub(super) fn farthest(&self) -> f64 {
        self.heap.peek().map_or(f64::INFINITY, |e| f64::from_bits(e.0))
    }

    /// Takes point `id` at squared distance `dist2` in if it is among the k
    /// nearest so far: while fewer than k are held, or nearer than the
    /// farthest held, which it then replaces. A point as far as the farthest
    /// comes after it, so it is not taken.
    #[inline]
    pub(super) fn offer(&mut self, id: u32, dist2: f64) {
        let entry = (dist2.to_bits(), self.arrivals, id);
        self.arrivals += 1;
        if self.heap.len() < self.k {
            self.heap.push(entry);
        } else if let Some(mut top) = self.heap.peek_mut()
            && entry.0 < top.0
        {
            *top = entry;
        }
    }

    /// Writes the points held into `out`, nearest first, and empties it.
    pub(super) fn write_sorted(&mut self, out: &mut Vec<Neighbour>) {
        let mut held = std::mem::take(&mut self.heap).into_vec();
        held.sort_unstable();
        out.clear();
        out.extend(held.iter().map(|&(bits, _, id)| Neighbour { id: id as usize, dist2: f64::from_bits(bits) }));
        held.clear();
        self.heap = BinaryHeap::from(held);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::index::offer;
    use rand::{Rng as _, SeedableRng};

    /// Offered the same points, it keeps what a vector kept sorted keeps, in
    /// the same order, with many ties among the distances.
    #[test]
    fn it_keeps_what_a_sorted_vector_keeps() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut found = Found::default();
        for k in [1, 2, 5, 20, 120] {
            for _ in 0..50 {
                let offers: Vec<(u32, f64)> = (0..rng.random_range(0..400)).map(|id| (id, f64::from(rng.random_range(0..30u8)))).collect();
                let mut sorted = Vec::new();
                found.start(k);
                for &(id, d2) in &offers {
                    offer(&mut sorted, k, id as usize, d2);
                    found.offer(id, d2);
                    assert_eq!(found.full(), sorted.len() == k);
                    if found.full() {
                        assert_eq!(found.farthest(), sorted[k - 1].dist2);
                    }
                }
                let mut out = vec![Neighbour { id: 9, dist2: 9.0 }];
                found.write_sorted(&mut out);
                assert_eq!(out, sorted, "k {k}");
            }
        }
    }
}
