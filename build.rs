//! Compiles `proto/graspd/v1/graspd.proto` with protox (pure Rust, no protoc), writes its
//! file descriptor set to `$OUT_DIR/graspd_descriptor.bin` (served by gRPC reflection) and
//! generates the tonic server and client from that descriptor set.

use prost::Message;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto");
    let fds = protox::compile(["proto/graspd/v1/graspd.proto"], ["proto"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    let descriptor = out.join("graspd_descriptor.bin");
    std::fs::write(&descriptor, fds.encode_to_vec())?;
    tonic_prost_build::configure()
        .build_server(true)
        .build_client(true)
        .bytes(".graspd.v1")
        // prost's codec with decode errors as INVALID_ARGUMENT (src/grpc/codec.rs).
        .codec_path("crate::grpc::codec::Codec")
        .file_descriptor_set_path(&descriptor)
        .skip_protoc_run()
        .compile_fds(fds)?;
    Ok(())
}
