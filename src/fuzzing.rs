//! The entry points of the coverage-guided fuzz targets (`fuzz/`, run by `scripts/fuzz`) and
//! of the regression test that replays their corpus and every input that ever crashed them
//! (`tests/integration/fuzz_corpus.rs`, in `scripts/test`). Each takes arbitrary bytes and must
//! return, whatever they are, without panicking; what it returns is not the point.

use crate::service::{RequestLimits, ScoreRequest};
use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, MeshLimits, Units};
use graspd_core::planner::PlanRequest;

/// Limits small enough that the fuzzer spends its time in the parsers, not in large meshes.
const LIMITS: MeshLimits = MeshLimits {
    max_bytes: 1 << 20,
    max_triangles: 20_000,
    max_vertices: 60_000,
};

/// A mesh file: read as every format, and detected, in metres and in millimetres.
pub fn mesh_bytes(data: &[u8]) {
    for format in std::iter::once(None).chain(MeshFormat::ALL.map(Some)) {
        for units in [Units::M, Units::Mm] {
            let opts = LoadOptions {
                format,
                units,
                limits: LIMITS,
                name: None,
            };
            let _ = Mesh::load_bytes(data, &opts);
        }
    }
}

/// A REST JSON body, as a score request and as a plan request (validated when it parses).
pub fn json_body(data: &[u8]) {
    let limits = RequestLimits {
        max_grasps_per_request: 64,
        ..RequestLimits::default()
    };
    let _ = crate::rest::json::from_body_limited::<ScoreRequest>(data, &limits);
    if let Ok(plan) = crate::rest::json::from_body_limited::<PlanRequest>(data, &limits) {
        let _ = plan.validate();
        let _ = limits.check_plan(&plan);
    }
}
