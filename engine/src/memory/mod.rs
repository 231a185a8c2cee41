//! The learner's memory: every (key, command, outcome) it experienced, and a
//! nearest-neighbour index over the keys. For the arm a sample is one
//! micro-action (θ, Δθ, Δx); for the episodic arm one posture and its hand.
//!
//! The memory is all the learner knows of its body: Jacobians and inverse
//! models are computed from it, never from the body's own model.

pub mod index;
pub mod kd_tree;

mod blocks;
mod cursor;
mod raw;
mod saved;

use serde::{Deserialize, Serialize};

use kd_tree::KdTree;

pub use cursor::NeighbourCursor;
pub use index::{AnyIndex, Approximation, IndexKind, Neighbour, NeighbourIndex, SearchOrder, SearchWork};

/// Sample store with a nearest-neighbour index over the keys. It keeps every
/// sample, or with a capacity the latest `capacity`: once full, each new
/// sample takes the slot of the oldest, so sample ids are slots and stay
/// below the capacity.
#[derive(Serialize, Deserialize)]
#[serde(try_from = "saved::Saved")]
pub struct Memory {
    key_dims: usize,
    command_dims: usize,
    outcome_dims: usize,
    #[serde(serialize_with = "saved::index")]
    index: AnyIndex,
    kind: IndexKind,
    /// Most samples held (`usize::MAX`: no limit).
    capacity: usize,
    /// Samples ever stored; the next one goes to slot `stored % capacity`.
    stored: u64,
    #[serde(serialize_with = "raw::serialize")]
    keys: Vec<f64>,
    #[serde(serialize_with = "raw::serialize")]
    commands: Vec<f64>,
    #[serde(serialize_with = "raw::serialize")]
    outcomes: Vec<f64>,
    /// The work of the indexes that [`Self::rebuild_index`] and
    /// [`Self::thaw`] let go.
    past_work: SearchWork,
    /// Copies of the k-d tree as it was when the memory held `.0` samples
    /// (see [`Self::freeze`]).
    #[serde(serialize_with = "saved::frozen")]
    frozen: Vec<(usize, KdTree)>,
}

impl std::fmt::Debug for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Memory").field("len", &self.len()).field("key_dims", &self.key_dims).finish()
    }
}

impl Memory {
    /// A memory that keeps every sample.
    pub fn new(kind: IndexKind, key_dims: usize, command_dims: usize, outcome_dims: usize) -> Self {
        Self::with_capacity(kind, key_dims, command_dims, outcome_dims, 0)
    }

    /// A memory that keeps the latest `capacity` samples (0: every sample).
    ///
    /// # Panics
    /// With a capacity and [`IndexKind::KdtreeCrate`], which cannot move a
    /// point (config validation refuses the pair).
    pub fn with_capacity(kind: IndexKind, key_dims: usize, command_dims: usize, outcome_dims: usize, capacity: usize) -> Self {
        assert!(capacity == 0 || kind != IndexKind::KdtreeCrate, "a bounded memory needs the kd-tree or brute-force index");
        Self {
            key_dims,
            command_dims,
            outcome_dims,
            index: AnyIndex::new(kind, key_dims),
            kind,
            capacity: if capacity == 0 { usize::MAX } else { capacity },
            stored: 0,
            keys: Vec::new(),
            commands: Vec::new(),
            outcomes: Vec::new(),
            past_work: SearchWork::default(),
            frozen: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn key_dims(&self) -> usize {
        self.key_dims
    }

    /// Samples ever stored, including those a full memory has let go.
    pub fn stored(&self) -> u64 {
        self.stored
    }

    /// Stores one sample; a full memory lets its oldest go to make room.
    pub fn push(&mut self, key: &[f64], command: &[f64], outcome: &[f64]) {
        debug_assert_eq!((key.len(), command.len(), outcome.len()), (self.key_dims, self.command_dims, self.outcome_dims));
        let n = self.len();
        if n < self.capacity {
            self.index.insert(key);
            self.keys.extend_from_slice(key);
            self.commands.extend_from_slice(command);
            self.outcomes.extend_from_slice(outcome);
        } else {
            // The slot of the oldest sample: slots fill in order, then are
            // taken over in the same order.
            let slot = (self.stored % n as u64) as usize;
            let (k, c, o) = (self.key_dims, self.command_dims, self.outcome_dims);
            self.index.replace(slot, &self.keys[slot * k..(slot + 1) * k], key);
            self.keys[slot * k..(slot + 1) * k].copy_from_slice(key);
            self.commands[slot * c..(slot + 1) * c].copy_from_slice(command);
            self.outcomes[slot * o..(slot + 1) * o].copy_from_slice(outcome);
            if slot == n - 1 {
                self.rebuild_index();
            }
        }
        self.stored += 1;
    }

    /// Builds the index afresh from the samples held, in slot order (so ids
    /// stay slots). A bounded memory does so each time it has replaced all
    /// its samples: moved points leave the k-d tree's cells cut for samples
    /// long gone, and its searches then slow as they visit them (measured:
    /// docs/results/performance.md). It costs one insertion per sample stored.
    fn rebuild_index(&mut self) {
        self.past_work = self.past_work + self.index.work();
        self.index = AnyIndex::new(self.kind, self.key_dims);
        for key in self.keys.chunks_exact(self.key_dims) {
            self.index.insert(key);
        }
    }

    /// The work of every search of this memory so far ([`NeighbourIndex::work`]).
    pub fn search_work(&self) -> SearchWork {
        self.past_work + self.index.work()
    }

    /// The k samples whose keys are nearest to `key`, nearest first.
    pub fn nearest(&self, key: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        self.index.nearest(key, k, out);
    }

    /// [`Self::nearest`], within the `approximation` where the index can be
    /// approximate (see [`Approximation`]), and faster when
    /// `hints` holds k distinct samples near `key` (the neighbours of a nearby
    /// earlier query, say): the farthest of them bounds the search.
    pub fn nearest_hinted(&self, key: &[f64], k: usize, approximation: Approximation, hints: &[Neighbour], out: &mut Vec<Neighbour>) {
        self.nearest_hinted_below(key, k, usize::MAX, approximation, hints, out);
    }

    /// [`Self::nearest_hinted`] among the samples of ids below `below` only
    /// (see [`NeighbourIndex::nearest_below`]); `hints` must be among them.
    pub fn nearest_hinted_below(&self, key: &[f64], k: usize, below: usize, approximation: Approximation, hints: &[Neighbour], out: &mut Vec<Neighbour>) {
        let bound =
            if k > 0 && hints.len() >= k { hints[..k].iter().map(|h| crate::space::distance2(self.key(h.id), key)).fold(0.0, f64::max) } else { f64::INFINITY };
        // A frozen copy first, even when nothing was learnt since: it is the
        // same tree, packed for reading ([`KdTree::frozen`]).
        if let Some((_, tree)) = self.frozen.iter().find(|(n, _)| *n == below) {
            tree.nearest_within(key, k, bound, approximation, out);
        } else if below >= self.len() {
            self.index.nearest_within(key, k, bound, approximation, out);
        } else {
            self.index.nearest_below(key, k, below, bound, approximation, out);
        }
    }

    /// Keeps a copy of the k-d tree as it is now, for searches among the
    /// samples held now ([`Self::nearest_hinted_below`] with `below` =
    /// [`Self::len`]) to read the cells and leaves of now, and so give the
    /// answer of now even when approximate; until [`Self::thaw`]. Only for
    /// a memory that keeps every sample and uses the k-d tree: the other
    /// indexes are exact, and answer the same among the first samples.
    ///
    /// The copy shares the tree's storage ([`KdTree::copy`]): it costs a
    /// pointer per block of nodes, leaves or boxes, and a block for each
    /// that later samples write to (the tree copies it first). For the arm
    /// at 2 000 000 samples that was 0.1 ms, and up to 31 MB of blocks by
    /// the end of the round it was taken in, where copying the whole tree
    /// (400 MB) took 0.2–0.6 s. Its first search packs it for reading
    /// ([`KdTree::frozen`]): a second copy of the points, laid out for the
    /// many searches of an evaluation.
    pub fn freeze(&mut self) {
        if let (true, AnyIndex::KdTree(tree)) = (self.keeps_all(), &self.index) {
            self.frozen.push((self.len(), tree.frozen()));
        }
    }

    /// Lets go the copy [`Self::freeze`] kept at `len` samples, if any. It is
    /// dropped on a pool thread: the blocks it shares with the tree cost a
    /// decrement each, but those it alone holds (each one the tree wrote to
    /// since) are freed leaf by leaf, which the caller need not wait for.
    pub fn thaw(&mut self, len: usize) {
        if let Some(i) = self.frozen.iter().position(|(n, _)| *n == len) {
            let (_, tree) = self.frozen.remove(i);
            self.past_work = self.past_work + tree.work();
            rayon::spawn(move || drop(tree));
        }
    }

    /// Whether the memory keeps every sample (no capacity): then sample ids
    /// are insertion order, and the samples of ids below n are the memory as
    /// it was when it held n.
    pub fn keeps_all(&self) -> bool {
        self.capacity == usize::MAX
    }

    /// Whether every sample stored so far is still held, under the id it
    /// was stored with (ids are insertion order until a full memory lets
    /// its oldest sample go).
    pub fn holds_every_sample(&self) -> bool {
        self.stored == self.len() as u64
    }

    /// The same answer as [`Self::nearest`], through a caller's cursor that
    /// remembers the neighbourhood of its previous query (see [`NeighbourCursor`]).
    pub fn nearest_with(&self, cursor: &mut NeighbourCursor, key: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        cursor.nearest(self, key, k, out);
    }

    pub(crate) fn index(&self) -> &dyn NeighbourIndex {
        &self.index
    }

    pub fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.key_dims..(i + 1) * self.key_dims]
    }

    pub fn command(&self, i: usize) -> &[f64] {
        &self.commands[i * self.command_dims..(i + 1) * self.command_dims]
    }

    pub fn outcome(&self, i: usize) -> &[f64] {
        &self.outcomes[i * self.outcome_dims..(i + 1) * self.outcome_dims]
    }

    /// Approximate heap bytes held (samples and index, and what copies of
    /// the index do not share with it), for benchmarks.
    pub fn heap_bytes(&self) -> usize {
        let frozen: usize = self.frozen.iter().map(|(_, t)| t.unshared_heap_bytes()).sum();
        8 * (self.keys.capacity() + self.commands.capacity() + self.outcomes.capacity()) + self.index.heap_bytes() + frozen
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng as _, SeedableRng};

    /// A memory that froze its tree, learned on and was saved: read back,
    /// its copy answers as the copy did, ε-approximate and capped, and
    /// shares with the tree the blocks it shared before it was written.
    #[test]
    fn a_frozen_copy_is_read_back_sharing_the_tree() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(3);
        let mut memory = Memory::new(IndexKind::KdTree, dims, 1, 1);
        let mut walk = vec![0.0; dims];
        let mut push = |memory: &mut Memory, rng: &mut crate::Rng, t: usize| {
            if t.is_multiple_of(300) {
                walk.fill(0.0);
            }
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
            memory.push(&walk, &[0.0], &[0.0]);
        };
        (0..100_000).for_each(|t| push(&mut memory, &mut rng, t));
        memory.freeze();
        (100_000..100_010).for_each(|t| push(&mut memory, &mut rng, t));
        let search = Approximation { epsilon: 1.0, max_leaves: 8, order: SearchOrder::BestFirst };
        let queries: Vec<Vec<f64>> = (0..100).map(|_| (0..dims).map(|_| rng.random_range(-0.1..0.1)).collect()).collect();
        let answers = |m: &Memory| {
            let mut out = Vec::new();
            queries
                .iter()
                .map(|q| {
                    m.nearest_hinted_below(q, 20, 100_000, search, &[], &mut out);
                    out.clone()
                })
                .collect::<Vec<_>>()
        };
        let own = |m: &Memory| m.frozen[0].1.unshared_heap_bytes();
        // Before its first search packs it (a second copy of its points).
        let (shared, whole) = (own(&memory), memory.frozen[0].1.heap_bytes());
        assert!(shared < whole / 2, "{shared} of {whole}");
        let back: Memory = postcard::from_bytes(&postcard::to_allocvec(&memory).expect("writes")).expect("reads");
        assert_eq!(answers(&back), answers(&memory));
        // Read back, vectors hold no spare capacity: a copy that shares the
        // same blocks holds no more bytes of its own.
        assert!(own(&back) <= own(&memory), "{} against {}", own(&back), own(&memory));
    }

    /// A memory bounded to 1 000 samples, fed 5 000 along random walks from
    /// the origin: it holds the latest 1 000, each in the slot of the one it
    /// replaced, and every index answers over them as a linear scan of those
    /// 1 000 does (the k-d tree moving points between its leaves, the cursor
    /// refetching once samples are let go).
    #[test]
    fn a_bounded_memory_keeps_the_latest_samples() {
        let (dims, capacity, total) = (15, 1000, 5000);
        let mut rng = crate::Rng::seed_from_u64(8);
        let mut memories = [IndexKind::KdTree, IndexKind::BruteForce].map(|k| Memory::with_capacity(k, dims, 1, 2, capacity));
        let mut all: Vec<Vec<f64>> = Vec::new();
        let mut walk = vec![0.0; dims];
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let mut cursor = NeighbourCursor::new();
        for t in 0..total {
            if t % 300 == 0 {
                walk.fill(0.0);
            }
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
            for m in &mut memories {
                m.push(&walk, &[t as f64], &[t as f64, -(t as f64)]);
            }
            all.push(walk.clone());
            if t % 13 != 0 {
                continue;
            }
            let q: Vec<f64> = walk.iter().map(|x| x + rng.random_range(-0.003..0.003)).collect();
            // What a memory of the latest `capacity` samples must answer, by sample time.
            let first = all.len().saturating_sub(capacity);
            let mut scan: Vec<(f64, usize)> = (first..all.len()).map(|s| (crate::space::distance2(&all[s], &q), s)).collect();
            scan.sort_by(|a, b| a.0.total_cmp(&b.0));
            for m in &memories {
                m.nearest(&q, 20, &mut got);
                let times: Vec<usize> = got.iter().map(|n| m.command(n.id)[0] as usize).collect();
                want.clear();
                want.extend(scan.iter().take(20).map(|&(_, s)| s));
                assert_eq!(times, want, "step {t}");
            }
            memories[0].nearest_with(&mut cursor, &q, 20, &mut got);
            let times: Vec<usize> = got.iter().map(|n| memories[0].command(n.id)[0] as usize).collect();
            assert_eq!(times, want, "cursor, step {t}");
        }
        for m in &memories {
            assert_eq!((m.len(), m.stored()), (capacity, total as u64));
            for slot in 0..capacity {
                // Slots were filled in order, then taken over in the same order.
                let t = m.command(slot)[0] as usize;
                assert_eq!(t % capacity, slot);
                assert!(t >= total - capacity);
                assert_eq!((m.key(slot), m.outcome(slot)), (all[t].as_slice(), [t as f64, -(t as f64)].as_slice()));
            }
        }
    }
}
