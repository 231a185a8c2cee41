//! A memory as a run's snapshot saves it (see [`crate::run::Run::snapshot`]):
//! without the copies of its keys that its index holds, and its samples as
//! byte strings ([`super::raw`]). The k-d tree's
//! leaves keep only their ids and get their points back from the keys; a
//! linear scan's points are the keys themselves. The copies of the tree a
//! memory keeps ([`Memory::freeze`]) are written whole, and read back
//! sharing with the tree the blocks they hold alike, as they did.

use serde::{Deserialize, Serialize, Serializer};

use super::Memory;
use super::index::{AnyIndex, BruteForce, DynKdTree, IndexKind, NeighbourIndex, SearchWork};
use super::kd_tree::{KdTree, Skeleton, SkeletonRef};

/// How [`Memory`] writes its frozen copies of the k-d tree.
pub(super) fn frozen<S: Serializer>(frozen: &[(usize, KdTree)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(frozen.iter().map(|(n, t)| (n, t.skeleton())))
}

/// How [`Memory`] writes its index.
pub(super) fn index<S: Serializer>(index: &AnyIndex, s: S) -> Result<S::Ok, S::Error> {
    match index {
        AnyIndex::KdTree(t) => IndexRef::KdTree(t.skeleton()).serialize(s),
        AnyIndex::KdtreeCrate(t) => IndexRef::KdtreeCrate(t).serialize(s),
        AnyIndex::BruteForce(_) => IndexRef::BruteForce.serialize(s),
    }
}

/// The index as written ...
#[derive(Serialize)]
enum IndexRef<'a> {
    KdTree(SkeletonRef<'a>),
    KdtreeCrate(&'a DynKdTree),
    BruteForce,
}

/// ... and as read back: the same variants, in the same order.
#[derive(Deserialize)]
enum Index {
    KdTree(Skeleton),
    KdtreeCrate(DynKdTree),
    BruteForce,
}

/// [`Memory`]'s fields, in their order, with the index as written.
#[derive(Deserialize)]
pub(super) struct Saved {
    key_dims: usize,
    command_dims: usize,
    outcome_dims: usize,
    index: Index,
    kind: IndexKind,
    capacity: usize,
    stored: u64,
    #[serde(deserialize_with = "super::raw::deserialize")]
    keys: Vec<f64>,
    #[serde(deserialize_with = "super::raw::deserialize")]
    commands: Vec<f64>,
    #[serde(deserialize_with = "super::raw::deserialize")]
    outcomes: Vec<f64>,
    past_work: SearchWork,
    frozen: Vec<(usize, Skeleton)>,
}

impl TryFrom<Saved> for Memory {
    type Error = String;

    fn try_from(m: Saved) -> Result<Self, String> {
        if m.key_dims == 0 || !m.keys.len().is_multiple_of(m.key_dims) {
            return Err("a memory's keys do not fill its dimensions".into());
        }
        let n = m.keys.len() / m.key_dims;
        if m.commands.len() != n * m.command_dims || m.outcomes.len() != n * m.outcome_dims || n > m.capacity {
            return Err(format!("a memory of {n} keys has other commands or outcomes, or more than its capacity"));
        }
        let index = match (m.index, m.kind) {
            (Index::KdTree(s), IndexKind::KdTree) => AnyIndex::KdTree(KdTree::from_skeleton(s, m.key_dims, &m.keys)?),
            (Index::KdtreeCrate(t), IndexKind::KdtreeCrate) => AnyIndex::KdtreeCrate(t),
            (Index::BruteForce, IndexKind::BruteForce) => AnyIndex::BruteForce(BruteForce::from_points(m.key_dims, m.keys.clone())),
            _ => return Err("a memory's index is not of its kind".into()),
        };
        if index.len() != n {
            return Err(format!("a memory of {n} keys has an index of {}", index.len()));
        }
        let mut frozen = Vec::with_capacity(m.frozen.len());
        for (len, s) in m.frozen {
            if len > n {
                return Err(format!("a copy of the k-d tree at {len} samples, of {n}"));
            }
            let mut tree = KdTree::from_skeleton(s, m.key_dims, &m.keys[..len * m.key_dims])?;
            if let AnyIndex::KdTree(now) = &index {
                tree.share_with(now);
            }
            frozen.push((len, tree.packing()));
        }
        Ok(Memory {
            key_dims: m.key_dims,
            command_dims: m.command_dims,
            outcome_dims: m.outcome_dims,
            index,
            kind: m.kind,
            capacity: m.capacity,
            stored: m.stored,
            keys: m.keys,
            commands: m.commands,
            outcomes: m.outcomes,
            past_work: m.past_work,
            frozen,
        })
    }
}
