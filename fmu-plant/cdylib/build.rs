fn main() {
    // The export list lives with the FMI layer; both FMU libraries link with it.
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmi2-slave/link/exports.map");
    println!("cargo:rerun-if-changed={}", map.display());
    println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", map.display());
}
