//! The parsed-mesh cache's weight of a mesh against the heap bytes the mesh really holds,
//! counted by a global allocator: the cache budget (`--cache-bytes`) bounds memory only if the
//! weight is close to the truth.
//!
//! A test binary of its own, not a module of `tests/integration/`: its `#[global_allocator]`
//! counts every allocation of the process, so any other test running beside it (the harness
//! runs tests on parallel threads) would be counted too. One test in this binary, so no other
//! test allocates meanwhile.

use graspd::service::mesh_weight;
use graspd_core::mesh::{LoadOptions, Mesh, RawMesh};
use graspd_core::shapes;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(
            new_size as isize - layout.size() as isize,
            Ordering::Relaxed,
        );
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
