//! The names the generated code defines are reserved in the spec (`ridegen::spec::
//! reserved_in_model`), read from what the templates really emit: every template is rendered
//! for models that between them take every branch of the templates (each kind of controller,
//! the equilibrium solved and checked, the nonlinear dynamics, the linear solve and the
//! `no_std` helpers), every identifier the C, Rust and MATLAB define at the top level is
//! collected, and each must be reserved. A top-level line of a form the collector does not
//! know fails the test, so a template that starts to emit a new kind of definition cannot slip
//! past it. A spec that declares such a name is a located error (exit 2).

use crate::support::harness;
use ridegen::codegen::{self, Controllers, GenerateOptions, GeneratedFile};
use ridegen::control::Controller;
use ridegen::mechanics::Derivation;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The identifier at the start of `text`.
fn identifier(text: &str) -> String {
    text.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The name a C top-level line defines, `None` for a line that defines none (preprocessor
/// conditionals, includes, comments, braces, `extern "C"`); panics on any other form.
fn c_definition(line: &str, file: &str) -> Option<String> {
    let skipped = [
        "#include ",
        "#ifndef ",
        "#ifdef ",
        "#endif",
        "/*",
        "*/",
        "extern \"C\" {",
        "typedef struct {",
    ];
    if line.is_empty() || line == "{" || line == "}" || skipped.iter().any(|s| line.starts_with(s))
    {
        return None;
    }
    if let Some(rest) = line.strip_prefix("#define ") {
        return Some(identifier(rest));
    }
    // The closing line of a typedef: `} NAME;`.
    if let Some(rest) = line.strip_prefix("} ") {
        return Some(identifier(rest));
    }
    // A function, declared or defined: `[static] TYPE [*]NAME(`.
    let words: Vec<&str> = line.split('(').next().unwrap().split_whitespace().collect();
    let known_type = |w: &str| ["void", "int", "double"].contains(&w) || w.ends_with("_t");
    match words.as_slice() {
        ["static", ty, name] | [ty, name] if known_type(ty) && line.contains('(') => {
            Some(identifier(name.trim_start_matches('*')))
        }
        _ => panic!("{file}: a top-level line of a form the collector does not know: {line:?}"),
    }
}

/// The name a Rust top-level line defines, `None` for one that defines none (attributes,
/// comments, `impl` blocks, braces, the end of a signature); panics on any other form.
fn rust_definition(line: &str, file: &str) -> Option<String> {
    if line.is_empty()
        || line == "}"
        || line.starts_with("//")
        || line.starts_with("#[")
        || line.starts_with("#![")
        || line.starts_with("impl ")
        || line.starts_with(')')
    {
        return None;
    }
    let definition = [
        "pub const fn ",
        "pub const ",
        "pub fn ",
        "pub struct ",
        "pub enum ",
    ]
    .into_iter()
    .chain(["const fn ", "const ", "fn ", "struct ", "enum ", "static "])
    .find_map(|start| line.strip_prefix(start));
    match definition {
        Some(rest) => Some(identifier(rest)),
        None => panic!("{file}: a top-level line of a form the collector does not know: {line:?}"),
    }
}

/// Every identifier the generated files define at the top level: C macros, types and
/// functions, the Rust module's items, the MATLAB functions (each file's, and its local ones).
fn defined_identifiers(files: &[GeneratedFile]) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for file in files {
        let path = file.path.display().to_string();
        let extension = file.path.extension().unwrap().to_str().unwrap();
        // The seal (the last line) is a comment in every language.
        let top_level = file
            .contents
            .lines()
            .filter(|l| !l.starts_with(|c: char| c.is_whitespace()));
        for line in top_level {
            let name = match extension {
                "h" | "c" => c_definition(line, &path),
                "rs" => rust_definition(line, &path),
                "m" => line
                    .strip_prefix("function ")
                    .map(|signature| identifier(signature.rsplit('=').next().unwrap().trim())),
                "toml" => None,
                other => panic!("{path}: a generated file of an unknown kind `{other}`"),
            };
            names.extend(name.filter(|n| !n.is_empty()));
        }
    }
    names
}

/// The spec text `text` as model `car`.
fn as_car(text: &str, name: &str) -> String {
    assert!(text.contains(&format!("name = \"{name}\"")));
    text.replacen(&format!("name = \"{name}\""), "name = \"car\"", 1)
}

/// The files generated for `text` (model `car`) with a state feedback, an output feedback of
/// order 1 and `robust` (0: none, 1: a static robust state feedback, 2: a dynamic one of order
/// 2), all zero but for a stable Ac: what they compute does not matter here, only what they
/// define.
fn generated(text: &str, robust: usize) -> Vec<GeneratedFile> {
    let spec = ridegen::spec::from_str(Path::new("car.toml"), text).unwrap();
    let derivation = Derivation::from_spec(&spec).unwrap();
    let ss = &derivation.state_space;
    let (nx, nu, ny) = (ss.a.nrows(), ss.b.ncols(), ss.measured.c.nrows());
    let zeros = nalgebra::DMatrix::zeros;
    let state_feedback = Controller::StateFeedback { k: zeros(nu, nx) };
    let output_feedback = Controller::OutputFeedback {
        ac: -nalgebra::DMatrix::identity(1, 1),
        bc: zeros(1, ny),
        cc: zeros(nu, 1),
        dc: zeros(nu, ny),
    };
    let robust_controller = match robust {
        0 => None,
        1 => Some(Controller::StateFeedback { k: zeros(nu, nx) }),
        _ => Some(Controller::DynamicStateFeedback {
            ac: -nalgebra::DMatrix::identity(2, 2),
            bc: zeros(2, nx),
            cc: zeros(nu, 2),
            dc: zeros(nu, nx),
        }),
    };
    let controllers = Controllers {
        state_feedback: Some(&state_feedback),
        output_feedback: Some(&output_feedback),
        robust: robust_controller.as_ref(),
    };
    let mut options = GenerateOptions::new("car.toml", "out");
    options.sample_time = Some(1e-3);
    codegen::generate(&derivation, &controllers, &options).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_identifier_the_templates_emit_is_reserved() {
    let quarter_car = as_car(&harness::spec_file("quarter_car"), "quarter_car");
    let files: Vec<GeneratedFile> = [
        // Linear, diagonal M: the dynamic robust state feedback, then the static one.
        generated(&quarter_car, 2),
        generated(&quarter_car, 1),
        // Nonlinear, its operating point solved by Newton's method; a fourth power makes the
        // `no_std` Rust carry its powi.
        generated(
            &as_car(
                &harness::CART_HANGING_MASS.replace("a*y^2", "a*y^4"),
                "cart_hanging",
            ),
            0,
        ),
        // Its operating point checked, not solved.
        generated(&as_car(&harness::cart_held_at_rest(), "cart_fixed"), 0),
        // A non-diagonal mass matrix: the generated linear solve.
        generated(&as_car(harness::DOUBLE_PENDULUM, "double_pendulum"), 0),
    ]
    .concat();
    let identifiers = defined_identifiers(&files);
    // The models above take every branch of the templates that defines something: a change
    // that loses one (a model that no longer solves its equilibrium, say) fails here instead
    // of leaving the branch unchecked.
    for branch in [
        "CAR_NX",
        "CAR_RSF_NXC",
        "car_params_t",
        "car_rsf_state_t",
        "car_of_closed_loop",
        "car_rsf_step",
        "car_rsf_control",
        "car_equilibrium",
        "car_newton_step",
        "car_check_equilibrium",
        "car_nonlinear_dynamics",
        "car_solve",
        "car_state_space_settled",
        "Params",
        "RsfState",
        "EquilibriumError",
        "solve",
        "abs",
        "powi",
        "closed_loop",
    ] {
        assert!(
            identifiers.contains(branch),
            "`{branch}` is no longer generated for these models: {identifiers:?}"
        );
    }
    let free: Vec<&String> = identifiers
        .iter()
        .filter(|name| ridegen::spec::reserved_in_model("car", name).is_none())
        .collect();
    assert!(
        free.is_empty(),
        "generated but not reserved (add them to src/spec/reserved.rs): {free:?}"
    );
}

/// A spec declaring a generated identifier is refused where the name is, with exit code 2,
/// before any code is generated: `CAR_RSF_NXC` (a macro of the dynamic robust state feedback)
/// would otherwise be replaced by the preprocessor in the parameter struct, and the C would
/// not compile.
#[test]
fn a_spec_declaring_a_generated_identifier_is_a_located_error() {
    let spec = as_car(&harness::spec_file("quarter_car"), "quarter_car");
    for name in [
        "CAR_NX",
        "CAR_SAMPLE_TIME",
        "CAR_RSF_NXC",
        "CAR_RSF_SAMPLE_TIME",
        "CAR_H",
        "car_params_t",
        "car_equilibrium",
        "car_check_equilibrium",
        "car_matrices",
        "car_rsf_step",
        "car_rsf_state_t",
        "RsfState",
        "EquilibriumError",
        "NE",
        "M_PI",
        "M_E",
        "EOF",
        "NULL",
        "linux",
        "a__b",
    ] {
        let text = spec.replacen(
            "[parameters]\n",
            &format!("[parameters]\n{name} = {{ value = 1.0 }}\n"),
            1,
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("car.toml");
        std::fs::write(&path, &text).unwrap();
        let run = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .args(["generate"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        let line = text
            .lines()
            .position(|l| l.starts_with(&format!("{name} =")))
            .unwrap()
            + 1;
        assert_eq!(run.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: {}:{line}:", path.display())),
            "{name}: {stderr}"
        );
        assert!(
            stderr.contains(&format!("`{name}` cannot be the name of")),
            "{name}: {stderr}"
        );
        assert!(
            !dir.path().join("out/c").exists(),
            "{name}: code was generated"
        );
    }
}
