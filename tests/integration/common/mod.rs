//! Shared helpers of the server tests: a server started in the test process, `graspd serve`
//! as a child process, and the lock that keeps saturating tests apart.

pub mod in_process;
pub mod process;

use tokio::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// The harness runs as many tests at once as the machine has cores (2 here), all in this one
/// process. Tests that keep the cores busy share them with each other; a test that times
/// answers while it saturates its own server's compute pool gets them to itself (besides
/// light tests, as when it had a binary of its own).
static CORES: RwLock<()> = RwLock::const_new(());

/// For a test that times answers under saturation (the 100 ms checks, deadlines): no other
/// holder of [`CORES`] runs meanwhile.
pub async fn exclusive_cores() -> RwLockWriteGuard<'static, ()> {
    CORES.write().await
}

/// For a test outside any async runtime that keeps the cores busy (a load generator against
/// a child server): it runs beside other such tests, never beside an exclusive one.
pub fn busy_cores() -> RwLockReadGuard<'static, ()> {
    CORES.blocking_read()
}
