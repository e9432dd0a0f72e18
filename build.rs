//! Link options of the `ridegen` binary that make its start cheaper (README, "Speed",
//! "Start-up"); the library, the tests and the benchmarks link as cargo's defaults have them.
//!
//! On Linux with glibc, the relative relocations (about 23 000: the addresses in vtables, string
//! tables and panic locations that the dynamic loader shifts by where the position-independent
//! executable was loaded) are packed as a bitmap (`DT_RELR`, glibc 2.36 and later) instead
//! of a 24-byte entry each: the loader reads 7 KB instead of 560 KB before `main`, and the
//! executable keeps its randomized load address.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bin=ridegen=-Wl,-z,pack-relative-relocs");
    }
}
