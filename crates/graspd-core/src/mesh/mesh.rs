//! [`Mesh`]: the processed, queryable mesh used by the rest of the crate.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

use super::error::MeshError;
use super::load::{self, LoadOptions};
use super::mass::{mass_properties, MassProperties};
use super::raw::RawMesh;
use super::repair::{flush_tiny, repair, RepairOptions};
use super::report::{thousands, units_warning, BoundingBox, MeshReport};
use super::surface_tree::SurfaceTree;
use super::topology::EdgeTable;

/// A repaired triangle mesh in metres: welded, without degenerate (repeated-vertex) or duplicate
/// triangles (slivers of three collinear vertices stay: they close T-junctions), consistently
/// oriented with outward normals (where the surface allows), with a BVH for
/// queries, per-triangle normals and areas, mass properties and a [`MeshReport`].
///
/// Immutable, `Send + Sync`; share it with `Arc<Mesh>`.
#[derive(Clone)]
pub struct Mesh {
    pub(crate) trimesh: TriMesh,
    /// Unit outward normal per triangle.
    pub(crate) normals: Vec<Vector3<f64>>,
    /// Area per triangle (m²).
    pub(crate) areas: Vec<f64>,
    /// `cumulative_area[i]` = total area of triangles `0..=i` (m²).
    pub(crate) cumulative_area: Vec<f64>,
    /// Triangles around each vertex: `vertex_triangles[offsets[v]..offsets[v + 1]]`.
    pub(crate) vertex_offsets: Vec<u32>,
    pub(crate) vertex_triangles: Vec<u32>,
    /// The triangles' tree with per-node area, centroid and normal cone (for contact patches).
    pub(crate) surface_tree: SurfaceTree,
    mass: MassProperties,
    report: MeshReport,
    repair_warnings: Vec<String>,
    name: Option<String>,
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mesh")
            .field("name", &self.name)
            .field("triangles", &self.report.triangles)
            .field("vertices", &self.report.vertices)
            .field("watertight", &self.report.watertight)
            .field("volume", &self.report.volume)
            .finish_non_exhaustive()
    }
}

impl Mesh {
    /// Repairs `raw` (coordinates in metres) and builds the query structures.
    ///
    /// # Errors
    /// [`MeshError::NoTriangles`], [`MeshError::NonFinite`], [`MeshError::IndexOutOfRange`]
    /// for invalid input, [`MeshError::AllDegenerate`] if nothing is left after repair.
    pub fn from_raw(raw: RawMesh, opts: &RepairOptions) -> Result<Mesh, MeshError> {
        let repaired = repair(raw, opts)?;
        Mesh::from_parts(
            repaired.vertices,
            repaired.triangles,
            repaired.warnings,
            None,
        )
    }

    /// Loads (see [`load::load_bytes`]) and repairs with default [`RepairOptions`].
    /// The mesh is named `opts.name`.
    ///
    /// # Errors
    /// As [`load::load_bytes`] and [`Mesh::from_raw`].
    ///
    /// # Example
    ///
    /// A corner tetrahedron with 10 mm legs, as OBJ text in millimetres (the format is
    /// detected from the content; one face is wound inwards, which repair turns outwards):
    ///
    /// ```
    /// use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, Units};
    ///
    /// let obj = "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\n\
    ///            f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 4 3\n";
    /// let opts = LoadOptions {
    ///     units: Units::Mm,
    ///     name: Some("tetra.obj".into()),
    ///     ..LoadOptions::default()
    /// };
    /// let mesh = Mesh::load_bytes(obj.as_bytes(), &opts).unwrap();
    /// assert_eq!(MeshFormat::detect(obj.as_bytes(), None).unwrap(), MeshFormat::Obj);
    /// assert_eq!(mesh.name(), Some("tetra.obj"));
    /// let report = mesh.report();
    /// assert_eq!((report.vertices, report.triangles), (4, 4));
    /// assert!(report.watertight);
    /// // Read in metres: volume a³/6 and centre of mass (a/4, a/4, a/4) with a = 0.01 m.
    /// assert!((report.volume - 0.01f64.powi(3) / 6.0).abs() < 1e-15);
    /// for c in report.center_of_mass {
    ///     assert!((c - 0.0025).abs() < 1e-12);
    /// }
    /// ```
    pub fn load_bytes(bytes: &[u8], opts: &LoadOptions) -> Result<Mesh, MeshError> {
        let raw = load::load_bytes(bytes, opts)?;
        Ok(Mesh::from_raw(raw, &RepairOptions::default())?.named(opts.name.clone()))
    }

    /// Loads a file (see [`load::load_path`]) and repairs with default [`RepairOptions`].
    /// The mesh is named `opts.name`, or else the file name.
    ///
    /// # Errors
    /// As [`load::load_path`] and [`Mesh::from_raw`].
    pub fn load_path(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<Mesh, MeshError> {
        let path = path.as_ref();
        let raw = load::load_path(path, opts)?;
        let name = opts
            .name
            .clone()
            .or_else(|| path.file_name().map(|n| n.to_string_lossy().into_owned()));
        Ok(Mesh::from_raw(raw, &RepairOptions::default())?.named(name))
    }

    /// Builds a mesh from an already repaired triangle list.
    pub(crate) fn from_parts(
        mut vertices: Vec<Point3<f64>>,
        triangles: Vec<[u32; 3]>,
        repair_warnings: Vec<String>,
        name: Option<String>,
    ) -> Result<Mesh, MeshError> {
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles {
                format: None,
                vertices: vertices.len(),
            });
        }
        flush_tiny(&mut vertices);
        let n = triangles.len();
        let mut normals = Vec::with_capacity(n);
        let mut areas = Vec::with_capacity(n);
        let mut cumulative_area = Vec::with_capacity(n);
        let mut total = 0.0;
        let mut degree = vec![0u32; vertices.len() + 1];
        for tri in &triangles {
            let p = |k: usize| {
                vertices
                    .get(tri[k] as usize)
                    .copied()
                    .unwrap_or_else(Point3::origin)
            };
            let cross = (p(1) - p(0)).cross(&(p(2) - p(0)));
            // A sliver (three collinear vertices, up to rounding: height below 1e-12 of its
            // longest edge) has no area and no normal; it is never sampled.
            let longest2 = [(0, 1), (1, 2), (2, 0)]
                .iter()
                .map(|&(i, j)| (p(j) - p(i)).norm_squared())
                .fold(0.0, f64::max);
            let twice_area = cross.norm();
            let twice_area = if twice_area > 1e-12 * longest2 {
                twice_area
            } else {
                0.0
            };
            normals.push(if twice_area > 0.0 {
                cross / twice_area
            } else {
                Vector3::zeros()
            });
            areas.push(twice_area / 2.0);
            total += twice_area / 2.0;
            cumulative_area.push(total);
            for &v in tri {
                if let Some(d) = degree.get_mut(v as usize + 1) {
                    *d += 1;
                }
            }
        }
        // Vertex -> triangle table (CSR).
        for i in 1..degree.len() {
            degree[i] += degree[i - 1];
        }
        let vertex_offsets = degree;
        let mut fill = vertex_offsets.clone();
        let mut vertex_triangles = vec![0u32; 3 * n];
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                if let Some(slot) = fill.get_mut(v as usize) {
                    if let Some(dst) = vertex_triangles.get_mut(*slot as usize) {
                        *dst = t as u32;
                    }
                    *slot += 1;
                }
            }
        }

        let stats = EdgeTable::new(&triangles).stats(n);
        let mass = mass_properties(&vertices, &triangles);

        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for p in &vertices {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        let bounding_box = BoundingBox {
            min: lo.into(),
            max: hi.into(),
        };

        let mut warnings = repair_warnings.clone();
        if !stats.watertight() {
            let mut parts = Vec::new();
            if stats.boundary > 0 {
                parts.push(format!("{} boundary edges", thousands(stats.boundary)));
            }
            if stats.non_manifold > 0 {
                parts.push(format!(
                    "{} non-manifold edges (shared by 3+ triangles)",
                    thousands(stats.non_manifold)
                ));
            }
            if stats.misoriented > 0 {
                parts.push(format!(
                    "{} edges between oppositely oriented triangles",
                    thousands(stats.misoriented)
                ));
            }
            warnings.push(format!("mesh is not watertight: {}", parts.join(", ")));
            if mass.solid {
                warnings.push(
                    "volume, centre of mass and inertia are approximate because the mesh is not closed"
                        .to_string(),
                );
            }
        }
        if !mass.solid {
            warnings.push(
                "mesh encloses no volume: centre of mass and inertia are those of its surface (thin shell)"
                    .to_string(),
            );
        }
        let largest = bounding_box.extents().into_iter().fold(0.0, f64::max);
        warnings.extend(units_warning(largest));

        let inertia = mass.inertia_per_kg;
        let report = MeshReport {
            triangles: n,
            vertices: vertices.len(),
            components: stats.components,
            watertight: stats.watertight(),
            bounding_box,
            area: total,
            volume: mass.volume,
            center_of_mass: mass.center_of_mass.coords.into(),
            inertia: [
                [inertia[(0, 0)], inertia[(0, 1)], inertia[(0, 2)]],
                [inertia[(1, 0)], inertia[(1, 1)], inertia[(1, 2)]],
                [inertia[(2, 0)], inertia[(2, 1)], inertia[(2, 2)]],
            ],
            warnings,
        };

        let surface_tree = SurfaceTree::new(&vertices, &triangles, &normals, &areas);
        let trimesh = TriMesh::with_flags(vertices, triangles, TriMeshFlags::ORIENTED)
            .map_err(|_| MeshError::AllDegenerate { dropped: 0 })?;
        Ok(Mesh {
            trimesh,
            normals,
            areas,
            cumulative_area,
            vertex_offsets,
            vertex_triangles,
            surface_tree,
            mass,
            report,
            repair_warnings,
            name,
        })
    }

    fn named(mut self, name: Option<String>) -> Mesh {
        self.name = name;
        self
    }

    /// The same mesh moved by a rigid motion (vertices, normals, BVH, mass properties and
    /// report are recomputed; repair is not redone). A non-finite `iso` returns an unchanged
    /// copy.
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Mesh {
        let finite = iso.translation.vector.iter().all(|c| c.is_finite())
            && iso.rotation.coords.iter().all(|c| c.is_finite());
        if !finite {
            return self.clone();
        }
        let vertices = self.vertices().iter().map(|p| iso * p).collect();
        Mesh::from_parts(
            vertices,
            self.triangles().to_vec(),
            self.repair_warnings.clone(),
            self.name.clone(),
        )
        .unwrap_or_else(|_| self.clone())
    }

    /// The parry3d triangle mesh (with its BVH and pseudo-normals), for other parry queries.
    pub fn trimesh(&self) -> &parry3d_f64::shape::TriMesh {
        &self.trimesh
    }

    /// Vertex positions (m).
    pub fn vertices(&self) -> &[Point3<f64>] {
        self.trimesh.vertices()
    }

    /// Triangles as vertex index triples, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        self.trimesh.indices()
    }

    /// The description of this mesh.
    pub fn report(&self) -> &MeshReport {
        &self.report
    }

    /// Volume, centre of mass and inertia per kg (see [`MassProperties`]).
    pub fn mass_properties(&self) -> &MassProperties {
        &self.mass
    }

    /// The name given at load (or the file name), if any.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// Unit outward normal of triangle `i`, or `None` if there is no such triangle.
    pub fn triangle_normal(&self, i: u32) -> Option<Vector3<f64>> {
        self.normals.get(i as usize).copied()
    }

    /// Area of triangle `i` (m²), or `None` if there is no such triangle.
    pub fn triangle_area(&self, i: u32) -> Option<f64> {
        self.areas.get(i as usize).copied()
    }

    /// Unit outward normals of all triangles, indexed like [`Mesh::triangles`]; zero for a
    /// sliver (three collinear vertices, kept to close a T-junction).
    pub fn triangle_normals(&self) -> &[Vector3<f64>] {
        &self.normals
    }

    /// Areas of all triangles (m²), indexed like [`Mesh::triangles`].
    pub fn triangle_areas(&self) -> &[f64] {
        &self.areas
    }

    /// Total surface area (m²).
    pub fn area(&self) -> f64 {
        self.report.area
    }

    /// Whether every edge is shared by exactly two oppositely oriented triangles.
    pub fn is_watertight(&self) -> bool {
        self.report.watertight
    }

    /// The triangles that use vertex `v` (empty if there is no such vertex).
    pub fn vertex_triangles(&self, v: u32) -> &[u32] {
        let (Some(&a), Some(&b)) = (
            self.vertex_offsets.get(v as usize),
            self.vertex_offsets.get(v as usize + 1),
        ) else {
            return &[];
        };
        self.vertex_triangles
            .get(a as usize..b as usize)
            .unwrap_or(&[])
    }

    /// A copy of the vertices and triangles, e.g. for the writers in [`super::write`].
    pub fn to_raw(&self) -> RawMesh {
        RawMesh {
            vertices: self.vertices().to_vec(),
            triangles: self.triangles().to_vec(),
        }
    }
}
