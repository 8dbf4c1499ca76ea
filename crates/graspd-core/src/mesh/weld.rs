//! Vertex welding: exact-position weld, then a tolerance weld on a hash grid.

use nalgebra::Point3;

use super::hash;

/// Result of welding: the distinct vertices and, for every input vertex, its new index.
pub(crate) struct Welded {
    /// Distinct vertices (metres).
    pub vertices: Vec<Point3<f64>>,
    /// `remap[i]` is the index in `vertices` of input vertex `i`.
    pub remap: Vec<u32>,
}

/// Welds vertices that are bit-identical (with -0 = +0), then vertices closer than `tol`
/// metres (greedy: each vertex joins the first earlier representative within `tol`, found
/// through a grid of cell size `tol`). `tol <= 0` or non-finite skips the tolerance weld.
pub(crate) fn weld(input: &[Point3<f64>], tol: f64) -> Welded {
    // Exact weld.
    let mut exact: hash::FastMap<[u64; 3], u32> = hash::map_with_capacity(input.len());
    let mut unique: Vec<Point3<f64>> = Vec::new();
    let mut remap: Vec<u32> = Vec::with_capacity(input.len());
    for p in input {
        let key = [
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ];
        let next = unique.len() as u32;
        let id = *exact.entry(key).or_insert(next);
        if id == next {
            unique.push(*p);
        }
        remap.push(id);
    }
    if !(tol > 0.0 && tol.is_finite()) || unique.len() < 2 {
        return Welded {
            vertices: unique,
            remap,
        };
    }

    // Tolerance weld: cells of size `tol` relative to the bounding-box minimum, so cell
    // coordinates stay within about 1 / (relative tolerance) and never overflow.
    let mut min = unique[0];
    for p in &unique {
        min = min.inf(p);
    }
    let inv = 1.0 / tol;
    let cell = |p: &Point3<f64>| -> [i64; 3] {
        let c = (p - min) * inv;
        [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
    };
    const NONE: u32 = u32::MAX;
    let mut heads: hash::FastMap<[i64; 3], u32> = hash::map_with_capacity(unique.len());
    let mut next_in_cell: Vec<u32> = Vec::with_capacity(unique.len());
    let mut reps: Vec<Point3<f64>> = Vec::with_capacity(unique.len());
    let mut unique_to_rep: Vec<u32> = Vec::with_capacity(unique.len());
    let tol2 = tol * tol;
    for p in &unique {
        let c = cell(p);
        let mut found = NONE;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ];
                    let mut j = heads.get(&key).copied().unwrap_or(NONE);
                    while j != NONE {
                        let r = &reps[j as usize];
                        if (r - p).norm_squared() <= tol2 {
                            found = j;
                            break 'search;
                        }
                        j = next_in_cell[j as usize];
                    }
                }
            }
        }
        if found == NONE {
            found = reps.len() as u32;
            reps.push(*p);
            let head = heads.entry(c).or_insert(NONE);
            next_in_cell.push(*head);
            *head = found;
        }
        unique_to_rep.push(found);
    }
    for r in &mut remap {
        *r = unique_to_rep[*r as usize];
    }
    Welded {
        vertices: reps,
        remap,
    }
}
