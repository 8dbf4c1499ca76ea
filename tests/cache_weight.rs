//! Heap bytes counted by a global allocator: the parsed-mesh cache's weight of a mesh against
//! the bytes the mesh really holds (the cache budget, `--cache-bytes`, bounds memory only if
//! the weight is close to the truth), and the peak memory of refusing an oversized JSON body.
//!
//! A test binary of its own, not a module of `tests/integration/`: its `#[global_allocator]`
//! counts every allocation of the process, so any other test running beside it (the harness
//! runs tests on parallel threads) would be counted too. The tests here take one lock, so no
//! other test allocates meanwhile.

use graspd::service::mesh_weight;
use graspd_core::mesh::{LoadOptions, Mesh, RawMesh};
use graspd_core::shapes;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);
/// The most bytes live at once since it was last reset.
static PEAK: AtomicIsize = AtomicIsize::new(0);
/// Held by each test for its whole run.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        PEAK.fetch_max(live + layout.size() as isize, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let grow = new_size as isize - layout.size() as isize;
        let live = LIVE.fetch_add(grow, Ordering::Relaxed);
        PEAK.fetch_max(live + grow, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn stl(raw: &RawMesh) -> Vec<u8> {
    let mut out = Vec::new();
    graspd_core::mesh::write_stl_binary(raw, &mut out).unwrap();
    out
}

#[test]
fn the_cache_weight_of_a_mesh_is_close_to_its_heap_bytes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let cases = [
        (
            "box 768",
            shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 8),
        ),
        (
            "box 12288",
            shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 32),
        ),
        ("icosphere 5120", shapes::icosphere(0.03, 4)),
        (
            "cylinder",
            shapes::cylinder_subdivided(0.025, 0.07, 64, 16, 4),
        ),
    ];
    let mut bad = Vec::new();
    for (name, raw) in cases {
        let bytes = stl(&raw);
        drop(raw);
        let before = LIVE.load(Ordering::Relaxed);
        let mesh = Mesh::load_bytes(&bytes, &LoadOptions::default()).unwrap();
        let held = LIVE.load(Ordering::Relaxed) - before;
        let weight = mesh_weight(&mesh) as f64;
        let ratio = weight / held as f64;
        eprintln!(
            "{name}: {} triangles, {} vertices, heap {held} B, weight {weight} B, ratio {ratio:.2}",
            mesh.triangles().len(),
            mesh.vertices().len()
        );
        if !(0.8..=1.25).contains(&ratio) {
            bad.push(format!(
                "{name}: weight {weight} B for {held} B on the heap"
            ));
        }
        drop(mesh);
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A 31 MB score body of a million tiny grasps (under the 32 MB byte cap) parsed whole took
/// 1.1 GB before the grasp count was checked. The scan before the parse refuses it having
/// allocated next to nothing; the largest body the limits allow parses in tens of MB.
#[test]
fn refusing_a_body_of_a_million_grasps_costs_no_memory() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let limits = graspd::service::RequestLimits::default();
    let body = |n: usize| {
        let mut s = String::from(r#"{"grasps":["#);
        for i in 0..n {
            if i > 0 {
                s.push(',');
            }
            s.push_str(r#"{"contacts":[[0,0,0],[1,0,0]]}"#);
        }
        s.push_str("]}");
        s.into_bytes()
    };
    let peak_of = |bytes: &[u8]| {
        let before = LIVE.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let r =
            graspd::rest::json::from_body_limited::<graspd::service::ScoreRequest>(bytes, &limits);
        (r, PEAK.load(Ordering::Relaxed) - before)
    };
    let huge = body(1_000_000);
    assert!(huge.len() > 29 << 20 && huge.len() < limits.max_json_bytes);
    let (r, peak) = peak_of(&huge);
    let e = r.unwrap_err();
    assert!(e.to_string().contains("max_grasps_per_request"), "{e}");
    eprintln!(
        "a million grasps ({} B): refused with {peak} B allocated at the peak",
        huge.len()
    );
    assert!(peak < 64 << 10, "{peak} B allocated to refuse it");
    // At the limit: parsed, in memory of the order of the body's size.
    let most = body(limits.max_grasps_per_request);
    let (r, peak) = peak_of(&most);
    assert_eq!(r.unwrap().grasps.len(), limits.max_grasps_per_request);
    eprintln!(
        "{} grasps ({} B): parsed with {peak} B at the peak",
        limits.max_grasps_per_request,
        most.len()
    );
    assert!(peak < 64 << 20, "{peak} B to parse {} B", most.len());
}

/// Eight 16 MB uploads at once (an OBJ of one tetrahedron padded with comments, so the
/// parsed mesh is tiny and the file's bytes are what counts): the bodies go to the staging
/// files and are read back only inside the compute jobs (2 threads), so the heap's peak
/// stays near two files, not eight (before: every upload kept its whole body in memory as
/// well as on disk while it waited for the pool, 8 × 16 MB and more).
#[test]
fn concurrent_uploads_hold_at_most_the_running_jobs_bytes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    use graspd::service::store::LocalStore;
    use graspd::service::{RequestContext, Service, ServiceConfig, UploadMeta};
    const MB: usize = 1 << 20;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let service = Service::new(
        ServiceConfig {
            compute_threads: 2,
            ..ServiceConfig::default()
        },
        std::sync::Arc::new(LocalStore::open(dir.path()).unwrap()),
    )
    .unwrap();
    // A tetrahedron, then comment lines to 16 MB; each upload's differ (distinct meshes).
    let file = |k: usize| {
        let mut s = format!(
            "# upload {k}\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
        );
        let line = format!("# {}\n", "x".repeat(1021));
        while s.len() < 16 * MB {
            s.push_str(&line);
        }
        bytes::Bytes::from(s)
    };
    let files: Vec<bytes::Bytes> = (0..8).map(file).collect();
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let stored = rt.block_on(async {
        let uploads = files.iter().enumerate().map(|(k, f)| {
            let service = service.clone();
            // Sent in 64 KiB chunks, as a network body arrives.
            let chunks: Vec<Result<bytes::Bytes, graspd::service::ServiceError>> =
                f.chunks(64 << 10).map(|c| Ok(f.slice_ref(c))).collect();
            async move {
                let meta = UploadMeta::parse(Some(format!("big{k}.obj")), None, None).unwrap();
                service
                    .upload_mesh(
                        meta,
                        futures::stream::iter(chunks),
                        &RequestContext::default(),
                    )
                    .await
            }
        });
        futures::future::join_all(uploads).await
    });
    let peak = (PEAK.load(Ordering::Relaxed) - before) as usize;
    for s in &stored {
        assert_eq!(s.as_ref().unwrap().report.triangles, 4);
    }
    eprintln!(
        "8 uploads of 16 MB at once: heap peak {} MB above the bodies",
        peak / MB
    );
    // Two running jobs' files (32 MB) and slack; eight would be 128 MB.
    assert!(peak < 56 * MB, "heap peak {} MB", peak / MB);
}
