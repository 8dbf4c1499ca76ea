//! `graspd serve` as a child process on ephemeral ports (for restart and kill -9 tests).

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// A running `graspd serve`; killed (SIGKILL) when dropped.
pub struct ServerProcess {
    /// The child.
    pub child: Child,
    /// Its gRPC address.
    pub grpc: SocketAddr,
    /// Its HTTP address.
    pub http: SocketAddr,
}

impl ServerProcess {
    /// Starts `graspd serve --store STORE` on ports chosen by the OS, with `extra` arguments,
    /// and waits for its "listening" line.
    pub fn spawn(store: &Path, extra: &[&str]) -> ServerProcess {
        Self::spawn_env(store, extra, &[])
    }

    /// `graspd serve --store STORE` on ports chosen by the OS, not started yet.
    pub fn command(store: &Path) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_graspd"));
        c.args([
            "serve",
            "--grpc-addr",
            "127.0.0.1:0",
            "--http-addr",
            "127.0.0.1:0",
        ])
        .arg("--store")
        .arg(store);
        c
    }

    /// [`Self::spawn`] with extra environment variables.
    pub fn spawn_env(store: &Path, extra: &[&str], env: &[(&str, &str)]) -> ServerProcess {
        let mut child = Self::command(store)
            .args(extra)
            .env("GRASPD_LOG", "warn")
            .envs(env.iter().copied())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start graspd serve");
        let stdout = child.stdout.take().unwrap();
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).unwrap();
        if line.is_empty() {
            let status = child.wait().unwrap();
            panic!("graspd serve exited before listening: {status}");
        }
        let (grpc, http) = listening(&line);
        ServerProcess { child, grpc, http }
    }

    /// The base URL of the REST API.
    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.http)
    }

    /// SIGKILL and reap.
    pub fn kill9(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM, then the exit status.
    pub fn terminate(mut self) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        Command::new("kill").args(["-TERM", &pid]).status().unwrap();
        self.child.wait().unwrap()
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The gRPC and HTTP addresses of `graspd serve`'s first stdout line,
/// `graspd listening: grpc=HOST:PORT http=HOST:PORT`.
pub fn listening(line: &str) -> (SocketAddr, SocketAddr) {
    let addr = |key: &str| -> SocketAddr {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key} in {line:?}"))
            .parse()
            .unwrap()
    };
    (addr("grpc="), addr("http="))
}
