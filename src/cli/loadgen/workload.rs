//! What the load generator sends: the operations and their mix, the generated meshes, the
//! score grasps and plan settings, and the distinct mesh files of the upload operation.

use graspd_core::mesh::{write_obj, RawMesh};
use graspd_core::shapes;
use nalgebra::Vector3;
use rand::Rng;
use std::sync::atomic::{AtomicU64, Ordering};

/// One kind of request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Operation {
    /// Score grasps on a stored mesh (`ScoreGrasps`, `POST /v1/meshes/{id}/score`).
    Score,
    /// Plan grasps on a stored mesh, to the summary (`PlanGrasps`, `POST /v1/meshes/{id}/plan`).
    Plan,
    /// Upload a new mesh file (`UploadMesh`, `POST /v1/meshes`).
    Upload,
}

impl Operation {
    /// Every operation, in report order.
    pub const ALL: [Operation; 3] = [Operation::Score, Operation::Plan, Operation::Upload];

    /// The name in reports and in `--mix`.
    pub fn name(self) -> &'static str {
        match self {
            Operation::Score => "score",
            Operation::Plan => "plan",
            Operation::Upload => "upload",
        }
    }
}

/// Weights of the operations (`score=80,plan=10,upload=10`).
#[derive(Debug, Clone, PartialEq)]
pub struct Mix {
    weights: Vec<(Operation, u32)>,
    total: u32,
}

impl Mix {
    /// Only `op`.
    pub fn only(op: Operation) -> Mix {
        Mix {
            weights: vec![(op, 1)],
            total: 1,
        }
    }

    /// The operations with a positive weight.
    pub fn operations(&self) -> impl Iterator<Item = Operation> + '_ {
        self.weights.iter().map(|(op, _)| *op)
    }

    /// Draws an operation with probability proportional to its weight.
    pub fn pick(&self, rng: &mut impl Rng) -> Operation {
        if self.weights.len() == 1 {
            return self.weights[0].0;
        }
        let mut x = rng.random_range(0..self.total);
        for (op, w) in &self.weights {
            if x < *w {
                return *op;
            }
            x -= w;
        }
        self.weights[self.weights.len() - 1].0
    }
}

/// Parses `--mix`: comma-separated `operation=weight` (integer weights; absent operations
/// get 0).
pub fn parse_mix(s: &str) -> Result<Mix, String> {
    let mut weights: Vec<(Operation, u32)> = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, w) = part
            .split_once('=')
            .ok_or_else(|| format!("{part:?}: expected operation=weight, e.g. score=80"))?;
        let op = Operation::ALL
            .into_iter()
            .find(|o| o.name() == name.trim())
            .ok_or_else(|| format!("unknown operation {name:?}: use score, plan or upload"))?;
        let w: u32 = w
            .trim()
            .parse()
            .map_err(|_| format!("{part:?}: the weight must be a non-negative integer"))?;
        if weights.iter().any(|(o, _)| *o == op) {
            return Err(format!("{} appears twice", op.name()));
        }
        if w > 0 {
            weights.push((op, w));
        }
    }
    weights.sort();
    let total = weights
        .iter()
        .try_fold(0u32, |t, (_, w)| t.checked_add(*w))
        .ok_or("the weights are too large")?;
    if total == 0 {
        return Err(format!("{s:?}: give at least one positive weight"));
    }
    Ok(Mix { weights, total })
}

/// The quality metric of the score operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScoreMetric {
    /// Gravity resistance (one small QP per grasp).
    Gravity,
    /// Robust force closure (Monte Carlo, `--samples` draws per grasp).
    Rfc,
}

/// A stored mesh the requests are about, and its axis-aligned bounding box (m).
#[derive(Debug, Clone)]
pub struct TargetMesh {
    /// Mesh id.
    pub id: String,
    /// Bounding box corner with the smallest coordinates.
    pub min: [f64; 3],
    /// Bounding box corner with the largest coordinates.
    pub max: [f64; 3],
}

impl TargetMesh {
    /// `n` two-finger grasps across x through the box's centre line, spread over its height
    /// (normals from the mesh).
    pub fn grasps(&self, n: usize) -> Vec<[[f64; 3]; 2]> {
        let cy = 0.5 * (self.min[1] + self.max[1]);
        (0..n)
            .map(|i| {
                let t = (i as f64 + 1.0) / (n as f64 + 1.0);
                let z = self.min[2] + t * (self.max[2] - self.min[2]);
                [[self.min[0], cy, z], [self.max[0], cy, z]]
            })
            .collect()
    }
}

/// What a score request holds.
#[derive(Debug, Clone)]
pub struct ScoreSpec {
    /// The metric.
    pub metric: ScoreMetric,
    /// Monte Carlo samples of robust force closure.
    pub samples: u32,
    /// Grasps per request.
    pub grasps: usize,
    /// Seed of the Monte Carlo draws.
    pub seed: u64,
}

/// What a plan request holds.
#[derive(Debug, Clone)]
pub struct PlanSpec {
    /// Candidates sampled.
    pub candidates: u32,
    /// Monte Carlo samples of the ranking metric (robust force closure).
    pub samples: u32,
    /// Grasps returned.
    pub top: u32,
    /// Seed of the planner.
    pub seed: u64,
}

/// The generated meshes (OBJ) that the load generator uploads, each one distinct.
#[derive(Debug)]
pub struct UploadSource {
    nonce: u64,
    next: AtomicU64,
    subdivisions: usize,
}

/// One generated mesh file.
#[derive(Debug, Clone)]
pub struct MeshFile {
    /// Display name.
    pub name: String,
    /// OBJ bytes.
    pub bytes: Vec<u8>,
}

/// `raw` as OBJ bytes.
pub fn obj_bytes(raw: &RawMesh) -> Vec<u8> {
    let mut out = Vec::new();
    write_obj(raw, &mut out).expect("writing to a Vec cannot fail");
    out
}

/// A sample object of `graspd_core::shapes` (`box`, `pawn`, ...) as an OBJ file.
pub fn sample_file(name: &str) -> MeshFile {
    let raw = shapes::sample_objects()
        .into_iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| panic!("no sample object {name}"))
        .mesh;
    MeshFile {
        name: format!("loadgen-{name}.obj"),
        bytes: obj_bytes(&raw),
    }
}

impl UploadSource {
    /// Boxes of `subdivisions` x `subdivisions` quads a face; `nonce` makes a run's files
    /// differ from another run's.
    pub fn new(nonce: u64, subdivisions: usize) -> UploadSource {
        UploadSource {
            nonce,
            next: AtomicU64::new(0),
            subdivisions: subdivisions.max(1),
        }
    }

    /// The next file: a 5 x 4 x 6 cm box whose x size differs from every other one's by a
    /// multiple of 1 nm (a different content address, so the server parses and stores it).
    pub fn next_file(&self) -> MeshFile {
        let k = self.next.fetch_add(1, Ordering::Relaxed);
        let step = (self.nonce.wrapping_mul(1 << 24).wrapping_add(k)) % 1_000_000_000;
        let size = Vector3::new(0.05 + step as f64 * 1e-9 * 1e-3, 0.04, 0.06);
        let raw = shapes::box_mesh_subdivided(size, self.subdivisions);
        MeshFile {
            name: format!("loadgen-upload-{:x}-{k}.obj", self.nonce),
            bytes: obj_bytes(&raw),
        }
    }
}

/// Everything the drivers need to build requests.
#[derive(Debug)]
pub struct Workload {
    /// The operations and their weights.
    pub mix: Mix,
    /// The mesh of the score operation.
    pub score_mesh: TargetMesh,
    /// The mesh of the plan operation.
    pub plan_mesh: TargetMesh,
    /// Score request settings.
    pub score: ScoreSpec,
    /// Plan request settings.
    pub plan: PlanSpec,
    /// Files of the upload operation.
    pub uploads: UploadSource,
    /// Deadline of each request.
    pub timeout: std::time::Duration,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn mix_parses_and_draws_by_weight() {
        let mix = parse_mix("score=80, plan=10,upload=10").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut n = [0u32; 3];
        for _ in 0..10_000 {
            n[mix.pick(&mut rng) as usize] += 1;
        }
        assert!((7_600..8_400).contains(&n[0]), "{n:?}");
        assert!((700..1_300).contains(&n[1]), "{n:?}");
        assert!((700..1_300).contains(&n[2]), "{n:?}");
        assert_eq!(
            parse_mix("plan=1,score=0").unwrap(),
            Mix::only(Operation::Plan)
        );
        assert!(parse_mix("score=0").is_err());
        assert!(parse_mix("score=1,score=2").is_err());
        assert!(parse_mix("delete=1").is_err());
        assert!(parse_mix("score").is_err());
    }

    #[test]
    fn uploads_are_distinct() {
        let src = UploadSource::new(7, 2);
        let a = src.next_file();
        let b = src.next_file();
        assert_ne!(a.bytes, b.bytes);
        assert_ne!(a.name, b.name);
        let other_run = UploadSource::new(8, 2).next_file();
        assert_ne!(a.bytes, other_run.bytes);
    }

    #[test]
    fn grasps_span_the_box() {
        let m = TargetMesh {
            id: String::new(),
            min: [-1.0, -2.0, 0.0],
            max: [1.0, 2.0, 4.0],
        };
        let g = m.grasps(3);
        assert_eq!(g.len(), 3);
        assert_eq!(g[0], [[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0]]);
        assert_eq!(g[2][1], [1.0, 0.0, 3.0]);
    }
}
