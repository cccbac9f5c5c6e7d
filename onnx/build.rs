//! Generates the ONNX message types from the vendored `proto/onnx.proto3`
//! with prost-build, compiled by protox (a pure-Rust protoc, so nothing
//! needs installing).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto/onnx.proto3");
    let descriptors = protox::compile(["onnx.proto3"], ["proto"])?;
    prost_build::Config::new().compile_fds(descriptors)?;
    Ok(())
}
