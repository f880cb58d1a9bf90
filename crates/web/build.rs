// Compiles proto/robosoc/live.proto, the live stream's messages, with protox (no system protoc),
// reusing the log crate's generated types for the messages it imports from log.proto.
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("../../proto");
    println!("cargo:rerun-if-changed={}", root.join("robosoc").display());
    let file = root.join("robosoc/live.proto");
    let fds = protox::compile([&file], [&root]).expect("proto/robosoc/live.proto must compile");
    prost_build::Config::new()
        .extern_path(".robosoc.log", "::robosoc_log::proto")
        .compile_fds(fds)
        .expect("generating Rust code from the descriptor set");
}
