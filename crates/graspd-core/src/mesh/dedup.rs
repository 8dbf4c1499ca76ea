//! Removal of duplicate triangles (same three vertices, in any order).
//!
//! Same-orientation copies are redundant: one is kept. A back-to-back pair (same vertices,
//! opposite winding) is usually a zero-thickness "fin" hanging off an edge of the surface
//! (typically produced when rounding in the file merges nearby vertices). It is removed
//! entirely when each of its edges is used by an even number of the other (non-duplicated)
//! triangles and at least one edge by two or more, i.e. when the rest of the surface closes
//! up without it. Otherwise (e.g. a lone double-sided sheet) one copy is kept.

use super::hash;

/// What deduplication did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Dedup {
    /// Redundant copies dropped (one copy of the set kept).
    pub duplicates: usize,
    /// Triangles removed as parts of back-to-back fins (no copy kept).
    pub fin_triangles: usize,
}

fn sorted(t: [u32; 3]) -> [u32; 3] {
    let mut k = t;
    k.sort_unstable();
    k
}

/// True if `t` is a rotation of its sorted vertex order (one of the two windings).
fn even(t: [u32; 3]) -> bool {
    let inversions = u8::from(t[0] > t[1]) + u8::from(t[0] > t[2]) + u8::from(t[1] > t[2]);
    inversions % 2 == 0
}

fn edges(k: [u32; 3]) -> [(u32, u32); 3] {
    [(k[0], k[1]), (k[1], k[2]), (k[0], k[2])]
}

/// Removes duplicates from `triangles` (no repeated indices expected), keeping order.
pub(crate) fn dedup(triangles: &mut Vec<[u32; 3]>) -> Dedup {
    let mut count: hash::FastMap<[u32; 3], u32> = hash::map_with_capacity(triangles.len());
    for t in triangles.iter() {
        *count.entry(sorted(*t)).or_insert(0) += 1;
    }
    if count.len() == triangles.len() {
        return Dedup::default();
    }

    // Windings present in each duplicated set: (even, odd).
    let mut sets: hash::FastMap<[u32; 3], (bool, bool)> = hash::map_with_capacity(16);
    for t in triangles.iter() {
        let k = sorted(*t);
        if count.get(&k).copied().unwrap_or(0) > 1 {
            let w = sets.entry(k).or_insert((false, false));
            if even(*t) {
                w.0 = true;
            } else {
                w.1 = true;
            }
        }
    }
    // For back-to-back sets: how many triangles outside any duplicated set use each edge.
    let mut other: hash::FastMap<(u32, u32), u32> = hash::map_with_capacity(16);
    for (k, w) in &sets {
        if w.0 && w.1 {
            for e in edges(*k) {
                other.insert(e, 0);
            }
        }
    }
    if !other.is_empty() {
        for t in triangles.iter() {
            let k = sorted(*t);
            if sets.contains_key(&k) {
                continue;
            }
            for e in edges(k) {
                if let Some(c) = other.get_mut(&e) {
                    *c += 1;
                }
            }
        }
    }
    let removable = |k: &[u32; 3]| {
        let counts = edges(*k).map(|e| other.get(&e).copied().unwrap_or(0));
        counts.iter().all(|c| c % 2 == 0) && counts.iter().any(|&c| c >= 2)
    };
    let remove_all: hash::FastSet<[u32; 3]> = sets
        .iter()
        .filter(|(k, w)| w.0 && w.1 && removable(k))
        .map(|(k, _)| *k)
        .collect();

    let mut out = Dedup::default();
    let mut seen: hash::FastSet<[u32; 3]> = hash::set_with_capacity(sets.len());
    triangles.retain(|t| {
        let k = sorted(*t);
        if !sets.contains_key(&k) {
            return true;
        }
        if remove_all.contains(&k) {
            out.fin_triangles += 1;
            return false;
        }
        if seen.insert(k) {
            true
        } else {
            out.duplicates += 1;
            false
        }
    });
    out
}
