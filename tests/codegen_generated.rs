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
        let problems: Vec<_> =
            ridegen::codegen::sync::check(Path::new("generated"), &files, &model)
                .unwrap()
                .into_iter()
                .filter(|p| {
                    !(p.kind == ridegen::codegen::ProblemKind::Stale
                        && same_up_to_solver_rounding(p, &files))
                })
                .collect();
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

/// The controllers in `generated/` come from an interior-point LMI solve whose last digits
/// depend on the BLAS kernels of the machine. A file whose text matches the fresh one exactly
/// except for numbers that agree to 1e-6 (relative to the largest number of the file) is not
/// stale; anything else — a changed name, structure, or a number off by more — is.
fn same_up_to_solver_rounding(
    problem: &ridegen::codegen::sync::Problem,
    fresh: &[ridegen::codegen::GeneratedFile],
) -> bool {
    let Ok(committed) = std::fs::read_to_string(&problem.path) else {
        return false;
    };
    let Some(file) = fresh
        .iter()
        .find(|f| Path::new("generated").join(&f.path) == problem.path)
    else {
        return false;
    };
    let (a, b) = (split_numbers(&committed), split_numbers(&file.contents));
    if a.len() != b.len() {
        return false;
    }
    let scale = a
        .iter()
        .filter_map(|t| t.parse::<f64>().ok())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(&b)
        .all(|(x, y)| match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => (u - v).abs() <= 1e-6 * (u.abs().max(v.abs())) + 1e-12 * scale,
            _ => x == y,
        })
}

/// Splits text into number tokens (`-1.25e-3`) and the text between them.
fn split_numbers(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut current = String::new();
    let mut i = 0;
    while i < chars.len() {
        let starts_number = chars[i].is_ascii_digit()
            && (i == 0 || !(chars[i - 1].is_ascii_alphanumeric() || chars[i - 1] == '_'));
        if starts_number {
            out.push(std::mem::take(&mut current));
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || chars[i] == '.'
                    || chars[i] == 'e'
                    || chars[i] == 'E'
                    || ((chars[i] == '-' || chars[i] == '+') && matches!(chars[i - 1], 'e' | 'E')))
            {
                i += 1;
            }
            out.push(chars[start..i].iter().collect());
        } else {
            current.push(chars[i]);
            i += 1;
        }
    }
    out.push(current);
    out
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
