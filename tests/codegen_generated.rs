//! `generated/` is what `ridegen generate` writes for the specs in `specs/` (rust-analyzer's
//! "generated code cannot go stale" test), and what is committed there compiles.

use std::path::Path;
use std::process::Command;

const SPECS: [&str; 3] = ["quarter_car", "half_car_pitch", "full_car_8dof_seat"];

#[test]
fn generated_code_is_up_to_date() {
    let mut stale = Vec::new();
    for spec in SPECS {
        let spec_path = format!("specs/{spec}.toml");
        let (files, model, command) =
            ridegen::cli::generated_files(Path::new(&spec_path), Path::new("generated"), None)
                .unwrap_or_else(|e| panic!("{e}"));
        let problems =
            ridegen::codegen::sync::check(Path::new("generated"), &files, &model).unwrap();
        if !problems.is_empty() {
            let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
            stale.push(format!(
                "{}\n  regenerate with: cargo run -- {}",
                list.join("\n"),
                command.trim_start_matches("ridegen ")
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "generated/ is stale:\n{}",
        stale.join("\n")
    );
}

#[test]
fn committed_c_compiles_cleanly() {
    let out = std::env::temp_dir().join(format!("ridegen-generated-c-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    for spec in SPECS {
        let output = Command::new(std::env::var("CC").unwrap_or_else(|_| "gcc".into()))
            .args([
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-c",
                "-o",
            ])
            .arg(out.join(format!("{spec}.o")))
            .arg(format!("generated/c/{spec}.c"))
            .output()
            .expect("gcc");
        assert!(
            output.status.success(),
            "generated/c/{spec}.c:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn committed_rust_is_a_no_std_module() {
    let out = std::env::temp_dir().join(format!("ridegen-generated-rs-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    for spec in SPECS {
        let module = std::fs::canonicalize(format!("generated/rust/{spec}.rs")).unwrap();
        let lib = out.join(format!("{spec}_lib.rs"));
        std::fs::write(
            &lib,
            format!(
                "#![no_std]\n#[path = {:?}]\npub mod model;\n",
                module.display().to_string()
            ),
        )
        .unwrap();
        let output = Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
            .args([
                "--edition",
                "2024",
                "-D",
                "warnings",
                "--crate-type",
                "lib",
                "-o",
            ])
            .arg(out.join(format!("lib{spec}.rlib")))
            .arg(&lib)
            .output()
            .expect("rustc");
        assert!(
            output.status.success(),
            "generated/rust/{spec}.rs:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
