//! Turning a [`RawMesh`] into a clean triangle list: validation, welding, removal of
//! degenerate (a vertex repeated after welding) and duplicate triangles, unreferenced-vertex
//! compaction and orientation. Triangles of three distinct collinear vertices (slivers) are
//! not dropped: they close T-junctions. Where the junction's long edge has one other triangle,
//! that triangle is split at the junction instead (the same surface) and the sliver goes; any
//! other sliver is kept.

use nalgebra::Point3;

use super::dedup;
use super::error::MeshError;
use super::orient;
use super::raw::RawMesh;
use super::report::{plural, thousands};
use super::weld;

/// How [`Mesh::from_raw`](super::Mesh::from_raw) repairs a raw mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepairOptions {
    /// Weld tolerance as a fraction of the bounding-box diagonal (default 1e-9). Vertices
    /// closer than this are merged; triangles whose vertices then repeat are dropped as
    /// degenerate, and those whose smallest height is below it are kept as slivers (no
    /// normal, never sampled).
    pub relative_weld_tolerance: f64,
    /// Absolute weld tolerance in metres; overrides `relative_weld_tolerance` when set.
    /// `Some(0.0)` welds only bit-identical positions.
    pub absolute_weld_tolerance: Option<f64>,
    /// Orient faces consistently and outward (default true). When false the input winding is
    /// kept as it is.
    pub orient: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            relative_weld_tolerance: 1e-9,
            absolute_weld_tolerance: None,
            orient: true,
        }
    }
}

/// A repaired triangle list and what was done to it.
pub(crate) struct Repaired {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    pub warnings: Vec<String>,
}

/// Validates and repairs `raw` (see [`RepairOptions`]).
pub(crate) fn repair(raw: RawMesh, opts: &RepairOptions) -> Result<Repaired, MeshError> {
    let RawMesh {
        vertices,
        triangles,
    } = raw;
    if triangles.is_empty() {
        return Err(MeshError::NoTriangles {
            format: None,
            vertices: vertices.len(),
        });
    }
    if let Some(i) = vertices
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(MeshError::NonFinite {
            format: None,
            vertex: i,
            line: None,
        });
    }
    for (f, tri) in triangles.iter().enumerate() {
        if let Some(&bad) = tri.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(MeshError::IndexOutOfRange {
                format: None,
                index: i64::from(bad),
                vertex_count: vertices.len(),
                line: None,
                face: Some(f),
            });
        }
    }
    let mut warnings = Vec::new();
    let mut vertices = vertices;
    flush_tiny(&mut vertices);

    // Tolerance from the bounding box of the referenced vertices.
    let (mut lo, mut hi) = (
        vertices[triangles[0][0] as usize],
        vertices[triangles[0][0] as usize],
    );
    for tri in &triangles {
        for &i in tri {
            let p = &vertices[i as usize];
            if let Some(&value) = p.coords.iter().find(|c| c.abs() > MAX_COORDINATE) {
                return Err(MeshError::OutOfBounds {
                    vertex: i as usize,
                    value,
                    limit: MAX_COORDINATE,
                });
            }
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
    }
    let extent = (hi - lo).amax();
    if extent < MIN_EXTENT {
        return Err(MeshError::TooSmall {
            extent,
            limit: MIN_EXTENT,
        });
    }
    let diagonal = (hi - lo).norm();
    let tol = match opts.absolute_weld_tolerance {
        Some(t) if t.is_finite() && t >= 0.0 => t,
        _ => {
            let rel = if opts.relative_weld_tolerance.is_finite() {
                opts.relative_weld_tolerance.max(0.0)
            } else {
                0.0
            };
            rel * diagonal
        }
    };

    // Weld.
    let input_vertices = vertices.len();
    let welded = weld::weld(&vertices, tol);
    drop(vertices);
    let merged = input_vertices - welded.vertices.len();

    // Remap; drop the triangles whose vertices repeat after welding, and duplicates. A
    // triangle of three distinct vertices is not dropped even when it has no area (collinear
    // vertices): such slivers close T-junctions in exported meshes, and dropping one opens
    // its edges. Each is replaced by a split of the triangle across the junction where it
    // can be; one that stays has no normal and is never sampled (`Mesh::triangle_normals`).
    let input_triangles = triangles.len();
    let mut kept: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
    let mut degenerate = 0usize;
    let mut flat = 0usize;
    for tri in &triangles {
        let t = [
            welded.remap[tri[0] as usize],
            welded.remap[tri[1] as usize],
            welded.remap[tri[2] as usize],
        ];
        if repeats(t) {
            degenerate += 1;
        } else {
            flat += usize::from(is_sliver(&welded.vertices, t, tol));
            kept.push(t);
        }
    }
    drop(triangles);
    let healed = split_t_junctions(&welded.vertices, &mut kept, tol);
    flat -= healed;
    let dd = dedup::dedup(&mut kept);
    if kept.iter().all(|&t| is_sliver(&welded.vertices, t, tol)) {
        return Err(MeshError::AllDegenerate {
            dropped: input_triangles,
        });
    }

    // Compact: keep only referenced vertices, in first-use order.
    const UNUSED: u32 = u32::MAX;
    let mut new_index = vec![UNUSED; welded.vertices.len()];
    let mut compact: Vec<Point3<f64>> = Vec::with_capacity(welded.vertices.len());
    for tri in &mut kept {
        for i in tri.iter_mut() {
            let slot = &mut new_index[*i as usize];
            if *slot == UNUSED {
                *slot = compact.len() as u32;
                compact.push(welded.vertices[*i as usize]);
            }
            *i = *slot;
        }
    }
    let unreferenced = welded.vertices.len() - compact.len();

    if merged > 0 {
        warnings.push(format!("welded {} duplicate vertices", thousands(merged)));
    }
    if degenerate > 0 {
        warnings.push(format!(
            "dropped {} (a vertex repeated after welding)",
            plural(degenerate, "degenerate triangle", "degenerate triangles")
        ));
    }
    if healed > 0 {
        warnings.push(format!(
            "closed {} by splitting the triangle across each (instead of a zero-area sliver)",
            plural(healed, "T-junction", "T-junctions")
        ));
    }
    if flat > 0 {
        warnings.push(format!(
            "kept {} with three distinct collinear vertices (no area: they close T-junctions; not sampled, no normal)",
            plural(flat, "sliver triangle", "sliver triangles")
        ));
    }
    if dd.duplicates > 0 {
        warnings.push(format!(
            "dropped {}",
            plural(dd.duplicates, "duplicate triangle", "duplicate triangles")
        ));
    }
    if dd.fin_triangles > 0 {
        warnings.push(format!(
            "removed {} forming zero-thickness fins (back-to-back duplicate pairs)",
            plural(dd.fin_triangles, "triangle", "triangles")
        ));
    }
    if unreferenced > 0 {
        warnings.push(format!(
            "removed {} not used by any triangle",
            plural(unreferenced, "vertex", "vertices")
        ));
    }

    if opts.orient {
        let o = orient::orient(&compact, &mut kept);
        if o.flipped > 0 {
            warnings.push(format!(
                "flipped {} to face outward",
                plural(o.flipped, "triangle", "triangles")
            ));
        }
        if o.conflicts > 0 {
            warnings.push(format!(
                "{} join triangles whose orientation cannot be made consistent (non-orientable or self-overlapping surface)",
                plural(o.conflicts, "edge", "edges")
            ));
        }
        if o.open_patches > 0 {
            warnings.push(format!(
                "{} of {} surface patches not closed: outward direction guessed from the signed volume",
                thousands(o.open_patches),
                thousands(o.patches),
            ));
        }
    }

    Ok(Repaired {
        vertices: compact,
        triangles: kept,
        warnings,
    })
}

/// The largest coordinate magnitude (m) of a vertex used by a triangle: 1 km. A mesh beyond
/// it is refused ([`MeshError::OutOfBounds`]): no graspable object is that large, and its mass
/// properties (volume ~ L³, inertia ~ L⁵) and every metric on it would be meaningless; such
/// coordinates come from wrong units or a broken export.
pub const MAX_COORDINATE: f64 = 1000.0;

/// The smallest largest extent (m) of a mesh's bounding box: 0.1 µm. A smaller mesh is
/// refused ([`MeshError::TooSmall`]): the absolute tolerances of contacts and welding
/// (1e-9 m) reach its size (below ~10 nm two contacts on opposite faces read as one point),
/// while every verdict is the same from 0.1 µm to 1 km (the metrics are solved scale-free);
/// so small a size comes from wrong units (a file in metres read as millimetres twice over)
/// or a broken export.
pub const MIN_EXTENT: f64 = 1e-7;

/// Coordinates below this magnitude (m) are set to zero: far below any meaningful scale,
/// and subnormal values make parry's BVH builder index out of bounds.
pub(crate) const TINY_COORDINATE: f64 = 1e-280;

/// Sets coordinates smaller in magnitude than [`TINY_COORDINATE`] to zero.
pub(crate) fn flush_tiny(vertices: &mut [Point3<f64>]) {
    for p in vertices {
        for c in p.coords.iter_mut() {
            if c.abs() < TINY_COORDINATE {
                *c = 0.0;
            }
        }
    }
}

/// Heals the T-junctions that slivers close: for a sliver `(a, b, c)` (three distinct
/// collinear vertices, `b` between `a` and `c`) whose long edge `a–c` is shared by exactly one
/// other triangle, that triangle is split at `b` (the same surface, its winding kept) and the
/// sliver is removed, so every edge is shared by two triangles that have area (exact normals,
/// pseudo-normals and inside tests at the junction). Repeats while a split makes another
/// sliver healable (at most 8 passes); the others stay. Returns how many slivers it removed.
fn split_t_junctions(vertices: &[Point3<f64>], tris: &mut Vec<[u32; 3]>, tol: f64) -> usize {
    use std::collections::HashMap;
    let edge = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut healed = 0;
    for _ in 0..8 {
        let slivers: Vec<usize> = (0..tris.len())
            .filter(|&i| is_sliver(vertices, tris[i], tol))
            .collect();
        if slivers.is_empty() {
            break;
        }
        let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                by_edge
                    .entry(edge(t[k], t[(k + 1) % 3]))
                    .or_default()
                    .push(i);
            }
        }
        let mut touched = vec![false; tris.len()];
        let mut removed = vec![false; tris.len()];
        let mut added = Vec::new();
        for &s in &slivers {
            let t = tris[s];
            let len = |k: usize| match (
                vertices.get(t[(k + 1) % 3] as usize),
                vertices.get(t[(k + 2) % 3] as usize),
            ) {
                (Some(p), Some(q)) => (q - p).norm(),
                _ => 0.0,
            };
            // The middle vertex is the one opposite the longest edge.
            let m = (0..3)
                .max_by(|&x, &y| len(x).total_cmp(&len(y)))
                .unwrap_or(0);
            let (b, a, c) = (t[m], t[(m + 1) % 3], t[(m + 2) % 3]);
            let others: Vec<usize> = by_edge
                .get(&edge(a, c))
                .map(|v| v.iter().copied().filter(|&i| i != s).collect())
                .unwrap_or_default();
            let [o] = others[..] else { continue };
            if touched[o] || touched[s] || is_sliver(vertices, tris[o], tol) {
                continue;
            }
            let u = tris[o];
            let Some(k) = (0..3).find(|&k| edge(u[k], u[(k + 1) % 3]) == edge(a, c)) else {
                continue;
            };
            let (p, q, r) = (u[k], u[(k + 1) % 3], u[(k + 2) % 3]);
            tris[o] = [p, b, r];
            added.push([b, q, r]);
            touched[o] = true;
            touched[s] = true;
            removed[s] = true;
            healed += 1;
        }
        if added.is_empty() {
            break;
        }
        let mut i = 0;
        tris.retain(|_| {
            i += 1;
            !removed[i - 1]
        });
        tris.extend(added);
    }
    healed
}

/// Whether a vertex index repeats.
fn repeats(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// Whether the triangle has no area to speak of: its smallest height (twice the area over
/// the longest edge) at most `tol`, or a vertex missing.
fn is_sliver(vertices: &[Point3<f64>], t: [u32; 3], tol: f64) -> bool {
    let (Some(a), Some(b), Some(c)) = (
        vertices.get(t[0] as usize),
        vertices.get(t[1] as usize),
        vertices.get(t[2] as usize),
    ) else {
        return true;
    };
    let twice_area = (b - a).cross(&(c - a)).norm();
    if twice_area == 0.0 || !twice_area.is_finite() {
        return true;
    }
    let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
    twice_area / longest <= tol
}
