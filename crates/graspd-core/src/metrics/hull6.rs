//! An incremental convex hull in six dimensions (the wrench space), the one piece of geometry
//! the exact Ferrari-Canny refinement and the L1 wrench-space metrics share.
//!
//! The hull is a simplicial complex of facets (5-simplices, six vertices each), each with its
//! outward unit normal `n` and offset `d = n · v` (the signed distance of its hyperplane from
//! the origin; positive when the origin is on the hull's side), and its six neighbours (the
//! facet across the ridge opposite each vertex). A point is added beneath-beyond: the facets it
//! sees (`n · p - d > eps`) are found by a walk from one of them, the ridges between seen and
//! unseen facets (the horizon) are coned to the point, and the new facets are stitched to each
//! other and to the unseen side. Orientation is fixed by a point inside the first simplex (its
//! centroid), which stays inside as the hull grows.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

/// The stitching table of [`Hull::add`]: the new facets' ridges through the new point, keyed
/// by their other four vertex indices (sorted), each key met exactly twice. Open addressing
/// with linear probing over a power-of-two table whose slots carry the insertion's stamp, so
/// it is emptied by bumping the stamp rather than by clearing; a key's second occurrence
/// pairs it with the first and nothing is ever removed.
#[derive(Debug, Clone, Default)]
struct RidgeTable {
    /// (stamp, key, facet, the facet's ridge index).
    slots: Vec<(u32, [u32; 4], u32, u8)>,
    stamp: u32,
    /// Keys met once so far.
    unpaired: usize,
}

impl RidgeTable {
    /// Empties the table for `n` keys.
    fn reset(&mut self, n: usize) {
        let size = (2 * n).next_power_of_two().max(64);
        if self.slots.len() < size || self.stamp == u32::MAX {
            self.slots = vec![(0, [0; 4], 0, 0); size];
            self.stamp = 0;
        }
        self.stamp += 1;
        self.unpaired = 0;
    }

    /// Meets `key` on ridge `k` of facet `a`: the facet and ridge that met it before, if any.
    fn meet(&mut self, key: [u32; 4], a: u32, k: u8) -> Option<(u32, u8)> {
        let mask = self.slots.len() - 1;
        let h = (u64::from(key[0]) | u64::from(key[1]) << 32).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (u64::from(key[2]) | u64::from(key[3]) << 32).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
        let mut i = (h ^ (h >> 31)) as usize & mask;
        loop {
            let slot = &mut self.slots[i];
            if slot.0 != self.stamp {
                *slot = (self.stamp, key, a, k);
                self.unpaired += 1;
                return None;
            }
            if slot.1 == key {
                // A third occurrence cannot happen on a closed horizon; if it did, the
                // horizon would be left unpaired below and the insertion refused.
                slot.1 = [u32::MAX; 4];
                self.unpaired -= 1;
                return Some((slot.2, slot.3));
            }
            i = (i + 1) & mask;
        }
    }
}

/// A point of the wrench space `[f; tau]` (N, N·m).
pub(crate) type P6 = [f64; 6];

fn dot(a: &P6, b: &P6) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sub(a: &P6, b: &P6) -> P6 {
    std::array::from_fn(|i| a[i] - b[i])
}

/// One facet: a 5-simplex of hull vertices.
#[derive(Debug, Clone)]
pub(crate) struct Facet {
    /// Indices of its vertices in [`Hull::points`].
    pub v: [u32; 6],
    /// Outward unit normal.
    pub n: P6,
    /// `n · v[0]`: the hyperplane's signed distance from the origin.
    pub d: f64,
    /// `nb[k]`: the facet across the ridge opposite `v[k]`.
    nb: [u32; 6],
    alive: bool,
}

/// Why a hull could not be built or grown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HullError {
    /// The points do not span six dimensions (they lie in a hyperplane or less).
    Flat,
    /// A new facet came out degenerate (numerically flat): the hull stops growing.
    Degenerate,
}

/// A convex hull in six dimensions.
#[derive(Debug, Clone)]
pub(crate) struct Hull {
    /// Every point given, hull vertex or not.
    pub points: Vec<P6>,
    facets: Vec<Facet>,
    interior: P6,
    /// Visibility tolerance (absolute: a relative 1e-11 of the points' size).
    eps: f64,
    /// Scratch: the facet last marked seen by point `stamp`.
    seen: Vec<u32>,
    stamp: u32,
    /// The facets the last [`Hull::add`] replaced.
    replaced: Vec<u32>,
    /// Scratch of [`Hull::add`], kept between calls: the walk's stack, the horizon (ridge,
    /// the unseen facet across it, the seen one), the stitching table.
    stack: Vec<u32>,
    horizon: Vec<([u32; 5], u32, u32)>,
    open: RidgeTable,
}

/// The unit normal of the hyperplane through six points (None when they are affinely
/// dependent to within `1e-10` of their size): the null vector of the 5 × 6 matrix of edge
/// vectors, by Gauss-Jordan elimination with full pivoting.
fn plane_normal(p: [&P6; 6]) -> Option<P6> {
    let mut m = [[0.0f64; 6]; 5];
    let mut scale = 0.0f64;
    for r in 0..5 {
        m[r] = sub(p[r + 1], p[0]);
        scale = scale.max(m[r].iter().fold(0.0f64, |s, x| s.max(x.abs())));
    }
    if scale == 0.0 {
        return None;
    }
    let mut pivot_col = [0usize; 5];
    let mut used = [false; 6];
    for r in 0..5 {
        let (mut bi, mut bj, mut bv) = (r, 0, -1.0);
        for (i, row) in m.iter().enumerate().skip(r) {
            for (j, x) in row.iter().enumerate() {
                if !used[j] && x.abs() > bv {
                    (bi, bj, bv) = (i, j, x.abs());
                }
            }
        }
        if bv <= 1e-10 * scale {
            return None;
        }
        m.swap(r, bi);
        used[bj] = true;
        pivot_col[r] = bj;
        let pv = m[r][bj];
        for x in m[r].iter_mut() {
            *x /= pv;
        }
        let pivot_row = m[r];
        for (i, row) in m.iter_mut().enumerate() {
            if i != r {
                let f = row[bj];
                if f != 0.0 {
                    for (x, p) in row.iter_mut().zip(&pivot_row) {
                        *x -= f * p;
                    }
                }
            }
        }
    }
    let free = (0..6).find(|&j| !used[j])?;
    let mut n = [0.0; 6];
    n[free] = 1.0;
    for r in 0..5 {
        n[pivot_col[r]] = -m[r][free];
    }
    let len = dot(&n, &n).sqrt();
    Some(n.map(|x| x / len))
}

impl Hull {
    /// A hull of the first simplex of `points` found affinely independent (greedy: each next
    /// vertex the point farthest from the span of those chosen). The other points are kept
    /// but not added: see [`Hull::add`].
    pub fn simplex(points: Vec<P6>) -> Result<(Self, [u32; 7]), HullError> {
        let size = points
            .iter()
            .flat_map(|p| p.iter())
            .fold(0.0f64, |s, x| s.max(x.abs()));
        if points.len() < 7 || size == 0.0 || !size.is_finite() {
            return Err(HullError::Flat);
        }
        // Greedy affine basis (Gram-Schmidt on p - p0).
        let mut chosen = vec![0usize];
        let mut basis: Vec<P6> = Vec::new();
        // p0: the point farthest from the first.
        let far = (0..points.len())
            .max_by(|&a, &b| {
                let da = dot(&sub(&points[a], &points[0]), &sub(&points[a], &points[0]));
                let db = dot(&sub(&points[b], &points[0]), &sub(&points[b], &points[0]));
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        chosen[0] = far;
        while chosen.len() < 7 {
            let mut best = (0.0f64, usize::MAX, [0.0; 6]);
            for (i, p) in points.iter().enumerate() {
                let mut r = sub(p, &points[chosen[0]]);
                for b in &basis {
                    let c = dot(&r, b);
                    for k in 0..6 {
                        r[k] -= c * b[k];
                    }
                }
                let len = dot(&r, &r).sqrt();
                if len > best.0 {
                    best = (len, i, r);
                }
            }
            if best.1 == usize::MAX || best.0 <= 1e-9 * size {
                return Err(HullError::Flat);
            }
            chosen.push(best.1);
            basis.push(best.2.map(|x| x / best.0));
        }
        let idx: [u32; 7] = std::array::from_fn(|i| chosen[i] as u32);
        let mut interior = [0.0; 6];
        for &i in &idx {
            for k in 0..6 {
                interior[k] += points[i as usize][k] / 7.0;
            }
        }
        let mut hull = Self {
            points,
            facets: Vec::with_capacity(256),
            interior,
            eps: 1e-11 * size,
            seen: Vec::new(),
            stamp: 0,
            replaced: Vec::new(),
            stack: Vec::new(),
            horizon: Vec::new(),
            open: RidgeTable::default(),
        };
        // Facet i drops vertex i; across its ridge opposite vertex k lies the facet dropping k.
        for drop in 0..7 {
            let verts: Vec<u32> = (0..7).filter(|&k| k != drop).map(|k| idx[k]).collect();
            let v: [u32; 6] = std::array::from_fn(|k| verts[k]);
            let nb: [u32; 6] = std::array::from_fn(|k| {
                let vk = verts[k];
                idx.iter().position(|&x| x == vk).unwrap_or(0) as u32
            });
            let f = hull.make_facet(v, nb).ok_or(HullError::Flat)?;
            hull.facets.push(f);
        }
        Ok((hull, idx))
    }

    fn make_facet(&self, v: [u32; 6], nb: [u32; 6]) -> Option<Facet> {
        let p: [&P6; 6] = std::array::from_fn(|k| &self.points[v[k] as usize]);
        let mut n = plane_normal(p)?;
        if dot(&n, &sub(&self.interior, p[0])) > 0.0 {
            n = n.map(|x| -x);
        }
        let d = dot(&n, p[0]);
        Some(Facet {
            v,
            n,
            d,
            nb,
            alive: true,
        })
    }

    /// The facet through `v` (a horizon ridge `v[..5]` and the new point `v[5]`) from the
    /// normals of the two facets meeting at the ridge: the ridge's orthogonal complement is
    /// spanned by them, so the new normal is the combination of the two orthogonal to
    /// `p - r0`, `(n_o · e) n_i - (n_i · e) n_o` with `e = p - r0` (30 flops instead of an
    /// elimination). None when the two normals are nearly parallel (the elimination then).
    fn cone_facet(&self, v: [u32; 6], nb: [u32; 6], inner: u32, outer: u32) -> Option<Facet> {
        let (ni, no) = (
            &self.facets[inner as usize].n,
            &self.facets[outer as usize].n,
        );
        let r0 = &self.points[v[0] as usize];
        let e = sub(&self.points[v[5] as usize], r0);
        let (a, b) = (dot(no, &e), dot(ni, &e));
        let mut n: P6 = std::array::from_fn(|k| a * ni[k] - b * no[k]);
        let len = dot(&n, &n).sqrt();
        let cos = dot(ni, no);
        if len.is_nan() || len <= 1e-9 * dot(&e, &e).sqrt() || cos > 1.0 - 1e-9 {
            return None;
        }
        n = n.map(|x| x / len);
        if dot(&n, &sub(&self.interior, r0)) > 0.0 {
            n = n.map(|x| -x);
        }
        Some(Facet {
            v,
            n,
            d: dot(&n, r0),
            nb,
            alive: true,
        })
    }

    /// The facets of the hull now.
    pub fn facets(&self) -> impl Iterator<Item = (u32, &Facet)> {
        self.facets
            .iter()
            .enumerate()
            .filter(|(_, f)| f.alive)
            .map(|(i, f)| (i as u32, f))
    }

    /// Facet `i` (alive or not: see [`Hull::is_alive`]).
    pub fn facet(&self, i: u32) -> &Facet {
        &self.facets[i as usize]
    }

    /// Whether facet `i` is still on the hull.
    pub fn is_alive(&self, i: u32) -> bool {
        self.facets[i as usize].alive
    }

    /// How far `p` is beyond facet `f`'s hyperplane (negative: beneath it).
    pub fn beyond(&self, f: u32, p: &P6) -> f64 {
        let f = &self.facets[f as usize];
        dot(&f.n, p) - f.d
    }

    /// Whether point `p` is beyond facet `f` by more than the tolerance.
    pub fn sees(&self, f: u32, p: &P6) -> bool {
        self.beyond(f, p) > self.eps
    }

    /// Adds point `pi` (an index into [`Hull::points`]) given a facet it sees, and returns
    /// the range of the new facets' indices. Nothing changes when `seed` does not see it, nor
    /// on an error (a new facet numerically flat, or the horizon not closing).
    pub fn add(&mut self, pi: u32, seed: u32) -> Result<std::ops::Range<u32>, HullError> {
        let p = self.points[pi as usize];
        let start = self.facets.len() as u32;
        if !self.facets[seed as usize].alive || !self.sees(seed, &p) {
            return Ok(start..start);
        }
        self.stamp += 1;
        let stamp = self.stamp;
        self.seen.resize(self.facets.len(), 0);
        // Walk the seen facets.
        let mut stack = std::mem::take(&mut self.stack);
        let mut visible = std::mem::take(&mut self.replaced);
        let mut horizon = std::mem::take(&mut self.horizon);
        let mut open = std::mem::take(&mut self.open);
        stack.clear();
        visible.clear();
        horizon.clear();
        stack.push(seed);
        self.seen[seed as usize] = stamp;
        while let Some(f) = stack.pop() {
            visible.push(f);
            for k in 0..6 {
                let g = self.facets[f as usize].nb[k];
                if self.seen[g as usize] != stamp && self.sees(g, &p) {
                    self.seen[g as usize] = stamp;
                    stack.push(g);
                }
            }
        }
        // The horizon: ridges of seen facets whose neighbour is unseen.
        for &f in &visible {
            let facet = &self.facets[f as usize];
            for k in 0..6 {
                let g = facet.nb[k];
                if self.seen[g as usize] != stamp {
                    let mut ridge = [0u32; 5];
                    let mut n = 0;
                    for j in 0..6 {
                        if j != k {
                            ridge[n] = facet.v[j];
                            n += 1;
                        }
                    }
                    horizon.push((ridge, g, f));
                }
            }
        }
        // The new facets go straight onto the list; an error takes them off again.
        for (ridge, outer, inner) in &horizon {
            let v = [ridge[0], ridge[1], ridge[2], ridge[3], ridge[4], pi];
            let mut nb = [u32::MAX; 6];
            nb[5] = *outer;
            match self
                .cone_facet(v, nb, *inner, *outer)
                .or_else(|| self.make_facet(v, nb))
            {
                Some(f) => self.facets.push(f),
                None => {
                    self.facets.truncate(start as usize);
                    return Err(HullError::Degenerate);
                }
            }
        }
        // Stitch: the new facets pair up across ridges holding `pi`, keyed by the other four
        // vertices (sorted, each key exactly twice).
        let end = self.facets.len() as u32;
        open.reset(5 * (end - start) as usize);
        for a in start..end {
            for k in 0..5 {
                let mut key = [0u32; 4];
                let mut n = 0;
                for j in 0..5 {
                    if j != k {
                        key[n] = self.facets[a as usize].v[j];
                        n += 1;
                    }
                }
                key.sort_unstable();
                if let Some((b, kb)) = open.meet(key, a, k as u8) {
                    self.facets[a as usize].nb[k] = b;
                    self.facets[b as usize].nb[kb as usize] = a;
                }
            }
        }
        if open.unpaired != 0 {
            self.facets.truncate(start as usize);
            return Err(HullError::Degenerate);
        }
        for f in &visible {
            self.facets[*f as usize].alive = false;
        }
        // Point the unseen side's links at the new facets: across `ridge`, `outer`'s
        // link is the one opposite its vertex not on the ridge.
        for (a, (ridge, outer, _)) in horizon.iter().enumerate() {
            let o = &mut self.facets[*outer as usize];
            if let Some(k) = (0..6).find(|&k| !ridge.contains(&o.v[k])) {
                o.nb[k] = start + a as u32;
            }
        }
        self.replaced = visible;
        self.stack = stack;
        self.horizon = horizon;
        self.open = open;
        Ok(start..self.facets.len() as u32)
    }

    /// Adds every point but `skip` (quickhull's order: each facet keeps the points beyond it,
    /// the farthest of a facet's points is added next, and the points of the facets it
    /// replaces are handed to the new facets, since a point beyond a replaced facet and
    /// outside the new hull is beyond a new one), and returns how many were added. A point
    /// whose new facets would be numerically flat is left out (the hull stays that of the
    /// others: slightly smaller).
    pub fn add_all(&mut self, skip: &[u32]) -> usize {
        let mut outside: Vec<Vec<u32>> = vec![Vec::new(); self.facets.len()];
        for pi in 0..self.points.len() as u32 {
            if skip.contains(&pi) {
                continue;
            }
            let p = self.points[pi as usize];
            if let Some((f, _)) = self.facets().find(|(f, _)| self.sees(*f, &p)) {
                outside[f as usize].push(pi);
            }
        }
        let mut added = 0;
        let mut work: Vec<u32> = (0..outside.len() as u32)
            .filter(|&f| !outside[f as usize].is_empty())
            .collect();
        while let Some(f) = work.pop() {
            let f = f as usize;
            if !self.facets[f].alive || outside[f].is_empty() {
                continue;
            }
            let pts = std::mem::take(&mut outside[f]);
            let (far, _) = pts
                .iter()
                .map(|&q| (q, self.beyond(f as u32, &self.points[q as usize])))
                .fold(
                    (pts[0], f64::NEG_INFINITY),
                    |b, x| if x.1 > b.1 { x } else { b },
                );
            let new = match self.add(far, f as u32) {
                Ok(new) => new,
                Err(_) => {
                    // Leave the point out; the facet keeps the others.
                    outside[f] = pts.into_iter().filter(|&q| q != far).collect();
                    if !outside[f].is_empty() {
                        work.push(f as u32);
                    }
                    continue;
                }
            };
            added += 1;
            outside.resize(self.facets.len(), Vec::new());
            // Orphans: the points of every facet replaced.
            let mut orphans: Vec<u32> = pts.into_iter().filter(|&q| q != far).collect();
            for &g in &self.replaced {
                orphans.append(&mut outside[g as usize]);
            }
            for q in orphans {
                let p = self.points[q as usize];
                if let Some(g) = new.clone().find(|&g| self.sees(g, &p)) {
                    if outside[g as usize].is_empty() {
                        work.push(g);
                    }
                    outside[g as usize].push(q);
                }
            }
        }
        added
    }

    /// The hull's 6-volume: the sum over facets of the simplex each makes with the interior
    /// point, `|det(v_1 - c, …, v_6 - c)| / 6!`.
    pub fn volume(&self) -> f64 {
        let c = self.interior;
        self.facets()
            .map(|(_, f)| {
                let m: [P6; 6] = std::array::from_fn(|k| sub(&self.points[f.v[k] as usize], &c));
                det6(m).abs() / 720.0
            })
            .sum()
    }
}

/// How [`inradius`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// The bounds met the tolerance (or a facet proved to be on the set's boundary).
    Certified,
    /// The support function is 0 in `direction`: the origin is not inside the set.
    Open,
    /// The budget ran out (or the polytope could not grow): the bounds are what they are.
    Budget,
}

/// The result of [`inradius`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inradius {
    /// The least support value found, `σ(direction)`: an upper bound on the inradius.
    pub upper: f64,
    /// The nearest facet's distance: a lower bound (0 until the origin is inside).
    pub lower: f64,
    /// The unit direction of `upper` (for `Open`, the direction with `σ = 0`).
    pub direction: P6,
    pub outcome: Outcome,
    /// Support queries made.
    pub evaluations: usize,
}

/// A facet in the refinement's queue, nearest first.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Queued(f64, u32);
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Queued {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(self.1.cmp(&o.1))
    }
}

/// The radius of the largest ball about the origin inside a compact convex set given by its
/// support function, `r = min_{||u|| = 1} σ(u)`, by expanding-polytope refinement (van den
/// Bergen, "Proximity queries and penetration depth computation on 3D game objects", 2001):
/// the polytope's vertices are support points, so it lies inside the set and its nearest
/// facet's distance is a lower bound on `r`; `σ` of any unit direction is an upper bound.
/// Each step queries `σ` in the nearest facet's normal and adds the support point; it ends
/// when the bounds agree within `rel_tol`, when a facet's support point does not pass it (the
/// facet is on the boundary: the bounds meet), when `σ <= zero` in some direction (the origin
/// is not inside: `Open`), or after `max_evaluations` queries. `support(u)` returns `σ(u)`, a
/// point of the set attaining it, and an upper bound on `r` known at `u` (`σ(u)` itself, or
/// anything between `r` and it, such as the set's radial extent along `u`). Starts from the support points of `±e_i` (and of the 64
/// orthant diagonals when those are flat).
pub(crate) fn inradius(
    mut support: impl FnMut(&P6) -> (f64, P6, f64),
    zero: f64,
    rel_tol: f64,
    max_evaluations: usize,
) -> Inradius {
    let mut evaluations = 0usize;
    let mut upper = (f64::INFINITY, [0.0; 6]);
    let open = |direction: P6, evaluations| Inradius {
        upper: 0.0,
        lower: 0.0,
        direction,
        outcome: Outcome::Open,
        evaluations,
    };
    let mut starts: Vec<P6> = Vec::with_capacity(76);
    for i in 0..6 {
        for s in [1.0, -1.0] {
            let mut u = [0.0; 6];
            u[i] = s;
            starts.push(u);
        }
    }
    let c = 1.0 / 6f64.sqrt();
    for m in 0..64u32 {
        starts.push(std::array::from_fn(
            |i| if (m >> i) & 1 == 1 { c } else { -c },
        ));
    }
    let mut points = Vec::with_capacity(128);
    let mut hull = None;
    for (k, u) in starts.iter().enumerate() {
        let (h, x, bound) = support(u);
        evaluations += 1;
        if h <= zero {
            return open(*u, evaluations);
        }
        if bound < upper.0 {
            upper = (bound, *u);
        }
        points.push(x);
        if k == 11 || k == starts.len() - 1 {
            if let Ok(built) = Hull::simplex(points.clone()) {
                hull = Some(built);
                break;
            }
        }
    }
    // A set that does not span six dimensions has the origin on its boundary at best.
    let Some((mut hull, simplex)) = hull else {
        return open(upper.1, evaluations);
    };
    hull.add_all(&simplex);
    let mut queue: BinaryHeap<Reverse<Queued>> = hull
        .facets()
        .map(|(i, f)| Reverse(Queued(f.d, i)))
        .collect();
    let mut lower = 0.0;
    let done = |upper: (f64, P6), lower: f64, outcome, evaluations| Inradius {
        upper: upper.0,
        lower,
        direction: upper.1,
        outcome,
        evaluations,
    };
    while let Some(Reverse(Queued(d, f))) = queue.pop() {
        if !hull.is_alive(f) {
            continue;
        }
        lower = d.max(0.0);
        if d > 0.0 && upper.0 <= d * (1.0 + rel_tol) {
            return done(upper, d, Outcome::Certified, evaluations);
        }
        if evaluations >= max_evaluations {
            break;
        }
        let n = hull.facet(f).n;
        let (h, x, bound) = support(&n);
        evaluations += 1;
        if h <= zero {
            return open(n, evaluations);
        }
        if bound < upper.0 {
            upper = (bound, n);
        }
        if !hull.sees(f, &x) {
            // The set goes no further than this facet: it is on the boundary, `σ(n) = d`.
            if d > 0.0 {
                return done(upper, d.min(upper.0), Outcome::Certified, evaluations);
            }
            return open(n, evaluations);
        }
        hull.points.push(x);
        match hull.add(hull.points.len() as u32 - 1, f) {
            Ok(new) => {
                for i in new {
                    queue.push(Reverse(Queued(hull.facet(i).d, i)));
                }
            }
            Err(_) => break,
        }
    }
    done(upper, lower, Outcome::Budget, evaluations)
}

/// The determinant of six row vectors (LU with partial pivoting).
fn det6(mut m: [P6; 6]) -> f64 {
    let mut det = 1.0;
    for c in 0..6 {
        let p = (c..6)
            .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
            .unwrap_or(c);
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            det = -det;
        }
        det *= m[c][c];
        let pivot_row = m[c];
        for row in m.iter_mut().skip(c + 1) {
            let f = row[c] / pivot_row[c];
            for (x, p) in row.iter_mut().zip(&pivot_row).skip(c) {
                *x -= f * p;
            }
        }
    }
    det
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hull of the 6-cube's 64 corners (and points inside it): 12 facets' hyperplanes,
    /// each at distance 1, and volume 2⁶.
    #[test]
    fn hull_of_a_cube() {
        let mut pts: Vec<P6> = (0..64u32)
            .map(|m| std::array::from_fn(|i| if (m >> i) & 1 == 1 { 1.0 } else { -1.0 }))
            .collect();
        pts.push([0.1, -0.2, 0.3, 0.0, 0.5, -0.5]);
        let (mut hull, idx) = Hull::simplex(pts).unwrap();
        hull.add_all(&idx);
        let min_d = hull
            .facets()
            .map(|(_, f)| f.d)
            .fold(f64::INFINITY, f64::min);
        assert!((min_d - 1.0).abs() < 1e-12, "{min_d}");
        assert!((hull.volume() - 64.0).abs() < 1e-9, "{}", hull.volume());
        // Every facet normal is an axis (the cube's facets are triangulated).
        for (_, f) in hull.facets() {
            let big = f.n.iter().filter(|x| x.abs() > 1.0 - 1e-9).count();
            assert_eq!(big, 1, "{:?}", f.n);
        }
    }

    /// The cross-polytope (±e_i): 64 facets at distance 1/√6, volume 2⁶/6!.
    #[test]
    fn hull_of_a_cross_polytope() {
        let mut pts = Vec::new();
        for i in 0..6 {
            for s in [1.0, -1.0] {
                let mut p = [0.0; 6];
                p[i] = s;
                pts.push(p);
            }
        }
        let (mut hull, idx) = Hull::simplex(pts).unwrap();
        hull.add_all(&idx);
        assert_eq!(hull.facets().count(), 64);
        for (_, f) in hull.facets() {
            assert!((f.d - 1.0 / 6f64.sqrt()).abs() < 1e-12);
        }
        assert!((hull.volume() - 64.0 / 720.0).abs() < 1e-12);
    }

    #[test]
    fn flat_points_are_refused() {
        let pts: Vec<P6> = (0..20)
            .map(|i| {
                let t = i as f64;
                [t, t * t, 1.0 - t, 0.5 * t, 0.0, 2.0]
            })
            .collect();
        assert_eq!(Hull::simplex(pts).unwrap_err(), HullError::Flat);
    }
}
