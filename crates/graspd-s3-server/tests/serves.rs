//! The server answers S3 requests on loopback: started on a free port over an empty root, it
//! lists no buckets to an anonymous ListBuckets (`GET /`). (Cargo builds the binary for this
//! test, so `cargo test --workspace` leaves it in the target directory for the object-store
//! tests of the server crate.)

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn lists_no_buckets_over_an_empty_root() {
    let root = std::env::temp_dir().join(format!("graspd-s3-server-test-{}", std::process::id()));
    std::fs::create_dir_all(&root).unwrap();
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut child = Command::new(env!("CARGO_BIN_EXE_graspd-s3-server"))
        .args(["--host", "127.0.0.1", "--port", &port.to_string()])
        .arg(&root)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut stream = loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => break s,
            Err(e) => {
                assert!(t0.elapsed() < Duration::from_secs(20), "not listening: {e}");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    };
    stream
        .write_all(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        .unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut answer = String::new();
    let _ = stream.read_to_string(&mut answer);
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&root);
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(answer.contains("ListAllMyBucketsResult"), "{answer}");
    assert!(!answer.contains("<Bucket>"), "{answer}");
}
