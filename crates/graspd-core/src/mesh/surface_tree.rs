//! A bounding-volume tree over a mesh's triangles whose nodes also carry what the surface
//! below them adds up to: its area, its area-weighted centroid and a cone holding its normals.
//!
//! A query that sums the surface inside a region (the contact patch under a gripper pad) can
//! take a node whole once the node is known to lie inside the region and to face the right
//! way, instead of visiting every triangle: on a flat face split into thousands of triangles
//! the patch is then a few dozen nodes. Built once with the mesh (median splits along the
//! longest axis of the triangles' centroids, at most [`LEAF_SIZE`] triangles per leaf).
//!
//! Units: metres, m², radians.

use nalgebra::{Point3, Vector3};

/// Largest number of triangles in a leaf.
pub(crate) const LEAF_SIZE: usize = 4;

/// One node of a [`SurfaceTree`].
#[derive(Debug, Clone)]
pub(crate) struct SurfaceNode {
    /// Corners of the box holding the node's triangles (m).
    pub mins: Point3<f64>,
    pub maxs: Point3<f64>,
    /// Total area of the node's triangles (m²).
    pub area: f64,
    /// Σ area · centroid over the node's triangles (m³): the area-weighted centroid times the
    /// area.
    pub moment: Vector3<f64>,
    /// Unit axis of the cone holding the unit normals of the node's triangles with an area,
    /// and the cone's half-angle (rad); `spread` is π when they have no common cone.
    pub axis: Vector3<f64>,
    pub spread: f64,
    /// A leaf's triangles are `order[first..first + count]`; an inner node (count 0) has its
    /// children at the next index and at `right`.
    pub first: u32,
    pub count: u32,
    pub right: u32,
}

/// The tree; see the module docs.
#[derive(Debug, Clone, Default)]
pub(crate) struct SurfaceTree {
    pub nodes: Vec<SurfaceNode>,
    /// Triangle indices in leaf order.
    pub order: Vec<u32>,
}

impl SurfaceTree {
    /// Builds the tree over `triangles` of `vertices`, with their unit `normals` (zero for a
    /// triangle without area) and `areas` (m²).
    pub(crate) fn new(
        vertices: &[Point3<f64>],
        triangles: &[[u32; 3]],
        normals: &[Vector3<f64>],
        areas: &[f64],
    ) -> SurfaceTree {
        let corner = |t: usize, k: usize| {
            triangles
                .get(t)
                .and_then(|tri| vertices.get(tri[k] as usize))
                .copied()
                .unwrap_or_else(Point3::origin)
        };
        let centroids: Vec<Point3<f64>> = (0..triangles.len())
            .map(|t| {
                Point3::from(
                    (corner(t, 0).coords + corner(t, 1).coords + corner(t, 2).coords) / 3.0,
                )
            })
            .collect();
        let mut tree = SurfaceTree {
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1),
            order: (0..triangles.len() as u32).collect(),
        };
        let ctx = Build {
            corner: &corner,
            centroids: &centroids,
            normals,
            areas,
        };
        if !triangles.is_empty() {
            tree.build(&ctx, 0, triangles.len());
        }
        tree.nodes.shrink_to_fit();
        tree
    }

    /// Builds the node over `order[start..end]` and its subtree; returns its index.
    fn build(&mut self, ctx: &Build<'_>, start: usize, end: usize) -> u32 {
        let index = self.nodes.len() as u32;
        let tris = &self.order[start..end];
        let (mut mins, mut maxs) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        let (mut cmin, mut cmax) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        let (mut area, mut moment, mut normal_sum) = (0.0, Vector3::zeros(), Vector3::zeros());
        for &t in tris {
            let t = t as usize;
            for k in 0..3 {
                let p = (ctx.corner)(t, k).coords;
                mins = mins.inf(&p);
                maxs = maxs.sup(&p);
            }
            let c = ctx.centroids[t].coords;
            cmin = cmin.inf(&c);
            cmax = cmax.sup(&c);
            let a = ctx.areas.get(t).copied().unwrap_or(0.0);
            area += a;
            moment += a * c;
            normal_sum += a * ctx.normals.get(t).copied().unwrap_or_else(Vector3::zeros);
        }
        // The cone about the area-weighted mean normal holding every triangle's normal.
        let (axis, spread) = match normal_sum.try_normalize(0.0) {
            Some(axis) => {
                let least = tris
                    .iter()
                    .filter(|&&t| ctx.areas.get(t as usize).is_some_and(|&a| a > 0.0))
                    .map(|&t| ctx.normals[t as usize].dot(&axis))
                    .fold(1.0f64, f64::min);
                (axis, least.clamp(-1.0, 1.0).acos())
            }
            None => (Vector3::z(), std::f64::consts::PI),
        };
        self.nodes.push(SurfaceNode {
            mins: mins.into(),
            maxs: maxs.into(),
            area,
            moment,
            axis,
            spread,
            first: start as u32,
            count: 0,
            right: 0,
        });
        if end - start <= LEAF_SIZE {
            self.nodes[index as usize].count = (end - start) as u32;
            return index;
        }
        // Median split along the longest axis of the centroids' box.
        let extent = cmax - cmin;
        let axis_k = extent.imax();
        let mid = start + (end - start) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            ctx.centroids[a as usize][axis_k].total_cmp(&ctx.centroids[b as usize][axis_k])
        });
        self.build(ctx, start, mid);
        let right = self.build(ctx, mid, end);
        self.nodes[index as usize].right = right;
        index
    }

    /// The triangles of node `node`'s subtree (the leaves' triangles are contiguous in
    /// `order`): from its first leaf's first to its last leaf's last.
    pub(crate) fn triangles_of(&self, node: usize) -> &[u32] {
        let mut last = node;
        while self.nodes[last].count == 0 {
            last = self.nodes[last].right as usize;
        }
        let n = &self.nodes[last];
        let start = self.nodes[node].first as usize;
        &self.order[start..(n.first + n.count) as usize]
    }
}

/// What building reads.
struct Build<'a> {
    corner: &'a dyn Fn(usize, usize) -> Point3<f64>,
    centroids: &'a [Point3<f64>],
    normals: &'a [Vector3<f64>],
    areas: &'a [f64],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Mesh, RepairOptions};
    use crate::shapes::box_mesh_subdivided;

    #[test]
    fn every_node_holds_its_triangles_and_sums_them() {
        let m = Mesh::from_raw(
            box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 7),
            &RepairOptions::default(),
        )
        .unwrap();
        let tree = &m.surface_tree;
        let mut sorted = tree.order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..m.triangles().len() as u32).collect::<Vec<_>>());
        for (i, node) in tree.nodes.iter().enumerate() {
            let tris = tree.triangles_of(i);
            let area: f64 = tris.iter().map(|&t| m.areas[t as usize]).sum();
            assert!((area - node.area).abs() < 1e-15, "node {i}");
            for &t in tris {
                let tri = m.triangles()[t as usize];
                for v in tri {
                    let p = m.vertices()[v as usize];
                    assert!((0..3).all(|k| p[k] >= node.mins[k] && p[k] <= node.maxs[k]));
                }
                let n = m.normals[t as usize];
                assert!(n.dot(&node.axis) >= node.spread.cos() - 1e-12, "node {i}");
            }
            if node.count == 0 {
                let (l, r) = (&tree.nodes[i + 1], &tree.nodes[node.right as usize]);
                assert!((l.area + r.area - node.area).abs() < 1e-15);
            }
        }
        // The root holds the box's surface: 2 (ab + bc + ca).
        let want = 2.0 * (0.05 * 0.04 + 0.04 * 0.06 + 0.06 * 0.05);
        assert!((tree.nodes[0].area - want).abs() < 1e-12);
    }
}
