// Compiles proto/robosoc/*.proto with protox (pure Rust, so no system protoc is needed) and
// keeps the encoded FileDescriptorSet: MCAP stores it as the schema of every channel.
use prost::Message;
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("../../proto");
    let file = root.join("robosoc/log.proto");
    println!("cargo:rerun-if-changed={}", file.display());
    let fds = protox::compile([&file], [&root]).expect("proto/robosoc/log.proto must compile");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out.join("robosoc_log_descriptor.bin"), fds.encode_to_vec()).unwrap();
    prost_build::Config::new()
        .compile_fds(fds)
        .expect("generating Rust code from the descriptor set");
}
