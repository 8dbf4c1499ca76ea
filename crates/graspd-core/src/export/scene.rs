//! Validates a grasp scene and lays it out as glTF JSON plus a BIN buffer.

use std::collections::HashMap;
use std::f64::consts::FRAC_1_SQRT_2;
use std::io;

use nalgebra::{Isometry3, Point3, Vector3};
use serde_json::{json, Map, Value};

use super::glb::BinBuilder;
use super::primitives::{unit_cube, unit_icosphere, Geometry};
use super::{SceneGroup, SceneMesh};

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// `[r, g, b, a]` must be finite and within `[0, 1]` (the schema's range for
/// `baseColorFactor`).
fn check_color(what: &str, c: [f32; 4]) -> io::Result<()> {
    if c.iter().all(|v| (0.0..=1.0).contains(v)) {
        Ok(())
    } else {
        Err(invalid(format!(
            "{what}: colour {c:?} must have 4 finite components in [0, 1]"
        )))
    }
}

/// Narrows a point or vector to f32, failing if any component is, or becomes, non-finite.
fn to_f32(what: &str, v: &Vector3<f64>) -> io::Result<[f32; 3]> {
    let out = [v.x as f32, v.y as f32, v.z as f32];
    if out.iter().all(|c| c.is_finite()) {
        Ok(out)
    } else {
        Err(invalid(format!(
            "{what} [{}, {}, {}] is not finite (or overflows f32)",
            v.x, v.y, v.z
        )))
    }
}

/// glTF `translation` and unit `rotation` (`[x, y, z, w]`) of a pose, or an error if it
/// is non-finite or its quaternion has zero norm.
fn trs(what: &str, pose: &Isometry3<f64>) -> io::Result<([f64; 3], [f64; 4])> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion().coords; // [i, j, k, w] = glTF's [x, y, z, w]
    let n = q.norm();
    if !t.iter().chain(q.iter()).all(|c| c.is_finite()) || n == 0.0 {
        return Err(invalid(format!(
            "{what}: pose is not finite (translation {:?}, quaternion [x, y, z, w] {:?})",
            t.as_slice(),
            q.as_slice()
        )));
    }
    let q = q / n;
    Ok(([t.x, t.y, t.z], [q.x, q.y, q.z, q.w]))
}

/// Components finite and `>= 0`, as needed for a node `scale`.
fn check_size(what: &str, v: &[f64]) -> io::Result<()> {
    if v.iter().all(|c| c.is_finite() && *c >= 0.0) {
        Ok(())
    } else {
        Err(invalid(format!("{what} {v:?} must be finite and >= 0")))
    }
}

/// One shared primitive geometry and the mesh made for each colour that uses it.
struct Shared {
    name: &'static str,
    geometry: Geometry,
    accessors: Option<(usize, usize, usize)>, // POSITION, NORMAL, indices
    mesh_by_material: HashMap<usize, usize>,
}

impl Shared {
    fn new(name: &'static str, geometry: Geometry) -> Self {
        Shared {
            name,
            geometry,
            accessors: None,
            mesh_by_material: HashMap::new(),
        }
    }
}

/// Builder state for one scene.
#[derive(Default)]
struct Doc {
    bin: BinBuilder,
    nodes: Vec<Value>,
    meshes: Vec<Value>,
    materials: Vec<Value>,
    material_by_color: HashMap<[u32; 4], usize>,
}

impl Doc {
    /// The material for `color`, made on first use.
    fn material(&mut self, color: [f32; 4]) -> usize {
        let key = color.map(f32::to_bits);
        if let Some(&m) = self.material_by_color.get(&key) {
            return m;
        }
        let mut mat = json!({
            "name": format!("rgba {} {} {} {}", color[0], color[1], color[2], color[3]),
            "pbrMetallicRoughness": {
                "baseColorFactor": color.map(f64::from),
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8,
            },
            // Loaded meshes are not always consistently oriented; show both sides.
            "doubleSided": true,
        });
        if color[3] < 1.0 {
            mat["alphaMode"] = json!("BLEND");
        }
        self.materials.push(mat);
        self.material_by_color.insert(key, self.materials.len() - 1);
        self.materials.len() - 1
    }

    /// The mesh drawing `shared` in `color`, made on first use; all such meshes share the
    /// same accessors.
    fn shared_mesh(&mut self, shared: &mut Shared, color: [f32; 4]) -> usize {
        let material = self.material(color);
        if let Some(&m) = shared.mesh_by_material.get(&material) {
            return m;
        }
        let (pos, nrm, idx) = *shared.accessors.get_or_insert_with(|| {
            let g = &shared.geometry;
            (
                self.bin.vec3(&g.positions, true),
                self.bin.vec3(&g.normals, false),
                self.bin.indices(&g.indices),
            )
        });
        self.meshes.push(json!({
            "name": format!("{} {}", shared.name, shared.mesh_by_material.len() + 1),
            "primitives": [{
                "attributes": { "POSITION": pos, "NORMAL": nrm },
                "indices": idx,
                "material": material,
                "mode": 4,
            }],
        }));
        shared
            .mesh_by_material
            .insert(material, self.meshes.len() - 1);
        self.meshes.len() - 1
    }

    fn node(&mut self, node: Value) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }
}

/// The object's node (with its mesh, if it has any triangle), after validating it.
fn object_node(doc: &mut Doc, object: &SceneMesh) -> io::Result<usize> {
    let what = format!("object '{}'", object.name);
    check_color(&what, object.color)?;
    let positions = object
        .vertices
        .iter()
        .enumerate()
        .map(|(i, p)| to_f32(&format!("{what}: vertex {i}"), &p.coords))
        .collect::<io::Result<Vec<_>>>()?;
    let mut indices = Vec::with_capacity(object.triangles.len() * 3);
    for (f, t) in object.triangles.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(invalid(format!(
                "{what}: triangle {f} uses vertex {i} but there are only {} vertices",
                positions.len()
            )));
        }
        indices.extend_from_slice(t);
    }
    let mut node = json!({ "name": object.name });
    if !indices.is_empty() {
        let material = doc.material(object.color);
        let pos = doc.bin.vec3(&positions, true);
        let idx = doc.bin.indices(&indices);
        // No NORMAL: viewers must then shade with flat face normals (glTF 2.0 §3.7.2.1).
        doc.meshes.push(json!({
            "name": object.name,
            "primitives": [{
                "attributes": { "POSITION": pos },
                "indices": idx,
                "material": material,
                "mode": 4,
            }],
        }));
        node["mesh"] = json!(doc.meshes.len() - 1);
    }
    Ok(doc.node(node))
}

/// The group's node and its children, after validating them.
fn group_node(
    doc: &mut Doc,
    group: &SceneGroup,
    cube: &mut Shared,
    sphere: &mut Shared,
) -> io::Result<usize> {
    let gwhat = format!("group '{}'", group.name);
    let mut node = json!({ "name": group.name });
    let pose = match &group.pose {
        Some(p) => {
            let (t, r) = trs(&gwhat, p)?;
            node["translation"] = json!(t);
            node["rotation"] = json!(r);
            *p
        }
        None => Isometry3::identity(),
    };
    let mut children = Vec::with_capacity(group.boxes.len() + group.points.len());
    for b in &group.boxes {
        let what = format!("{gwhat}: box '{}'", b.name);
        check_color(&what, b.color)?;
        let (t, r) = trs(&what, &b.pose)?;
        check_size(&format!("{what}: half_extents"), b.half_extents.as_slice())?;
        let scale = (2.0 * b.half_extents).map(|c| c as f32);
        if !scale.iter().all(|c| c.is_finite()) {
            return Err(invalid(format!("{what}: half_extents overflow f32")));
        }
        let mesh = doc.shared_mesh(cube, b.color);
        children.push(doc.node(json!({
            "name": b.name,
            "mesh": mesh,
            "translation": t,
            "rotation": r,
            "scale": ([scale.x, scale.y, scale.z].map(f64::from)),
        })));
    }
    for p in &group.points {
        let what = format!("{gwhat}: point '{}'", p.name);
        check_color(&what, p.color)?;
        to_f32(&format!("{what}: position"), &p.position.coords)?;
        check_size(&format!("{what}: radius"), &[p.radius])?;
        let r = p.radius as f32;
        if !r.is_finite() {
            return Err(invalid(format!("{what}: radius overflows f32")));
        }
        // Points are given in the object frame; the node is a child of the group.
        let local: Point3<f64> = pose.inverse_transform_point(&p.position);
        let local32 = to_f32(
            &format!("{what}: position in the group frame"),
            &local.coords,
        )?;
        let mesh = doc.shared_mesh(sphere, p.color);
        children.push(doc.node(json!({
            "name": p.name,
            "mesh": mesh,
            "translation": local32.map(f64::from),
            "scale": ([r, r, r].map(f64::from)),
        })));
    }
    if !children.is_empty() {
        node["children"] = json!(children);
    }
    Ok(doc.node(node))
}

/// The full glTF JSON document and its BIN buffer.
pub(crate) fn build(object: &SceneMesh, groups: &[SceneGroup]) -> io::Result<(Vec<u8>, Vec<u8>)> {
    let mut doc = Doc::default();
    // Node 0: the root, turning the Z-up object frame into glTF's Y-up (-90° about X).
    let root = doc.node(json!({
        "name": "graspd",
        "rotation": [-FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2],
    }));
    let mut children = vec![object_node(&mut doc, object)?];
    let mut cube = Shared::new("box", unit_cube());
    let mut sphere = Shared::new("point", unit_icosphere());
    for g in groups {
        children.push(group_node(&mut doc, g, &mut cube, &mut sphere)?);
    }
    doc.nodes[root]["children"] = json!(children);

    let mut top = Map::new();
    top.insert(
        "asset".into(),
        json!({ "version": "2.0", "generator": "graspd" }),
    );
    top.insert("scene".into(), json!(0));
    top.insert(
        "scenes".into(),
        json!([{ "name": "graspd", "nodes": [root] }]),
    );
    top.insert("nodes".into(), Value::Array(doc.nodes));
    // Arrays must be absent rather than empty (the schema's minItems is 1).
    for (key, list) in [
        ("meshes", doc.meshes),
        ("materials", doc.materials),
        ("accessors", doc.bin.accessors),
        ("bufferViews", doc.bin.views),
    ] {
        if !list.is_empty() {
            top.insert(key.into(), Value::Array(list));
        }
    }
    if !doc.bin.bin.is_empty() {
        top.insert(
            "buffers".into(),
            json!([{ "byteLength": doc.bin.bin.len() }]),
        );
    }
    let json = serde_json::to_vec(&Value::Object(top)).map_err(io::Error::other)?;
    Ok((json, doc.bin.bin))
}
