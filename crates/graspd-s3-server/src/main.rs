//! `graspd-s3-server [--host H] [--port P] [--access-key K --secret-key S] ROOT`: an
//! S3-compatible server over the directory `ROOT` (each bucket a directory), for the
//! object-store tests (`tests/integration/object_store.rs`). The S3 protocol and the file
//! system are s3s and s3s-fs's (crates.io; the same server as `cargo install s3s-fs --features
//! binary`, whose command line this one keeps); this file only listens and serves.

use clap::Parser;
use hyper_util::rt::{TokioExecutor, TokioIo};
use hyper_util::server::conn::auto::Builder as ConnBuilder;
use s3s::auth::SimpleAuth;
use s3s::service::S3ServiceBuilder;
use s3s_fs::FileSystem;
use std::path::PathBuf;
use tokio::net::TcpListener;

/// The command line (that of s3s-fs's binary).
#[derive(Debug, Parser)]
struct Opt {
    /// Host name or address to listen on.
    #[arg(long, default_value = "localhost")]
    host: String,
    /// Port to listen on.
    #[arg(long, default_value_t = 8014)]
    port: u16,
    /// Access key of the one account (with --secret-key; none: no authentication).
    #[arg(long, requires = "secret_key")]
    access_key: Option<String>,
    /// Secret key of the one account.
    #[arg(long, requires = "access_key")]
    secret_key: Option<String>,
    /// Root directory of the stored data.
    root: PathBuf,
}

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let opt = Opt::parse();
    let fs = FileSystem::new(&opt.root)
        .map_err(|e| format!("{}: cannot serve it: {e:?}", opt.root.display()))?;
    let mut builder = S3ServiceBuilder::new(fs);
    if let (Some(ak), Some(sk)) = (opt.access_key, opt.secret_key) {
        builder.set_auth(SimpleAuth::from_single(ak, sk));
    }
    let service = builder.build();
    let listener = TcpListener::bind((opt.host.as_str(), opt.port)).await?;
    eprintln!(
        "graspd-s3-server: listening on http://{}",
        listener.local_addr()?
    );
    let http = ConnBuilder::new(TokioExecutor::new());
    loop {
        let (socket, _) = match listener.accept().await {
            Ok(conn) => conn,
            Err(e) => {
                eprintln!("graspd-s3-server: accept: {e}");
                continue;
            }
        };
        let conn = http
            .serve_connection(TokioIo::new(socket), service.clone())
            .into_owned();
        tokio::spawn(async move {
            let _ = conn.await;
        });
    }
}
