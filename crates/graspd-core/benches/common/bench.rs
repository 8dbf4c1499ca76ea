//! Timing and input helpers shared by the bench examples (`bench_table`, `bench_plan`).

use serde_json::{json, Value};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The value after a command-line flag, parsed; the program's usage (which exits) when it is
/// missing or does not parse.
pub fn value<T: std::str::FromStr>(args: &mut impl Iterator<Item = String>, usage: fn() -> !) -> T {
    args.next()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| usage())
}

/// Repeats a call at least `min_reps` times, then until `budget_s` seconds or `max_reps`.
pub struct Timer {
    pub budget_s: f64,
    pub min_reps: usize,
    pub max_reps: usize,
}

impl Timer {
    /// Median, min, max and count of wall-clock seconds of `f` (one untimed warm-up call).
    pub fn time<T>(&self, mut f: impl FnMut() -> T) -> Value {
        black_box(f());
        let mut ts = Vec::new();
        let start = Instant::now();
        while ts.len() < self.min_reps
            || (ts.len() < self.max_reps && start.elapsed().as_secs_f64() < self.budget_s)
        {
            let t = Instant::now();
            black_box(f());
            ts.push(t.elapsed().as_secs_f64());
        }
        summary(ts)
    }
}

/// The median (NaN for none).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// `{median_s, min_s, max_s, n}` of wall-clock samples (s).
pub fn summary(ts: Vec<f64>) -> Value {
    let min = ts.iter().copied().fold(f64::INFINITY, f64::min);
    let max = ts.iter().copied().fold(0.0, f64::max);
    json!({"median_s": median(&ts), "min_s": min, "max_s": max, "n": ts.len()})
}

/// The `grasps` array of a grasps file and the file's directory; exits with a message when
/// the file is unreadable.
pub fn read_grasps(program: &str, path: &Path) -> (Vec<Value>, PathBuf) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("{program}: cannot read {}: {e}", path.display());
        std::process::exit(1)
    });
    let doc: Value = serde_json::from_str(&text).expect("grasps file is not JSON");
    let items = doc["grasps"]
        .as_array()
        .expect("grasps file has no \"grasps\" array")
        .clone();
    (items, path.parent().unwrap_or(Path::new(".")).to_path_buf())
}
