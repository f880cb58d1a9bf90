// Compiles the ecosystem's protocols with protox (no system protoc): our own .proto files written
// from the public definitions — SSL-Vision (proto/ssl), FIRASim (proto/fira) and VSSReferee
// (proto/vssref) — plus the distributed-vision node messages (proto/robosoc/node.proto).
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("../../proto");
    for d in ["ssl", "fira", "vssref", "robosoc/node.proto"] {
        println!("cargo:rerun-if-changed={}", root.join(d).display());
    }
    let files = [
        "ssl/messages_robocup_ssl_wrapper.proto",
        "fira/packet.proto",
        "vssref/vssref_command.proto",
        "vssref/vssref_placement.proto",
    ];
    let dirs = [root.join("ssl"), root.join("fira"), root.join("vssref")];
    let fds = protox::compile(files.iter().map(|f| root.join(f)), &dirs)
        .expect("the ecosystem protocols must compile");
    prost_build::Config::new()
        .include_file("ecosystem.rs")
        .compile_fds(fds)
        .expect("generating Rust code for the ecosystem protocols");

    let fds = protox::compile([root.join("robosoc/node.proto")], [&root])
        .expect("proto/robosoc/node.proto must compile");
    prost_build::Config::new()
        .compile_fds(fds)
        .expect("generating Rust code for the vision node messages");
}
