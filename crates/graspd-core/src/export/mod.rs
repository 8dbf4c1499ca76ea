//! Export of grasp plans as glTF 2.0 binary files (`.glb`) for 3-D viewers.
//!
//! [`write_glb`] writes one scene: the object mesh and, per [`SceneGroup`] (typically one
//! per planned grasp, named e.g. `"grasp 1"`), a node with the group's pose whose children
//! are boxes (gripper fingers, palm, …) and small spheres (contact points, …).
//!
//! # Units and axes
//! Everything is in metres, as in glTF. Our object frame is Z-up while glTF is +Y-up, so
//! the single root node carries a rotation of -90° about X (object +Z → glTF +Y, object
//! +Y → glTF -Z); every other node is expressed in the object frame below that root, so
//! the object shows upright in viewers and the stored coordinates are the object's own.
//!
//! # Layout
//! * node 0, `"graspd"`: the root (Z-up → Y-up rotation), children: the object node, then
//!   one node per group in order;
//! * the object node (named after [`SceneMesh::name`]): f32 positions with exact
//!   `min`/`max`, u32 indices, no normals (viewers then shade flat per face);
//! * each group node: the group's translation and rotation quaternion; children: one node
//!   per box (a unit cube shared by all boxes — 24 vertices with flat face normals — with
//!   the box's translation and rotation and a scale of `2 * half_extents`), then one node
//!   per point (a unit icosphere shared by all points, 42 vertices, scaled by `radius`);
//! * one material per distinct colour (`pbrMetallicRoughness.baseColorFactor`, non-metal,
//!   double-sided, `alphaMode = "BLEND"` when alpha < 1), and one mesh per shared shape
//!   and colour, all meshes of a shape using the same accessors.
//!
//! Invalid input (non-finite or f32-overflowing coordinates, poses or sizes, negative
//! sizes, colours outside `[0, 1]`, out-of-range triangle indices) gives an
//! [`io::ErrorKind::InvalidInput`] error naming the offending item; nothing is written.

mod glb;
mod plan;
mod primitives;
mod scene;

use std::io::{self, Write};

use nalgebra::{Isometry3, Point3, Vector3};

use crate::mesh::RawMesh;

pub use plan::{mesh_glb, plan_glb, write_plan_glb};

/// The object to draw: a triangle mesh in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneMesh<'a> {
    /// Node and mesh name.
    pub name: &'a str,
    /// Vertex positions in the object frame, metres; must be finite and fit in f32.
    pub vertices: &'a [Point3<f64>],
    /// Triangles as 0-based, counter-clockwise (outward) vertex index triples. With none,
    /// the object node is written without a mesh.
    pub triangles: &'a [[u32; 3]],
    /// Linear RGBA base colour, each component in `[0, 1]`.
    pub color: [f32; 4],
}

impl<'a> SceneMesh<'a> {
    /// Borrows the vertices (metres) and triangles of `raw`.
    pub fn from_raw(name: &'a str, raw: &'a RawMesh, color: [f32; 4]) -> Self {
        SceneMesh {
            name,
            vertices: &raw.vertices,
            triangles: &raw.triangles,
            color,
        }
    }
}

/// An oriented box, e.g. a gripper finger or the palm.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneBox {
    /// Node name.
    pub name: String,
    /// Pose of the box centre (translation in metres) relative to its group's frame — the
    /// object frame when the group has no pose.
    pub pose: Isometry3<f64>,
    /// Half the box's edge lengths along its own x, y, z axes, metres; finite and `>= 0`.
    pub half_extents: Vector3<f64>,
    /// Linear RGBA base colour, each component in `[0, 1]`.
    pub color: [f32; 4],
}

/// A point marker drawn as a small sphere, e.g. a contact point.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenePoint {
    /// Node name.
    pub name: String,
    /// Centre in the object frame (not the group's), metres.
    pub position: Point3<f64>,
    /// Sphere radius, metres; finite and `>= 0`.
    pub radius: f64,
    /// Linear RGBA base colour, each component in `[0, 1]`.
    pub color: [f32; 4],
}

/// A named set of boxes and points sharing one node, e.g. one planned grasp, so a viewer
/// can show or hide it as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneGroup {
    /// Node name, e.g. `"grasp 1"`.
    pub name: String,
    /// The group frame in the object frame (translation in metres), e.g. the gripper pose;
    /// `None` for the object frame itself.
    pub pose: Option<Isometry3<f64>>,
    /// Boxes, each posed relative to the group frame.
    pub boxes: Vec<SceneBox>,
    /// Points, given in the object frame (their nodes are placed so that, under the group
    /// node, they land exactly there).
    pub points: Vec<ScenePoint>,
}

/// Encodes the scene as a complete GLB file in memory (see the [module docs](self) for the
/// layout).
///
/// # Errors
/// `InvalidInput`, naming the offending item, for non-finite input or anything else that
/// would make the file invalid (see the module docs), or if the file would exceed 4 GiB.
pub fn to_glb(object: &SceneMesh, groups: &[SceneGroup]) -> io::Result<Vec<u8>> {
    let (json, bin) = scene::build(object, groups)?;
    glb::assemble(&json, &bin)
}

/// Writes the scene as a GLB file to `w` (see the [module docs](self) for the layout).
/// The input is validated before anything is written.
///
/// # Errors
/// As [`to_glb`], plus any error of `w`.
pub fn write_glb(object: &SceneMesh, groups: &[SceneGroup], mut w: impl Write) -> io::Result<()> {
    let bytes = to_glb(object, groups)?;
    w.write_all(&bytes)?;
    w.flush()
}
