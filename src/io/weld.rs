//! Exact welding: STL and glTF store a vertex per triangle corner (or per primitive), so
//! vertices that coincide must be merged before the mesh has any connectivity.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;

/// Merges vertices whose positions are bit-identical (with -0.0 taken as 0.0), keeping the
/// first occurrence's order, and renumbers `indices` accordingly. Returns the merged positions
/// and how many vertices were merged away. An index that is out of range for `positions`
/// becomes `u32::MAX`, which [`crate::mesh::Mesh::from_flat`] then reports.
pub fn weld_exact(positions: &[DVec3], indices: &mut [u32]) -> (Vec<DVec3>, usize) {
    let mut first: HashMap<[u64; 3], u32, BuildHasherDefault<KeyHasher>> =
        HashMap::with_capacity_and_hasher(positions.len(), Default::default());
    let mut unique = Vec::with_capacity(positions.len());
    let remap: Vec<u32> = positions
        .iter()
        .map(|p| {
            // Adding 0.0 turns -0.0 into 0.0 and leaves every other value as it is.
            let key = (*p + DVec3::ZERO).to_array().map(f64::to_bits);
            *first.entry(key).or_insert_with(|| {
                unique.push(*p + DVec3::ZERO);
                (unique.len() - 1) as u32
            })
        })
        .collect();
    for i in indices.iter_mut() {
        *i = remap.get(*i as usize).copied().unwrap_or(u32::MAX);
    }
    let merged = positions.len() - unique.len();
    (unique, merged)
}

/// A fast hasher for coordinate bits (the keys are not attacker-chosen in a way that matters:
/// a slow weld is the worst case).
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

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}
