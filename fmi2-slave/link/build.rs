// The build script of every FMU library (`build = "../../fmi2-slave/link/build.rs"` in its
// Cargo.toml, so there is one copy): link with the FMI layer's export list, so the shared
// library exports the fmi2* functions and nothing else.
fn main() {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmi2-slave/link/exports.map");
    println!("cargo:rerun-if-changed={}", map.display());
    println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map.display());
}
