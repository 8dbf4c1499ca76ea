//! Edge adjacency of a triangle list: manifold neighbours, boundary and non-manifold edges,
//! connected components and the watertightness test.

/// One directed edge of a triangle, keyed by its undirected vertex pair.
#[derive(Clone, Copy)]
struct HalfEdge {
    key: u64,
    tri: u32,
    /// True if the triangle traverses the edge from the smaller to the larger vertex index.
    forward: bool,
}

/// Edges of a triangle list grouped by undirected vertex pair.
pub(crate) struct EdgeTable {
    half_edges: Vec<HalfEdge>,
}

impl EdgeTable {
    /// Builds the table (O(n log n)).
    pub(crate) fn new(triangles: &[[u32; 3]]) -> Self {
        let mut half_edges = Vec::with_capacity(triangles.len() * 3);
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                half_edges.push(HalfEdge {
                    key: (u64::from(lo) << 32) | u64::from(hi),
                    tri: t as u32,
                    forward: a < b,
                });
            }
        }
        half_edges.sort_unstable_by_key(|h| (h.key, h.tri));
        EdgeTable { half_edges }
    }

    /// Calls `f` with the (triangle, forward) incidences of every undirected edge.
    fn for_each_edge(&self, mut f: impl FnMut(&[HalfEdge])) {
        let h = &self.half_edges;
        let mut i = 0;
        while i < h.len() {
            let mut j = i + 1;
            while j < h.len() && h[j].key == h[i].key {
                j += 1;
            }
            f(&h[i..j]);
            i = j;
        }
    }

    /// Manifold adjacency: for each triangle, its neighbours across edges shared by exactly
    /// two triangles, with whether both traverse that edge in the same direction (i.e. are
    /// inconsistently oriented). Also marks triangles touching a boundary or non-manifold edge.
    pub(crate) fn adjacency(&self, n_tri: usize) -> Adjacency {
        let mut neighbours: Vec<[Option<(u32, bool)>; 3]> = vec![[None; 3]; n_tri];
        let mut open = vec![false; n_tri];
        self.for_each_edge(|group| match group {
            [a, b] if a.tri != b.tri => {
                let same = a.forward == b.forward;
                push_neighbour(&mut neighbours, a.tri, (b.tri, same));
                push_neighbour(&mut neighbours, b.tri, (a.tri, same));
            }
            _ => {
                for h in group {
                    if let Some(o) = open.get_mut(h.tri as usize) {
                        *o = true;
                    }
                }
            }
        });
        Adjacency { neighbours, open }
    }

    /// Counts boundary, non-manifold and inconsistently oriented edges, and components.
    pub(crate) fn stats(&self, n_tri: usize) -> EdgeStats {
        let mut stats = EdgeStats::default();
        let mut components = UnionFind::new(n_tri);
        self.for_each_edge(|group| {
            match group.len() {
                1 => stats.boundary += 1,
                2 => {
                    if group[0].forward == group[1].forward {
                        stats.misoriented += 1;
                    }
                }
                _ => stats.non_manifold += 1,
            }
            if let Some(first) = group.first() {
                for h in &group[1..] {
                    components.union(first.tri, h.tri);
                }
            }
        });
        stats.components = components.count();
        stats
    }
}

/// Stores a manifold neighbour in the first free slot (a triangle has at most three).
fn push_neighbour(table: &mut [[Option<(u32, bool)>; 3]], tri: u32, n: (u32, bool)) {
    if let Some(slots) = table.get_mut(tri as usize) {
        if let Some(slot) = slots.iter_mut().find(|s| s.is_none()) {
            *slot = Some(n);
        }
    }
}

/// See [`EdgeTable::adjacency`].
pub(crate) struct Adjacency {
    /// Per triangle: up to three (neighbour, same direction on the shared edge).
    pub neighbours: Vec<[Option<(u32, bool)>; 3]>,
    /// Per triangle: touches a boundary or non-manifold edge.
    pub open: Vec<bool>,
}

/// Edge counts of a triangle list.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct EdgeStats {
    /// Edges used by one triangle.
    pub boundary: usize,
    /// Edges used by three or more triangles.
    pub non_manifold: usize,
    /// Edges used by two triangles traversing it in the same direction.
    pub misoriented: usize,
    /// Edge-connected components.
    pub components: usize,
}

impl EdgeStats {
    /// Every edge is shared by exactly two triangles with opposite directions.
    pub(crate) fn watertight(&self) -> bool {
        self.boundary == 0 && self.non_manifold == 0 && self.misoriented == 0
    }
}

/// Disjoint sets over `0..n` with path halving and union by size.
struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// The representative of `x`'s set.
    fn find(&mut self, mut x: u32) -> u32 {
        while let Some(&p) = self.parent.get(x as usize) {
            if p == x {
                break;
            }
            let gp = self.parent.get(p as usize).copied().unwrap_or(p);
            self.parent[x as usize] = gp;
            x = gp;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb || ra as usize >= self.parent.len() || rb as usize >= self.parent.len() {
            return;
        }
        let (big, small) = if self.size[ra as usize] >= self.size[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
    }

    /// Number of sets.
    fn count(&mut self) -> usize {
        (0..self.parent.len() as u32)
            .filter(|&i| self.parent[i as usize] == i)
            .count()
    }
}
