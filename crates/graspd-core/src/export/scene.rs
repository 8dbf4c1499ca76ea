//! Validates a grasp scene and lays it out as glTF JSON plus a BIN buffer.

use std::collections::{BTreeMap, HashMap};
use std::f64::consts::FRAC_1_SQRT_2;
use std::io;

use gltf_json::material::{AlphaMode, PbrBaseColorFactor, PbrMetallicRoughness, StrengthFactor};
use gltf_json::mesh::{Mode, Primitive, Semantic};
use gltf_json::scene::UnitQuaternion;
use gltf_json::validation::Checked::Valid;
use gltf_json::{Accessor, Asset, Index, Material, Mesh, Node, Root, Scene};
use nalgebra::{Isometry3, Point3, Vector3};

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

/// glTF `translation` and unit `rotation` (`[x, y, z, w]`) of a pose, in f32 as stored, or
/// an error if it is non-finite, overflows f32 or its quaternion has zero norm.
fn trs(what: &str, pose: &Isometry3<f64>) -> io::Result<([f32; 3], UnitQuaternion)> {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion().coords; // [i, j, k, w] = glTF's [x, y, z, w]
    let n = q.norm();
    let t32 = [t.x, t.y, t.z].map(|c| c as f32);
    if !t32.iter().all(|c| c.is_finite()) || !q.iter().all(|c| c.is_finite()) || n == 0.0 {
        return Err(invalid(format!(
            "{what}: pose is not finite or overflows f32 (translation {:?}, quaternion [x, y, z, w] {:?})",
            t.as_slice(),
            q.as_slice()
        )));
    }
    let q = q / n;
    Ok((t32, UnitQuaternion([q.x, q.y, q.z, q.w].map(|c| c as f32))))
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
    /// `POSITION`, `NORMAL` and the indices, once written.
    accessors: Option<(Index<Accessor>, Index<Accessor>, Index<Accessor>)>,
    mesh_by_material: HashMap<Index<Material>, Index<Mesh>>,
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

/// A mesh of one triangle-list primitive (`mode` 4, the default) drawn in `material`, with
/// vertex `normal`s when given (viewers shade flat per face otherwise, glTF 2.0 §3.7.2.1).
fn triangle_mesh(
    name: String,
    position: Index<Accessor>,
    normal: Option<Index<Accessor>>,
    indices: Index<Accessor>,
    material: Index<Material>,
) -> Mesh {
    let mut attributes = BTreeMap::from([(Valid(Semantic::Positions), position)]);
    if let Some(n) = normal {
        attributes.insert(Valid(Semantic::Normals), n);
    }
    Mesh {
        name: Some(name),
        primitives: vec![Primitive {
            attributes,
            indices: Some(indices),
            material: Some(material),
            mode: Valid(Mode::Triangles),
            targets: None,
            extensions: None,
            extras: Default::default(),
        }],
        weights: None,
        extensions: None,
        extras: Default::default(),
    }
}

/// A node named `name` with no transform, mesh or children yet.
fn named_node(name: &str) -> Node {
    Node {
        name: Some(name.to_string()),
        ..Node::default()
    }
}

/// Builder state for one scene.
#[derive(Default)]
struct Doc {
    bin: BinBuilder,
    nodes: Vec<Node>,
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    material_by_color: HashMap<[u32; 4], Index<Material>>,
}

impl Doc {
    /// The material for `color`, made on first use: non-metal, roughness 0.8, double-sided,
    /// blended when `color`'s alpha is below 1.
    fn material(&mut self, color: [f32; 4]) -> Index<Material> {
        let key = color.map(f32::to_bits);
        if let Some(&m) = self.material_by_color.get(&key) {
            return m;
        }
        let material = Material {
            name: Some(format!(
                "rgba {} {} {} {}",
                color[0], color[1], color[2], color[3]
            )),
            pbr_metallic_roughness: PbrMetallicRoughness {
                base_color_factor: PbrBaseColorFactor(color),
                metallic_factor: StrengthFactor(0.0),
                roughness_factor: StrengthFactor(0.8),
                ..PbrMetallicRoughness::default()
            },
            // Loaded meshes are not always consistently oriented; show both sides.
            double_sided: true,
            alpha_mode: Valid(if color[3] < 1.0 {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            }),
            ..Material::default()
        };
        let m = Index::push(&mut self.materials, material);
        self.material_by_color.insert(key, m);
        m
    }

    /// The mesh drawing `shared` in `color`, made on first use; all such meshes share the
    /// same accessors.
    fn shared_mesh(&mut self, shared: &mut Shared, color: [f32; 4]) -> Index<Mesh> {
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
        let name = format!("{} {}", shared.name, shared.mesh_by_material.len() + 1);
        let m = Index::push(
            &mut self.meshes,
            triangle_mesh(name, pos, Some(nrm), idx, material),
        );
        shared.mesh_by_material.insert(material, m);
        m
    }

    fn node(&mut self, node: Node) -> Index<Node> {
        Index::push(&mut self.nodes, node)
    }
}

/// The object's node (with its mesh, if it has any triangle), after validating it.
fn object_node(doc: &mut Doc, object: &SceneMesh) -> io::Result<Index<Node>> {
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
    let mut node = named_node(object.name);
    if !indices.is_empty() {
        let material = doc.material(object.color);
        let pos = doc.bin.vec3(&positions, true);
        let idx = doc.bin.indices(&indices);
        // No NORMAL: viewers must then shade with flat face normals (glTF 2.0 §3.7.2.1).
        let mesh = triangle_mesh(object.name.to_string(), pos, None, idx, material);
        node.mesh = Some(Index::push(&mut doc.meshes, mesh));
    }
    Ok(doc.node(node))
}

/// The group's node and its children, after validating them.
fn group_node(
    doc: &mut Doc,
    group: &SceneGroup,
    cube: &mut Shared,
    sphere: &mut Shared,
) -> io::Result<Index<Node>> {
    let gwhat = format!("group '{}'", group.name);
    let mut node = named_node(&group.name);
    let pose = match &group.pose {
        Some(p) => {
            let (t, r) = trs(&gwhat, p)?;
            node.translation = Some(t);
            node.rotation = Some(r);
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
        children.push(doc.node(Node {
            mesh: Some(mesh),
            translation: Some(t),
            rotation: Some(r),
            scale: Some([scale.x, scale.y, scale.z]),
            ..named_node(&b.name)
        }));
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
        children.push(doc.node(Node {
            mesh: Some(mesh),
            translation: Some(local32),
            scale: Some([r, r, r]),
            ..named_node(&p.name)
        }));
    }
    if !children.is_empty() {
        node.children = Some(children);
    }
    Ok(doc.node(node))
}

/// The full glTF JSON document and its BIN buffer.
pub(crate) fn build(object: &SceneMesh, groups: &[SceneGroup]) -> io::Result<(Vec<u8>, Vec<u8>)> {
    let mut doc = Doc::default();
    // Node 0: the root, turning the Z-up object frame into glTF's Y-up (-90° about X).
    let root = doc.node(Node {
        rotation: Some(UnitQuaternion(
            [-FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2].map(|c| c as f32),
        )),
        ..named_node("graspd")
    });
    let mut children = vec![object_node(&mut doc, object)?];
    let mut cube = Shared::new("box", unit_cube());
    let mut sphere = Shared::new("point", unit_icosphere());
    for g in groups {
        children.push(group_node(&mut doc, g, &mut cube, &mut sphere)?);
    }
    doc.nodes[root.value()].children = Some(children);

    // Empty arrays are left out when serialised (the schema's minItems is 1).
    let gltf = Root {
        asset: Asset {
            generator: Some("graspd".to_string()),
            ..Asset::default() // version 2.0
        },
        scene: Some(Index::new(0)),
        scenes: vec![Scene {
            name: Some("graspd".to_string()),
            nodes: vec![root],
            extensions: None,
            extras: Default::default(),
        }],
        buffers: doc.bin.buffers(),
        nodes: doc.nodes,
        meshes: doc.meshes,
        materials: doc.materials,
        accessors: doc.bin.accessors,
        buffer_views: doc.bin.views,
        ..Root::default()
    };
    let json = gltf.to_vec().map_err(io::Error::other)?;
    Ok((json, doc.bin.bin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn poses_must_fit_f32() {
        let object = SceneMesh {
            name: "empty",
            vertices: &[],
            triangles: &[],
            color: [1.0; 4],
        };
        let group = |x: f64| SceneGroup {
            name: "g".into(),
            pose: Some(Isometry3::from_parts(
                Translation3::new(x, 0.0, 0.0),
                Default::default(),
            )),
            boxes: Vec::new(),
            points: Vec::new(),
        };
        // Finite in f64, infinite once narrowed to the f32 glTF stores.
        let err = build(&object, &[group(1e300)]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("group 'g': pose"), "{err}");
        let (json, _) = build(&object, &[group(0.25)]).unwrap();
        let doc: gltf_json::Root = serde_json::from_slice(&json).unwrap();
        assert_eq!(doc.nodes[2].translation, Some([0.25, 0.0, 0.0]));
    }
}
