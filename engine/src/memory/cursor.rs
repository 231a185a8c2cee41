//! An exact cache for streams of nearby queries.
//!
//! The controller asks for the neighbours of θ at every micro-action, and θ
//! moves little between two asks. A cursor keeps the `fetch` nearest samples
//! of the query that last went to the index, with `r`, the distance of the
//! farthest of them. Every other sample is at least `r` from that centre, so
//! at least `r − ‖q − centre‖` from a new query q: when the k-th nearest among
//! the kept samples and those stored since is closer than that, it is the exact
//! answer and the index is not asked.
//!
//! Measured (docs/results/performance.md, `cargo bench -p babble-engine --bench arm --
//! index`): 86 % of the controller's queries hit, which makes queries faster at
//! 20 000 samples (5.8 µs against 9.0 with the k-d tree) but slower at 200 000
//! (58 against 39), where a 64-nearest refetch costs far more than a
//! 20-nearest query. The controller therefore queries the index directly; the
//! cursor stays for streams over small memories and for the benchmark.

use super::{Memory, Neighbour, index::offer};
use crate::space::distance2;

/// Samples kept around the last fetched query: enough slack for several
/// micro-actions with k = 20 (64 was the best of 32, 64, 128 measured).
const FETCH: usize = 64;
/// After this many new samples, the next query refetches: checking every new
/// sample costs more than a fetch beyond it.
const MAX_NEW: usize = 256;

/// One query stream's cache; see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct NeighbourCursor {
    centre: Vec<f64>,
    /// Distance from `centre` of the farthest candidate (∞: they were all the samples).
    radius: f64,
    /// Samples stored when the candidates were fetched.
    stored_at: usize,
    candidates: Vec<usize>,
    valid: bool,
    scratch: Vec<Neighbour>,
    /// Queries answered from the cache, and by the index.
    pub hits: u64,
    pub misses: u64,
}

impl NeighbourCursor {
    pub fn new() -> Self {
        Self::default()
    }

    /// The k nearest samples of `memory` to `query`, nearest first: exactly
    /// what `memory.nearest` returns (up to the order of equidistant samples).
    pub fn nearest(&mut self, memory: &Memory, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        let n = memory.len();
        out.clear();
        if k == 0 || n == 0 {
            return;
        }
        let fetch = FETCH.max(k);
        // Ids stored since are `stored_at..n` only while the memory has let
        // no sample go; a full bounded memory refetches every time.
        let kept_all = memory.stored() == n as u64;
        let usable = self.valid && kept_all && n >= self.stored_at && n - self.stored_at <= MAX_NEW;
        if usable {
            for id in self.candidates.iter().copied().chain(self.stored_at..n) {
                offer(out, k, id, distance2(memory.key(id), query));
            }
            if out.len() == k {
                let slack = self.radius - distance2(&self.centre, query).sqrt();
                // Strictly inside, with a margin for rounding.
                if out[k - 1].dist2.sqrt() < slack * (1.0 - 1e-12) {
                    self.hits += 1;
                    return;
                }
            } else if self.radius.is_infinite() {
                // The candidates were every sample there was, and still are.
                self.hits += 1;
                return;
            }
        }
        self.misses += 1;
        // A plain k-nearest search: bounding it by what the candidates give was
        // measured slower, since the bound is loose and a radius search then
        // visits every sample inside it.
        memory.index().nearest(query, fetch, &mut self.scratch);
        self.centre.clear();
        self.centre.extend_from_slice(query);
        self.stored_at = n;
        self.valid = true;
        self.candidates.clear();
        self.candidates.extend(self.scratch.iter().map(|c| c.id));
        self.radius = if self.scratch.len() < fetch { f64::INFINITY } else { self.scratch[fetch - 1].dist2.sqrt() };
        out.clear();
        out.extend(self.scratch.iter().take(k).copied());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::IndexKind;
    use rand::{Rng as _, SeedableRng};

    /// Random walks from the origin, like the arm's trajectories from rest,
    /// queried online and then along the stored paths: the cursor answers as
    /// the index does, and mostly from its cache.
    #[test]
    fn agrees_with_the_index_on_walks_from_rest() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(21);
        let mut memory = Memory::new(IndexKind::KdTree, dims, 1, 1);
        let mut cursor = NeighbourCursor::new();
        let mut walk = vec![0.0; dims];
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let ids = |v: &[Neighbour]| v.iter().map(|n| n.id).collect::<Vec<_>>();
        for t in 0..6000 {
            if t % 300 == 0 {
                walk.fill(0.0);
            }
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
            memory.push(&walk, &[0.0], &[0.0]);
            let q: Vec<f64> = walk.iter().map(|x| x + rng.random_range(-0.003..0.003)).collect();
            memory.nearest(&q, 20, &mut want);
            cursor.nearest(&memory, &q, 20, &mut got);
            assert_eq!(ids(&got), ids(&want), "online query {t}");
        }
        let mut frozen = NeighbourCursor::new();
        for start in (0..6000).step_by(97) {
            for j in start..(start + 40).min(6000) {
                let q = memory.key(j).to_vec();
                memory.nearest(&q, 20, &mut want);
                frozen.nearest(&memory, &q, 20, &mut got);
                assert_eq!(ids(&got), ids(&want), "frozen query {j}");
            }
        }
        assert!(cursor.hits > cursor.misses, "{} hits, {} misses", cursor.hits, cursor.misses);
    }
}
