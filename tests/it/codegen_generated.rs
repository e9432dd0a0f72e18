//! `generated/` is what `ridegen generate` writes for the specs in `specs/` (rust-analyzer's
//! "generated code cannot go stale" test), and what is committed there compiles.

use std::path::Path;
use std::process::Command;

use nalgebra::{Complex, DMatrix};
use ridegen::codegen::{ControllerSource, Designs};
use ridegen::control::Controller;
use ridegen::synthesis::{Formulation, robust_controller, robust_design, synthesize};

const SPECS: [&str; 3] = ["quarter_car", "half_car_pitch", "full_car_8dof_seat"];

#[test]
fn generated_code_is_up_to_date() {
    let mut stale = Vec::new();
    for spec in SPECS {
        let spec_path = format!("specs/{spec}.toml");
        let generation = ridegen::codegen::generate_from_spec(
            Path::new(&spec_path),
            Path::new("generated"),
            None,
            ControllerSource::Record,
            None,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            generation.failures.is_empty(),
            "{spec}: {:?}",
            generation.failures
        );
        let problems = ridegen::codegen::check_freshness(
            Path::new("generated"),
            &generation.files,
            &generation.model,
        )
        .unwrap();
        if !problems.is_empty() {
            let list: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
            stale.push(format!(
                "{}\n  regenerate with: cargo run -- {}",
                list.join("\n"),
                generation.command.trim_start_matches("ridegen ")
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "generated/ is stale:\n{}",
        stale.join("\n")
    );
}

/// The committed designs record (`generated/designs/`) against a fresh synthesis on this
/// machine: the same method, the same γ, γ* and verified norm to 1e-5 relative, the same
/// state-feedback gain and output-feedback controller (transfer function at 25 frequencies)
/// to 1e-3 relative to their size. The tolerances: γ* ends a bisection on the Riccati test,
/// whose verdict near γ* is decided within about 1e-7–1e-6 relative, and another machine's
/// kernels (faer's SVD in the CARE's least squares) may move that verdict; the central
/// controller at the 1 % back-off moves about a hundred times as much (measured on the
/// corpus, `tests/it/synth_corpus.rs`). With every OpenBLAS kernel tried here the designs of
/// this car are bit-identical. A spec with `[synthesis.robust]` has its robust state
/// feedback compared too.
#[test]
fn committed_designs_match_a_fresh_synthesis() {
    for spec in SPECS {
        committed_design_matches_a_fresh_synthesis(spec);
    }
}

fn committed_design_matches_a_fresh_synthesis(spec: &str) {
    let record_path = Path::new("generated").join(ridegen::codegen::record_path(spec));
    let text = std::fs::read_to_string(&record_path).unwrap();
    let committed = Designs::parse(&text, &record_path).unwrap();
    let loaded = ridegen::spec::load(Path::new(&format!("specs/{spec}.toml"))).unwrap();
    let derivation = ridegen::mechanics::Derivation::from_spec(&loaded).unwrap();
    let fresh = synthesize(&derivation, Formulation::Realizable).unwrap();
    let mut fresh = Designs::of(
        &fresh,
        committed.spec_digest.clone(),
        committed.operating_point.clone(),
    );
    if derivation.synthesis.robust.is_some() {
        let result = robust_design(&loaded, &derivation).unwrap_or_else(|e| panic!("{e}"));
        let controller = robust_controller(&derivation, &result).unwrap();
        fresh = fresh.with_robust(Ok((&result, &controller)));
    }
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-5 * a.abs().max(b.abs()),
            "{spec}, {what}: committed {a}, fresh {b}"
        );
    };
    for (c, f, what) in [
        (
            &committed.state_feedback,
            &fresh.state_feedback,
            "state feedback",
        ),
        (
            committed.output_feedback.as_ref().unwrap(),
            fresh.output_feedback.as_ref().unwrap(),
            "output feedback",
        ),
    ] {
        assert_eq!(c.method, f.method, "{what}");
        close(c.gamma.unwrap(), f.gamma.unwrap(), what);
        close(c.gamma_optimal.unwrap(), f.gamma_optimal.unwrap(), what);
        close(c.verified_hinf.unwrap(), f.verified_hinf.unwrap(), what);
    }
    // The robust state feedback: an interior-point solution at the backed-off level, as
    // reproducible as the Riccati designs (about 1e-10 relative between OpenBLAS kernels
    // measured on the quarter car), so the same tolerances. Its realization is fixed (the
    // model's states and the weights' filters'), so its matrices are compared entry by entry.
    assert_eq!(
        committed.robust_state_feedback.is_some(),
        fresh.robust_state_feedback.is_some(),
        "{spec}: robust state feedback recorded"
    );
    if let (Some(c), Some(f)) = (
        &committed.robust_state_feedback,
        &fresh.robust_state_feedback,
    ) {
        let what = "robust state feedback";
        assert_eq!(c.method, f.method, "{spec}: {what}");
        close(c.gamma.unwrap(), f.gamma.unwrap(), what);
        close(c.gamma_optimal.unwrap(), f.gamma_optimal.unwrap(), what);
        close(c.verified_hinf.unwrap(), f.verified_hinf.unwrap(), what);
        let path = Path::new("x");
        let matrices = |c: Controller| match c {
            Controller::StateFeedback { k } => vec![k],
            Controller::DynamicStateFeedback { ac, bc, cc, dc } => vec![ac, bc, cc, dc],
            Controller::OutputFeedback { .. } => panic!("{spec}: a robust output feedback"),
        };
        let (m0, m1) = (
            matrices(committed.robust_controller(path).unwrap().unwrap()),
            matrices(fresh.robust_controller(path).unwrap().unwrap()),
        );
        assert_eq!(m0.len(), m1.len(), "{spec}: {what}'s form");
        for (a, b) in m0.iter().zip(&m1) {
            assert_eq!(a.shape(), b.shape(), "{spec}: {what}");
            assert!((a - b).amax() <= 1e-3 * a.amax(), "{spec}: {what}");
        }
    }
    let path = Path::new("x");
    let (Some(Controller::StateFeedback { k: k0 }), Some(of0)) =
        committed.controllers(path).unwrap()
    else {
        panic!("committed controllers")
    };
    let (Some(Controller::StateFeedback { k: k1 }), Some(of1)) = fresh.controllers(path).unwrap()
    else {
        panic!("fresh controllers")
    };
    assert!((&k0 - &k1).amax() <= 1e-3 * k0.amax(), "{spec}: K");
    // The output feedback's realization is unique only up to a change of its state: compare
    // transfer functions.
    for i in 0..25 {
        let w = 10f64.powf(-2.0 + 5.0 * f64::from(i) / 24.0);
        let (g0, g1) = (frequency_response(&of0, w), frequency_response(&of1, w));
        let scale = g0.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        let diff = (&g0 - &g1).iter().fold(0.0f64, |m, v| m.max(v.norm()));
        assert!(
            diff <= 1e-3 * scale,
            "{spec}: output feedback at ω = {w}: {diff} vs {scale}"
        );
    }
}

/// Cc(jωI − Ac)⁻¹Bc + Dc.
fn frequency_response(c: &Controller, w: f64) -> DMatrix<Complex<f64>> {
    let Controller::OutputFeedback { ac, bc, cc, dc } = c else {
        panic!("an output feedback")
    };
    let n = ac.nrows();
    let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let resolvent = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, w) - cx(ac);
    let x = resolvent.lu().solve(&cx(bc)).expect("jω is not a pole");
    cx(cc) * x + cx(dc)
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

/// The templates fill refused matrices with NaN through one macro per language, not a copy of
/// the fill per function and condition: no template but the macros writes a NaN.
#[test]
fn the_templates_fill_nan_only_in_their_macros() {
    for folder in ["c", "rust", "matlab"] {
        for entry in std::fs::read_dir(Path::new("templates").join(folder)).unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let fills = text.matches("= NAN;").count()
                + text.matches(".fill(f64::NAN)").count()
                + text.matches(" = NaN(").count();
            let macros = path.file_name().unwrap() == "macros.tera";
            assert!(
                if macros { fills == 1 } else { fills == 0 },
                "{}: {fills} NaN fills",
                path.display()
            );
        }
    }
}
