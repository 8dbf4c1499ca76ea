//! `graspd._native`: the Python package's bindings to graspd-core, kept thin. Requests come in
//! as JSON and are read by the core's own request types (`PlanRequest`, `ScoreSettings`,
//! `GraspSpec`), so their defaults, validation and error messages are the core's; results go
//! out as the core's serialised JSON. The Python layer (`graspd/*.py`) turns them into typed
//! objects with numpy arrays. Every computation runs with the GIL released.
//!
//! Errors are raised as the classes of `graspd.errors` (`GraspdError` and its subclasses),
//! each with the `kind` (the service's error kind names: `invalid_argument`, `invalid_mesh`,
//! `too_large`, ...), the `field` when one is to blame (a JSON path such as `score.mu` or
//! `grasps[3].contacts`) and the core's message.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use graspd_core::grasp::{GraspError, GraspSpec};
use graspd_core::gripper::GripperError;
use graspd_core::mesh::{LoadOptions, Mesh, MeshError, MeshFormat, RawMesh, RepairOptions, Units};
use graspd_core::planner::{PlanError, PlanEvent, PlanPhase, PlanRequest};
use graspd_core::score::{score_spec, GraspScore, ScoreSettings, SettingsError};
use nalgebra::Point3;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An error on its way to Python: `graspd.errors.error_for(kind, message, field)`.
struct Failure {
    kind: &'static str,
    field: Option<String>,
    message: String,
}

impl Failure {
    fn new(kind: &'static str, field: Option<String>, message: impl Into<String>) -> Self {
        Self {
            kind,
            field,
            message: message.into(),
        }
    }

    fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new("invalid_argument", Some(field.into()), message)
    }
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        Python::attach(|py| {
            let made = py.import("graspd.errors").and_then(|m| {
                m.getattr("error_for")?
                    .call1((f.kind, f.message.as_str(), f.field.as_deref()))
            });
            match made {
                Ok(exc) => PyErr::from_value(exc),
                Err(e) => e,
            }
        })
    }
}

/// The mapping of the service's `From<MeshError>`: limits are `too_large`, a bad units name
/// `invalid_argument` on `units`, an unreadable file `io`, anything else `invalid_mesh`.
impl From<MeshError> for Failure {
    fn from(e: MeshError) -> Self {
        let message = e.to_string();
        match e {
            MeshError::TooLarge { .. }
            | MeshError::TooManyTriangles { .. }
            | MeshError::TooManyVertices { .. } => Self::new("too_large", None, message),
            MeshError::InvalidUnits { .. } => Self::invalid("units", message),
            MeshError::InvalidFormatName { .. } => Self::invalid("format", message),
            MeshError::Io { .. } => Self::new("io", None, message),
            _ => Self::new("invalid_mesh", None, message),
        }
    }
}

/// A plan request's error, with its field as the service names it (`score.` for the metric
/// settings, `gripper.` and the gripper's own field).
impl From<PlanError> for Failure {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::Invalid { field, message } => Self::invalid(field, message),
            PlanError::Gripper(g) => Self::invalid(gripper_field("gripper", &g), g.to_string()),
            PlanError::Settings(SettingsError::Invalid { field, message }) => {
                Self::invalid(format!("score.{field}"), message)
            }
            PlanError::Robot(r) => Self::invalid(format!("robot.{}", r.field), r.message),
        }
    }
}

fn gripper_field(prefix: &str, g: &GripperError) -> String {
    match g.field() {
        Some(f) => format!("{prefix}.{f}"),
        None => prefix.to_string(),
    }
}

/// The field of a grasp that cannot be resolved, `grasps[i]` or a field inside it.
fn grasp_field(index: usize, e: &GraspError) -> String {
    match e {
        GraspError::Count { field, .. } | GraspError::NonFinite { field } => {
            format!("grasps[{index}].{field}")
        }
        GraspError::ZeroNormal(_) => format!("grasps[{index}].normals"),
        _ => format!("grasps[{index}]"),
    }
}

/// Reads `json` as a `T` (a core request type), naming the field that does not fit by its
/// JSON path, as the REST adapter does. serde_json's "at line L column C" is left out: the
/// JSON is the Python layer's, not the user's.
fn parse<T: for<'de> Deserialize<'de>>(json: &str, root: &str) -> Result<T, Failure> {
    let mut de = serde_json::Deserializer::from_str(json);
    serde_path_to_error::deserialize::<_, T>(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let mut message = inner.to_string();
        let at = format!(" at line {} column {}", inner.line(), inner.column());
        if let Some(stripped) = message.strip_suffix(&at) {
            message = stripped.to_string();
        }
        let field = match (root, path.as_str()) {
            ("", "." | "") => None,
            ("", p) => Some(p.to_string()),
            (r, "." | "") => Some(r.to_string()),
            (r, p) => Some(format!("{r}.{p}")),
        };
        Failure::new("invalid_argument", field, message)
    })
}

fn to_json<T: Serialize>(value: &T) -> Result<String, Failure> {
    serde_json::to_string(value).map_err(|e| Failure::new("internal", None, e.to_string()))
}

fn load_options(
    units: &str,
    format: Option<&str>,
    name: Option<String>,
) -> Result<LoadOptions, Failure> {
    let units: Units = units.parse()?;
    let format = match format {
        Some(f) => MeshFormat::parse_or_auto(f)?,
        None => None,
    };
    Ok(LoadOptions {
        format,
        units,
        name,
        ..LoadOptions::default()
    })
}

/// A repaired triangle mesh in metres (graspd-core's `Mesh`): welded, oriented outward, with
/// its BVH, mass properties and report. Immutable and shared between threads.
#[pyclass(frozen, module = "graspd._native", name = "Mesh")]
struct PyMesh {
    inner: Arc<Mesh>,
}

#[pymethods]
impl PyMesh {
    /// Loads and repairs a mesh file (OBJ, STL, PLY or OFF; `format` None or "auto" detects
    /// it), converting its coordinates from `units` (m, mm, cm, in) to metres.
    #[staticmethod]
    #[pyo3(signature = (path, units = "m", format = None, name = None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        units: &str,
        format: Option<&str>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let opts = load_options(units, format, name)?;
        let mesh = py
            .detach(|| Mesh::load_path(&path, &opts))
            .map_err(Failure::from)?;
        Ok(Self {
            inner: Arc::new(mesh),
        })
    }

    /// Loads and repairs a mesh from a file's bytes (see `load`); `name`'s extension breaks
    /// format-detection ties.
    #[staticmethod]
    #[pyo3(signature = (data, units = "m", format = None, name = None))]
    fn load_bytes(
        py: Python<'_>,
        data: Vec<u8>,
        units: &str,
        format: Option<&str>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let opts = load_options(units, format, name)?;
        let mesh = py
            .detach(|| Mesh::load_bytes(&data, &opts))
            .map_err(Failure::from)?;
        Ok(Self {
            inner: Arc::new(mesh),
        })
    }

    /// Repairs a triangle list: `vertices` little-endian f64 x, y, z per vertex (in `units`),
    /// `faces` little-endian i64 vertex indices, three per triangle (0-based).
    #[staticmethod]
    #[pyo3(signature = (vertices, faces, units = "m"))]
    fn from_buffers(
        py: Python<'_>,
        vertices: Vec<u8>,
        faces: Vec<u8>,
        units: &str,
    ) -> PyResult<Self> {
        let units: Units = units.parse().map_err(Failure::from)?;
        if vertices.len() % 24 != 0 || faces.len() % 24 != 0 {
            return Err(Failure::invalid("vertices", "buffers must hold 3 values per row").into());
        }
        let factor = units.to_metres_factor();
        let mesh = py.detach(move || -> Result<Mesh, Failure> {
            let f64s = vertices
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")) * factor);
            let coords: Vec<f64> = f64s.collect();
            let vertices = coords
                .chunks_exact(3)
                .map(|c| Point3::new(c[0], c[1], c[2]))
                .collect::<Vec<_>>();
            let mut triangles = Vec::with_capacity(faces.len() / 24);
            for (t, tri) in faces.chunks_exact(24).enumerate() {
                let mut out = [0u32; 3];
                for (k, b) in tri.chunks_exact(8).enumerate() {
                    let i = i64::from_le_bytes(b.try_into().expect("8 bytes"));
                    if i < 0 || i as u64 >= vertices.len() as u64 {
                        return Err(Failure::invalid(
                            "faces",
                            format!(
                                "face {t} refers to vertex {i}, but there are {} vertices (indices are 0-based)",
                                vertices.len()
                            ),
                        ));
                    }
                    out[k] = i as u32;
                }
                triangles.push(out);
            }
            let raw = RawMesh {
                vertices,
                triangles,
            };
            Ok(Mesh::from_raw(raw, &RepairOptions::default())?)
        })?;
        Ok(Self {
            inner: Arc::new(mesh),
        })
    }

    /// The mesh report as JSON (graspd-core's `MeshReport`: SI units).
    fn report_json(&self) -> PyResult<String> {
        Ok(to_json(self.inner.report())?)
    }

    /// The repaired vertices (m) as little-endian f64, x, y, z per vertex.
    fn vertices_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let v = self.inner.vertices();
        let mut out = Vec::with_capacity(v.len() * 24);
        for p in v {
            for c in [p.x, p.y, p.z] {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        PyBytes::new(py, &out)
    }

    /// The repaired triangles as little-endian u32 vertex indices, three per triangle.
    fn faces_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let t = self.inner.triangles();
        let mut out = Vec::with_capacity(t.len() * 12);
        for tri in t {
            for i in tri {
                out.extend_from_slice(&i.to_le_bytes());
            }
        }
        PyBytes::new(py, &out)
    }

    /// The mesh's name (the file name, or the one given), if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name().map(str::to_string)
    }

    fn __repr__(&self) -> String {
        let r = self.inner.report();
        format!(
            "Mesh(name={:?}, triangles={}, vertices={}, watertight={})",
            self.inner.name().unwrap_or(""),
            r.triangles,
            r.vertices,
            r.watertight
        )
    }
}

/// A score request: the grasps and the metric settings (the REST body's shape).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScoreRequest {
    grasps: Vec<GraspSpec>,
    #[serde(default)]
    settings: ScoreSettings,
}

/// One grasp's outcome: its scores, or `{"index", "error": {"kind", "field", "message"}}` (the
/// service's per-item error).
#[derive(Serialize)]
#[serde(untagged)]
enum Outcome {
    Scored(Box<GraspScore>),
    Failed { index: usize, error: ItemError },
}

#[derive(Serialize)]
struct ItemError {
    kind: &'static str,
    field: String,
    message: String,
}

/// Scores grasps on `mesh`: `request_json` is `{"grasps": [GraspSpec...], "settings":
/// ScoreSettings}`; returns `{"results": [...]}` with one result per grasp in request order,
/// grasp i scored with seed `settings.seed + i` (`score_spec`, as every door), in parallel.
#[pyfunction]
fn score(py: Python<'_>, mesh: &PyMesh, request_json: &str) -> PyResult<String> {
    let req: ScoreRequest = parse(request_json, "")?;
    req.settings.validate().map_err(|e| {
        let SettingsError::Invalid { field, message } = e;
        Failure::invalid(format!("settings.{field}"), message)
    })?;
    if let Some(g) = &req.settings.gripper {
        g.validate()
            .map_err(|e| Failure::invalid(gripper_field("settings.gripper", &e), e.to_string()))?;
    }
    let mesh = mesh.inner.clone();
    let out = py.detach(move || {
        let results: Vec<Outcome> = req
            .grasps
            .par_iter()
            .enumerate()
            .map(
                |(i, spec)| match score_spec(&mesh, spec, i, &req.settings) {
                    Ok(s) => Outcome::Scored(Box::new(s)),
                    Err(e) => Outcome::Failed {
                        index: i,
                        error: ItemError {
                            kind: "invalid_argument",
                            field: grasp_field(i, &e),
                            message: e.to_string(),
                        },
                    },
                },
            )
            .collect();
        to_json(&serde_json::json!({ "results": results }))
    })?;
    Ok(out)
}

/// Least time between two progress events handed to a Python callback (a grasp event and a
/// phase's last progress are always handed on).
const PROGRESS_INTERVAL: Duration = Duration::from_millis(20);

/// The progress events handed to a Python callback: at most one per [`PROGRESS_INTERVAL`],
/// but a phase's last progress always. A progress held back is kept, and handed on before the
/// next event of another phase, a grasp event, or the end of the plan: a phase need not end
/// with `done == total` (adaptive scoring stops sampling the losers), so its last progress is
/// known only once something else comes.
struct Throttle {
    last: Instant,
    held: Option<(PlanPhase, String)>,
}

impl Throttle {
    fn new() -> Self {
        Throttle {
            last: Instant::now() - PROGRESS_INTERVAL,
            held: None,
        }
    }

    /// The events' JSON to hand on now, in order, for event `e`.
    fn admit(&mut self, e: &PlanEvent) -> Vec<String> {
        let Ok(json) = serde_json::to_string(e) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        match e {
            PlanEvent::Progress { phase, done, total } => {
                if self.held.as_ref().is_some_and(|(p, _)| p != phase) {
                    out.extend(self.held.take().map(|(_, j)| j));
                }
                if done < total && self.last.elapsed() < PROGRESS_INTERVAL {
                    self.held = Some((*phase, json));
                    return out;
                }
                self.held = None;
                self.last = Instant::now();
                out.push(json);
            }
            PlanEvent::Grasp(_) => {
                out.extend(self.held.take().map(|(_, j)| j));
                out.push(json);
            }
        }
        out
    }

    /// The progress held back, if any (at the end of the plan).
    fn finish(&mut self) -> Option<String> {
        self.held.take().map(|(_, j)| j)
    }
}

/// Plans grasps on `mesh`: `request_json` is a `PlanRequest` (every field optional); returns
/// the `PlanResult` JSON. `on_event`, when given, is called with each event's JSON (progress,
/// throttled, see [`Throttle`]; each grasp as soon as it is final) from the planner's threads;
/// if it raises, the plan is cancelled and the exception re-raised here.
#[pyfunction]
#[pyo3(signature = (mesh, request_json, on_event = None))]
fn plan(
    py: Python<'_>,
    mesh: &PyMesh,
    request_json: &str,
    on_event: Option<Py<PyAny>>,
) -> PyResult<String> {
    let req: PlanRequest = parse(request_json, "")?;
    req.validate().map_err(Failure::from)?;
    let mesh = mesh.inner.clone();
    let cancel = AtomicBool::new(false);
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let throttle = Mutex::new(Throttle::new());
    let call = |json: String| {
        let Some(cb) = &on_event else { return };
        if cancel.load(Ordering::Relaxed) {
            return;
        }
        Python::attach(|py| {
            if let Err(err) = cb.call1(py, (json,)) {
                cancel.store(true, Ordering::Relaxed);
                let mut slot = raised.lock().unwrap_or_else(|p| p.into_inner());
                slot.get_or_insert(err);
            }
        });
    };
    let result = py.detach(|| {
        let forward = |e: &PlanEvent| {
            if on_event.is_none() || cancel.load(Ordering::Relaxed) {
                return;
            }
            // Held while calling back, so that the events keep their order.
            let mut throttle = throttle.lock().unwrap_or_else(|p| p.into_inner());
            for json in throttle.admit(e) {
                call(json);
            }
        };
        let result = graspd_core::planner::plan(&mesh, &req, &forward, &cancel);
        let held = throttle.lock().unwrap_or_else(|p| p.into_inner()).finish();
        if let Some(json) = held {
            call(json);
        }
        result
    });
    if let Some(err) = raised.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(err);
    }
    let result = result.map_err(Failure::from)?;
    Ok(to_json(&result)?)
}

/// The full gripper (every dimension, m; `max_grip_force` N) that `choice_json` names: a
/// preset name, a preset with overrides, or a full custom gripper; validated.
#[pyfunction]
fn resolve_gripper(choice_json: &str) -> PyResult<String> {
    #[derive(Deserialize)]
    struct Wrap {
        #[serde(deserialize_with = "graspd_core::gripper::deserialize_gripper")]
        gripper: graspd_core::gripper::Gripper,
    }
    let wrapped = format!("{{\"gripper\":{choice_json}}}");
    let w: Wrap = parse(&wrapped, "")?;
    w.gripper
        .validate()
        .map_err(|e| Failure::invalid(gripper_field("gripper", &e), e.to_string()))?;
    Ok(to_json(&w.gripper)?)
}

/// The gripper presets' names.
#[pyfunction]
fn presets() -> Vec<&'static str> {
    graspd_core::gripper::Gripper::PRESETS.to_vec()
}

/// The native module of the `graspd` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMesh>()?;
    m.add_function(wrap_pyfunction!(score, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_gripper, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add("CORE_VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
