//! Exact welding: STL and glTF store a vertex per triangle corner (or per primitive), so
//! vertices that coincide must be merged before the mesh has any connectivity.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};
use std::sync::atomic::{AtomicU32, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use super::scan::starts;
use super::{LoadError, Location, error, mesh_error};
use crate::mesh::topology::bucket_by;
use crate::mesh::{Mesh, MeshError, distinct_count};

/// Positions per hash partition: each partition's map stays within a core's cache.
const PARTITION: usize = 4096;

/// What welding a facet soup did: vertices merged away, and collapsed facets dropped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Welded {
    pub merged: usize,
    pub dropped: usize,
}

/// The mesh of the facets `offsets`/`corners` (indices into `positions`) once coincident
/// positions are welded. A facet left with fewer than 3 distinct vertices is dropped if `drop`,
/// and otherwise an error at `face_at` that says so (marked as one that dropping would avoid).
/// A polygon facet with two consecutive corners welded but three distinct vertices left is
/// kept either way, collapsed as [`Mesh::from_flat`] collapses any face.
pub(crate) fn weld_facets(
    positions: &[DVec3],
    mut offsets: Vec<u32>,
    mut corners: Vec<u32>,
    drop: bool,
    path: &std::path::Path,
    face_at: impl Fn(usize) -> Option<Location>,
) -> Result<(Mesh, Welded), LoadError> {
    let (welded, merged) = weld_exact(positions, &mut corners);
    let mut dropped = 0;
    if drop {
        let collapsed =
            |f: usize| distinct_count(&corners[offsets[f] as usize..offsets[f + 1] as usize]) < 3;
        let faces = offsets.len() - 1;
        let keep: Vec<bool> = (0..faces).into_par_iter().map(|f| !collapsed(f)).collect();
        dropped = keep.iter().filter(|k| !**k).count();
        if dropped > 0 {
            let (mut kept_offsets, mut kept) = (vec![0u32], Vec::with_capacity(corners.len()));
            for f in (0..faces).filter(|&f| keep[f]) {
                kept.extend_from_slice(&corners[offsets[f] as usize..offsets[f + 1] as usize]);
                kept_offsets.push(kept.len() as u32);
            }
            (offsets, corners) = (kept_offsets, kept);
        }
    }
    let mesh = Mesh::from_flat(welded, offsets, corners).map_err(|e| match e {
        MeshError::TooFewVertices { face } => {
            let location = face_at(face);
            let which = match location {
                Some(_) => "facet".to_string(),
                None => format!("triangle {face} (0-based)"),
            };
            let reason = format!(
                "{which} has two corners at the same position (a zero-area sliver), so welding \
                 leaves it fewer than 3 distinct vertices"
            );
            LoadError {
                collapsed_facet: true,
                ..error(path, location, reason)
            }
        }
        _ => mesh_error(path, e, &face_at, |_| None),
    })?;
    Ok((mesh, Welded { merged, dropped }))
}

/// Merges vertices whose positions are bit-identical (with -0.0 taken as 0.0), keeping the
/// first occurrence's order, and renumbers `indices` accordingly. Returns the merged positions
/// and how many vertices were merged away. An index that is out of range for `positions`
/// becomes `u32::MAX`, which [`crate::mesh::Mesh::from_flat`] then reports.
///
/// In parallel: positions are grouped by a hash of their bits into partitions (equal positions
/// always share one), each partition finds the first occurrence of each of its positions with a
/// map of its own, and the survivors are numbered in file order by a prefix count.
pub fn weld_exact(positions: &[DVec3], indices: &mut [u32]) -> (Vec<DVec3>, usize) {
    // STL and glTF store f32: their positions' bits fit keys half the size, which halves the
    // memory the partitions move.
    let single = positions
        .par_iter()
        .with_min_len(1 << 14)
        .all(|p| p.as_vec3().as_dvec3() == *p);
    let first = if single {
        first_occurrences(positions, |p| {
            (p + DVec3::ZERO).as_vec3().to_array().map(f32::to_bits)
        })
    } else {
        first_occurrences(positions, |p| {
            (p + DVec3::ZERO).to_array().map(f64::to_bits)
        })
    };
    let n = positions.len();
    let new_id = number_survivors(&first);
    let unique: Vec<DVec3> = (0..n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .filter(|&i| first[i] == i as u32)
        .map(|i| positions[i] + DVec3::ZERO)
        .collect();
    indices.par_iter_mut().with_min_len(1 << 14).for_each(|i| {
        *i = first
            .get(*i as usize)
            .map_or(u32::MAX, |&f| new_id[f as usize]);
    });
    let merged = n - unique.len();
    (unique, merged)
}

/// For each position, the index of the first one with the same `key` (adding 0.0 in the key
/// turns -0.0 into 0.0 and leaves every other value as it is).
fn first_occurrences<K>(positions: &[DVec3], key: impl Fn(DVec3) -> K + Sync) -> Vec<u32>
where
    K: Copy + Eq + Hash + Send + Sync,
{
    let n = positions.len();
    let parts = n.div_ceil(PARTITION).next_power_of_two();
    let part: Vec<u32> = positions
        .par_iter()
        .with_min_len(1 << 14)
        .map(|p| partition(hash(key(*p)), parts))
        .collect();
    // Grouping is stable, so each partition lists its positions in increasing order and the
    // first one a map sees of each key is its first occurrence in the file.
    let (start, order) = bucket_by(&part, parts);
    drop(part);
    let first: Vec<AtomicU32> = (0..n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|_| AtomicU32::new(0))
        .collect();
    // The keys in partition order, gathered in one pass: the maps then read them in sequence,
    // and the scattered reads overlap here rather than stall each insertion.
    let grouped: Vec<K> = order
        .par_iter()
        .with_min_len(1 << 14)
        .map(|&i| key(positions[i as usize]))
        .collect();
    start.par_windows(2).for_each(|w| {
        let range = w[0] as usize..w[1] as usize;
        let mut seen: HashMap<K, u32, BuildHasherDefault<KeyHasher>> =
            HashMap::with_capacity_and_hasher(range.len(), Default::default());
        for (&i, &k) in order[range.clone()].iter().zip(&grouped[range]) {
            let f = *seen.entry(k).or_insert(i);
            first[i as usize].store(f, Ordering::Relaxed);
        }
    });
    first.into_iter().map(AtomicU32::into_inner).collect()
}

/// For each position that is its own first occurrence, its index among those (in order); the
/// entries of the others are not used.
fn number_survivors(first: &[u32]) -> Vec<u32> {
    const BLOCK: usize = 1 << 16;
    let counts: Vec<u32> = first
        .par_chunks(BLOCK)
        .enumerate()
        .map(|(b, block)| {
            let base = b * BLOCK;
            block
                .iter()
                .enumerate()
                .filter(|&(k, &f)| f as usize == base + k)
                .count() as u32
        })
        .collect();
    let mut ids = vec![0u32; first.len()];
    let starts = starts(counts.iter().map(|&c| c as usize));
    ids.par_chunks_mut(BLOCK)
        .zip(first.par_chunks(BLOCK))
        .zip(starts)
        .enumerate()
        .for_each(|(b, ((out, block), mut id))| {
            let base = b * BLOCK;
            for (k, (slot, &f)) in out.iter_mut().zip(block).enumerate() {
                if f as usize == base + k {
                    *slot = id;
                    id += 1;
                }
            }
        });
    ids
}

#[inline]
fn hash<K: Hash>(key: K) -> u64 {
    let mut h = KeyHasher::default();
    key.hash(&mut h);
    h.finish()
}

/// The partition of a hash, from its middle bits: the maps use the low bits to place a key and
/// the top seven to tag it, which must still vary within a partition.
#[inline]
fn partition(hash: u64, parts: usize) -> u32 {
    ((hash >> 32) as usize & (parts - 1)) as u32
}

/// A fast hasher for coordinate bits (the keys are not attacker-chosen in a way that matters:
/// a slow weld is the worst case). Each word goes through a folded multiply, which spreads
/// every input bit over the whole hash: positions read from f32 have their low 29 mantissa bits
/// zero, and the map places keys by the hash's low bits.
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }

    fn write_u64(&mut self, x: u64) {
        let m = u128::from(self.0 ^ x) * 0x9e37_79b9_7f4a_7c15_u128;
        self.0 = (m as u64) ^ ((m >> 64) as u64) ^ 0x51_7c_c1_b7_27_22_0a_95;
    }
}
