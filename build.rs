//! Link options of the `ridegen` binary that make its start cheaper (README, "Speed",
//! "Start-up"); the library, the tests and the benchmarks link as cargo's defaults have them.
//!
//! On Linux with glibc, the relative relocations (about 23 000: the addresses in vtables, string
//! tables and panic locations that the dynamic loader shifts by where the position-independent
//! executable was loaded) are packed as a bitmap (`DT_RELR`, glibc 2.36 and later) instead
//! of a 24-byte entry each: the loader reads 7 KB instead of 560 KB before `main`, and the
//! executable keeps its randomized load address.
//!
//! Whether the toolchain can do it is probed, not assumed: a linker older than binutils 2.38
//! does not know the option, and a binary packed against a glibc older than 2.36 does not start.
//! So a tiny C program is linked with the option and run; only if it starts is the binary
//! linked that way. `RIDEGEN_PACKED_RELOCS` (1 or 0, with the probe's reason) tells the tests
//! which it was.

use std::path::PathBuf;
use std::process::Command;

const FLAG: &str = "-Wl,-z,pack-relative-relocs";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=CC");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    let native = std::env::var("TARGET").ok() == std::env::var("HOST").ok();
    let verdict = if os == "linux" && env == "gnu" && native {
        probe()
    } else {
        Err("not a native Linux/glibc build".to_string())
    };
    match verdict {
        Ok(()) => {
            println!("cargo:rustc-link-arg-bin=ridegen={FLAG}");
            println!("cargo:rustc-env=RIDEGEN_PACKED_RELOCS=1");
        }
        Err(why) => {
            let why = why.replace(['\n', '\r'], " ");
            println!("cargo:rustc-env=RIDEGEN_PACKED_RELOCS=0 ({why})");
        }
    }
}

/// Links a C program with the option and runs it: `Ok` if it starts, else why not.
fn probe() -> Result<(), String> {
    let out = PathBuf::from(std::env::var("OUT_DIR").map_err(|e| e.to_string())?);
    let source = out.join("relr_probe.c");
    let program = out.join("relr_probe");
    // A pointer in initialized data makes a relative relocation to pack.
    std::fs::write(
        &source,
        "static const char *s = \"relr\";\nint main(void) { return s[0] != 'r'; }\n",
    )
    .map_err(|e| e.to_string())?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let linked = Command::new(&cc)
        .args(["-fPIE", "-pie", FLAG, "-o"])
        .arg(&program)
        .arg(&source)
        .output()
        .map_err(|e| format!("{cc} does not run: {e}"))?;
    if !linked.status.success() || !linked.stderr.is_empty() {
        return Err(format!(
            "{cc} {FLAG}: {}",
            String::from_utf8_lossy(&linked.stderr).trim()
        ));
    }
    let ran = Command::new(&program)
        .output()
        .map_err(|e| format!("the probe does not start: {e}"))?;
    if !ran.status.success() {
        return Err(format!(
            "the probe linked with {FLAG} does not start: {}",
            String::from_utf8_lossy(&ran.stderr).trim()
        ));
    }
    Ok(())
}
