//! Long runs of numbers written as one byte string each, little-endian.
//! Postcard writes a `Vec<f64>` element by element, and reading the keys of
//! 2 000 000 samples back one serde call per number was most of a restore;
//! a byte string is read in one pass over the snapshot's own bytes (and, on
//! a little-endian machine, written straight from memory).

use std::borrow::Cow;
use std::marker::PhantomData;

use rayon::prelude::*;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, Serializer};

/// Numbers read back on every core past this many.
const PARALLEL_FROM: usize = 1 << 20;

/// A number that is written as its `SIZE` little-endian bytes.
pub(super) trait Raw: bytemuck::Pod + Send + Sync {
    const SIZE: usize;
    fn from_le(bytes: &[u8]) -> Self;
    fn to_le(self, out: &mut Vec<u8>);
}

impl Raw for f64 {
    const SIZE: usize = 8;
    fn from_le(bytes: &[u8]) -> Self {
        f64::from_le_bytes(bytes.try_into().expect("8 bytes"))
    }
    fn to_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Raw for u32 {
    const SIZE: usize = 4;
    fn from_le(bytes: &[u8]) -> Self {
        u32::from_le_bytes(bytes.try_into().expect("4 bytes"))
    }
    fn to_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

/// The little-endian bytes of `values`: their memory where that is what it is.
fn le_bytes<T: Raw>(values: &[T]) -> Cow<'_, [u8]> {
    if cfg!(target_endian = "little") {
        Cow::Borrowed(bytemuck::cast_slice(values))
    } else {
        let mut out = Vec::with_capacity(values.len() * T::SIZE);
        values.iter().for_each(|v| v.to_le(&mut out));
        Cow::Owned(out)
    }
}

/// `values` as one byte string.
pub(super) fn serialize<T: Raw, S: Serializer>(values: &[T], s: S) -> Result<S::Ok, S::Error> {
    s.serialize_bytes(&le_bytes(values))
}

/// Parts of one sequence of numbers as a sequence of byte strings, read
/// back as the one sequence by [`deserialize_parts`] (for storage that is
/// not one slice, as the k-d tree's blocks).
pub(super) fn serialize_parts<'a, T: Raw, S: Serializer>(parts: impl ExactSizeIterator<Item = &'a [T]>, s: S) -> Result<S::Ok, S::Error> {
    struct Bytes<'b>(&'b [u8]);
    impl serde::Serialize for Bytes<'_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_bytes(self.0)
        }
    }
    let mut seq = s.serialize_seq(Some(parts.len()))?;
    for part in parts {
        seq.serialize_element(&Bytes(&le_bytes(part)))?;
    }
    seq.end()
}

/// What [`serialize`] wrote.
pub(super) fn deserialize<'de, T: Raw, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    d.deserialize_bytes(Numbers(PhantomData))
}

/// What [`serialize_parts`] wrote, as one `Vec`.
pub(super) fn deserialize_parts<'de, T: Raw, D: Deserializer<'de>>(d: D) -> Result<Vec<T>, D::Error> {
    struct Parts<T>(PhantomData<T>);
    impl<'de, T: Raw> Visitor<'de> for Parts<T> {
        type Value = Vec<T>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a sequence of byte strings of numbers")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
            let mut all = Vec::new();
            while let Some(part) = seq.next_element_seed(NumbersSeed(&mut all))? {
                let () = part;
            }
            Ok(all)
        }
    }
    d.deserialize_seq(Parts(PhantomData))
}

/// Reads a byte string of numbers into a new `Vec`.
struct Numbers<T>(PhantomData<T>);

impl<T: Raw> Visitor<'_> for Numbers<T> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a byte string of {}-byte numbers", T::SIZE)
    }
    fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<Vec<T>, E> {
        let mut out = Vec::new();
        append(bytes, &mut out)?;
        Ok(out)
    }
}

/// Reads a byte string of numbers onto the end of a `Vec`.
struct NumbersSeed<'a, T>(&'a mut Vec<T>);

impl<'de, T: Raw> de::DeserializeSeed<'de> for NumbersSeed<'_, T> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_bytes(self)
    }
}

impl<T: Raw> Visitor<'_> for NumbersSeed<'_, T> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a byte string of {}-byte numbers", T::SIZE)
    }
    fn visit_bytes<E: de::Error>(self, bytes: &[u8]) -> Result<(), E> {
        append(bytes, self.0)
    }
}

fn append<T: Raw, E: de::Error>(bytes: &[u8], out: &mut Vec<T>) -> Result<(), E> {
    if !bytes.len().is_multiple_of(T::SIZE) {
        return Err(E::custom(format!("{} bytes are not a whole number of {}-byte numbers", bytes.len(), T::SIZE)));
    }
    let n = bytes.len() / T::SIZE;
    if n < PARALLEL_FROM {
        out.reserve_exact(n);
        out.extend(bytes.chunks_exact(T::SIZE).map(T::from_le));
    } else {
        // Filling fresh pages is most of the cost; the cores share it.
        let mut part = Vec::new();
        bytes.par_chunks_exact(T::SIZE).map(T::from_le).collect_into_vec(&mut part);
        if out.is_empty() {
            *out = part;
        } else {
            out.append(&mut part);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Serialize, Deserialize, PartialEq, Debug)]
    struct Both {
        #[serde(serialize_with = "super::serialize", deserialize_with = "super::deserialize")]
        floats: Vec<f64>,
        #[serde(serialize_with = "super::serialize", deserialize_with = "super::deserialize")]
        ids: Vec<u32>,
        tail: u8,
    }

    /// Bit for bit back, NaNs, signed zeros and subnormals included, and the
    /// bytes are the numbers' little-endian bytes after postcard's length.
    #[test]
    fn numbers_come_back_bit_for_bit() {
        let floats = vec![0.0, -0.0, 1.5, f64::NAN, f64::MIN_POSITIVE / 4.0, f64::INFINITY, -1e308];
        let both = Both { floats: floats.clone(), ids: vec![0, 7, u32::MAX], tail: 9 };
        let bytes = postcard::to_allocvec(&both).expect("writes");
        assert_eq!(bytes[0] as usize, 7 * 8);
        assert_eq!(&bytes[1..9], &0.0f64.to_le_bytes());
        assert_eq!(&bytes[17..25], &1.5f64.to_le_bytes());
        let back: Both = postcard::from_bytes(&bytes).expect("reads");
        assert_eq!(back.floats.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), floats.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
        assert_eq!((back.ids, back.tail), (vec![0, 7, u32::MAX], 9));
    }

    #[derive(Serialize)]
    struct Parts(#[serde(serialize_with = "parts")] Vec<Vec<f64>>);
    fn parts<S: serde::Serializer>(p: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
        super::serialize_parts(p.iter().map(Vec::as_slice), s)
    }
    #[derive(Deserialize)]
    struct Joined(#[serde(deserialize_with = "super::deserialize_parts")] Vec<f64>);

    /// Parts are read back as one sequence, in order, empty parts included.
    #[test]
    fn parts_are_read_back_joined() {
        let bytes = postcard::to_allocvec(&Parts(vec![vec![1.0, 2.0], vec![], vec![3.0]])).expect("writes");
        let Joined(all) = postcard::from_bytes(&bytes).expect("reads");
        assert_eq!(all, [1.0, 2.0, 3.0]);
    }

    /// A byte string that is not a whole number of numbers is refused.
    #[test]
    fn a_cut_number_is_refused() {
        #[derive(Deserialize, Debug)]
        struct Ids(#[serde(deserialize_with = "super::deserialize")] Vec<u32>);
        assert_eq!(postcard::from_bytes::<Ids>(&[4, 1, 0, 0, 0]).expect("4 bytes").0, [1]);
        assert!(postcard::from_bytes::<Ids>(&[3, 1, 0, 0]).is_err());
    }
}
