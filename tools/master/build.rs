// The FMI 2.0 logger callback is variadic (printf-style); stable Rust cannot define a
// variadic function, so a tiny C shim formats the message and hands it to Rust.
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new().file("src/logger.c").compile("fmi_master_logger");
}
