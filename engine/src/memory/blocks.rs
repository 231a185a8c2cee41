//! Copy-on-write storage for the k-d tree's nodes, leaves and boxes: a copy
//! of the tree (which a memory keeps while an evaluation reads the tree of
//! an earlier step, [`super::Memory::freeze`]) costs one pointer per block,
//! not the whole tree, and a write after it copies only the block it lands in.

use std::sync::Arc;

use serde::ser::{Serialize, SerializeSeq, Serializer};

/// Rows of `width` elements (a node, a leaf, a box of `2 · dims`
/// coordinates), `ROWS` rows to a block, each block behind an `Arc`. A
/// clone shares every block; a write first copies its block if a clone
/// still holds it. A block is allocated whole, its rows not yet held set to
/// `fill`, so that its elements follow the `Arc`'s counts: a row is read
/// with one more load than from a `Vec`, from the table of blocks, which is
/// small enough to stay in cache.
#[derive(Clone, Debug)]
pub(super) struct Blocks<T, const ROWS: usize> {
    width: usize,
    rows: usize,
    fill: T,
    /// `ROWS · width` elements each.
    blocks: Vec<Arc<[T]>>,
}

impl<T: Clone, const ROWS: usize> Blocks<T, ROWS> {
    pub(super) fn new(width: usize, fill: T) -> Self {
        assert!(width > 0, "rows of at least one element");
        Self { width, rows: 0, fill, blocks: Vec::new() }
    }

    /// Rows of `width` elements from `flat`, their concatenation.
    pub(super) fn from_vec(width: usize, flat: Vec<T>, fill: T) -> Self {
        assert!(width > 0 && flat.len().is_multiple_of(width), "whole rows");
        let rows = flat.len() / width;
        let mut flat = flat.into_iter();
        let blocks = (0..rows.div_ceil(ROWS))
            .map(|_| {
                let mut block: Vec<T> = flat.by_ref().take(ROWS * width).collect();
                block.resize(ROWS * width, fill.clone());
                Arc::from(block)
            })
            .collect();
        Self { width, rows, fill, blocks }
    }

    /// Rows held.
    pub(super) fn len(&self) -> usize {
        self.rows
    }

    #[inline]
    pub(super) fn row(&self, i: usize) -> &[T] {
        debug_assert!(i < self.rows);
        let at = (i % ROWS) * self.width;
        &self.blocks[i / ROWS][at..at + self.width]
    }

    #[inline]
    pub(super) fn row_mut(&mut self, i: usize) -> &mut [T] {
        debug_assert!(i < self.rows);
        let at = (i % ROWS) * self.width;
        &mut Arc::make_mut(&mut self.blocks[i / ROWS])[at..at + self.width]
    }

    /// The element of row `i`, rows being one element wide.
    #[inline]
    pub(super) fn get_mut(&mut self, i: usize) -> &mut T {
        debug_assert!(self.width == 1 && i < self.rows);
        &mut Arc::make_mut(&mut self.blocks[i / ROWS])[i % ROWS]
    }

    /// Appends a row of `width` elements.
    pub(super) fn push_row(&mut self, row: &[T]) {
        assert_eq!(row.len(), self.width, "a whole row");
        self.grow();
        self.row_mut(self.rows - 1).clone_from_slice(row);
    }

    /// Appends a row of one element.
    pub(super) fn push(&mut self, value: T) {
        self.grow();
        *self.get_mut(self.rows - 1) = value;
    }

    /// One more row, of `fill`.
    fn grow(&mut self) {
        if self.rows.is_multiple_of(ROWS) {
            self.blocks.push(std::iter::repeat_n(self.fill.clone(), ROWS * self.width).collect());
        }
        self.rows += 1;
    }

    /// The elements of block `b` that rows hold.
    fn held(&self, b: usize) -> &[T] {
        &self.blocks[b][..(self.rows - b * ROWS).min(ROWS) * self.width]
    }

    /// The rows held, block by block, each block's as one slice.
    pub(super) fn parts(&self) -> impl ExactSizeIterator<Item = &[T]> {
        (0..self.blocks.len()).map(|b| self.held(b))
    }

    /// Every element, row after row.
    pub(super) fn iter(&self) -> impl Iterator<Item = &T> {
        (0..self.blocks.len()).flat_map(|b| self.held(b))
    }

    /// Bytes of the table of blocks, and of the blocks' elements (`size_of::<T>()`
    /// each, their own heap apart): all of them, or those no clone shares.
    pub(super) fn heap_bytes(&self, unshared_only: bool) -> usize {
        let table = self.blocks.capacity() * size_of::<Arc<[T]>>();
        let held = self.blocks.iter().filter(|b| !unshared_only || Arc::strong_count(b) == 1).count();
        table + held * (2 * size_of::<usize>() + ROWS * self.width * size_of::<T>())
    }

    /// The elements of the blocks no clone shares.
    pub(super) fn unshared(&self) -> impl Iterator<Item = &T> {
        (0..self.blocks.len()).filter(|&b| Arc::strong_count(&self.blocks[b]) == 1).flat_map(|b| self.held(b))
    }

    /// Shares `other`'s block wherever it holds the same rows as this one
    /// (by `same`), so that equal blocks are stored once.
    pub(super) fn share_with(&mut self, other: &Self, same: impl Fn(&T, &T) -> bool) {
        if self.width != other.width {
            return;
        }
        for b in 0..self.blocks.len().min(other.blocks.len()) {
            let (mine, theirs) = (self.held(b), other.held(b));
            // The rows past those held are `fill` in both.
            if mine.len() == theirs.len() && mine.iter().zip(theirs).all(|(x, y)| same(x, y)) && same(&self.fill, &other.fill) {
                self.blocks[b] = Arc::clone(&other.blocks[b]);
            }
        }
    }
}

impl<T, const ROWS: usize> std::ops::Index<usize> for Blocks<T, ROWS> {
    type Output = T;

    /// The element of row `i`, rows being one element wide.
    #[inline]
    fn index(&self, i: usize) -> &T {
        debug_assert!(i < self.rows);
        &self.blocks[i / ROWS][i % ROWS]
    }
}

/// As the `Vec<T>` of all the elements: a sequence of `len · width` of them.
impl<T: Serialize + Clone, const ROWS: usize> Serialize for Blocks<T, ROWS> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.rows * self.width))?;
        for x in self.iter() {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows read back as written, across blocks; a clone keeps its rows when
    /// the original is written to, and shares every block nothing wrote.
    #[test]
    fn a_clone_keeps_its_rows_and_shares_the_others() {
        let mut a: Blocks<u32, 4> = Blocks::new(3, 0);
        for i in 0..10 {
            a.push_row(&[i, i + 100, i + 200]);
        }
        let b = a.clone();
        a.row_mut(5).copy_from_slice(&[7, 7, 7]);
        a.push_row(&[10, 110, 210]);
        for i in 0..10 {
            assert_eq!(b.row(i as usize), [i, i + 100, i + 200]);
            if i != 5 {
                assert_eq!(a.row(i as usize), b.row(i as usize));
            }
        }
        assert_eq!((a.row(5), a.row(10), a.len(), b.len()), (&[7, 7, 7][..], &[10, 110, 210][..], 11, 10));
        // Block 1 (rows 4 to 7) and the last were copied; block 0 is shared.
        let shared = |x: &Blocks<u32, 4>| x.blocks.iter().zip(&b.blocks).map(|(p, q)| Arc::ptr_eq(p, q)).collect::<Vec<_>>();
        assert_eq!(shared(&a), [true, false, false]);
        assert_eq!(b.unshared().count(), 3 * 4 + 3 * 2);
        let mut c = Blocks::<u32, 4>::from_vec(3, b.iter().copied().collect(), 0);
        assert_eq!(c.iter().collect::<Vec<_>>(), b.iter().collect::<Vec<_>>());
        c.share_with(&a, |x, y| x == y);
        assert_eq!(shared(&c), [true, false, false]);
    }

    /// Serialised as the flat `Vec` of its elements, byte for byte.
    #[test]
    fn serialises_as_a_flat_vec() {
        let flat: Vec<f64> = (0..37 * 6).map(|i| f64::from(i) * 0.25 - 3.0).collect();
        let blocks = Blocks::<f64, 8>::from_vec(6, flat.clone(), 0.0);
        assert_eq!(postcard::to_allocvec(&blocks).expect("writes"), postcard::to_allocvec(&flat).expect("writes"));
        let mut one: Blocks<u8, 2> = Blocks::new(1, 0);
        (0..5).for_each(|i| one.push(i));
        assert_eq!((one[3], postcard::to_allocvec(&one).expect("writes")), (3, postcard::to_allocvec(&vec![0u8, 1, 2, 3, 4]).expect("writes")));
    }
}
