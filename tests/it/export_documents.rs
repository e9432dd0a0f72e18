//! Every JSON document ridegen writes, pinned against a golden copy in
//! `tests/fixtures/export/` (written by the binary from the specs in `specs/`, and for
//! operating points from `double_pendulum_points.toml` beside the copies): the same keys
//! in the same order, the same array lengths, the same strings, booleans and nulls, and
//! numbers within a tolerance that says where they come from.
//!
//! * Numbers of the derivation, the plants and the simulations are computed in double
//!   precision without BLAS from exact rationals and fixed inputs: relative 1e-9 (six orders
//!   above rounding for condition numbers up to 1e6), absolute 1e-12 for values that round
//!   to zero.
//! * Passive H∞ norms carry the norm's own relative tolerance 1e-7 (`HinfOptions::rel_tol`):
//!   relative 1e-6.
//! * What an LMI or Riccati design produces (gains, γ, verified norms, solver iterations, the
//!   reasons a design failed, which quote solver numbers) differs between CPUs' BLAS kernels:
//!   only its kind is compared (a number stays a number, `null` stays `null`, a string a
//!   string), never its value.
//!
//! The simulation with controllers reads them from the golden synthesis document, so its
//! numbers depend on no solver.
//!
//! Regenerate a golden copy only when a layout changes on purpose (the command of its test,
//! with `--json tests/fixtures/export/NAME.json`), and say so in the commit.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where the golden documents are.
const GOLDEN: &str = "tests/fixtures/export";

/// How a value of a document is compared with the golden one.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Compare {
    /// Numbers within `relative` (and `absolute` near zero); everything else exactly.
    Close { relative: f64, absolute: f64 },
    /// Only the kind of each value, and the structure (keys, their order, lengths).
    Kind,
}

/// Computed numbers of derivations, plants and simulations.
const COMPUTED: Compare = Compare::Close {
    relative: 1e-9,
    absolute: 1e-12,
};
/// Passive H∞ norms.
const NORM: Compare = Compare::Close {
    relative: 1e-6,
    absolute: 1e-12,
};

/// How the value at `path` (its keys from the root; array indices are left out) is
/// compared.
type Policy = fn(&[&str]) -> Compare;

fn computed(_: &[&str]) -> Compare {
    COMPUTED
}

/// `synth --json` and `build`'s `synth_*.json`: the designs are the solver's.
fn synthesis(path: &[&str]) -> Compare {
    match path.first().copied() {
        Some(
            "state_feedback" | "output_feedback" | "robust" | "robust_output_feedback" | "notes",
        ) => Compare::Kind,
        Some("passive_hinf" | "physical_passive_hinf") => NORM,
        _ => COMPUTED,
    }
}

/// `build`'s `synth_robust.json`: a robust design throughout.
fn design(_: &[&str]) -> Compare {
    Compare::Kind
}

/// `synth --sweep --json`.
fn gain_sweep(path: &[&str]) -> Compare {
    match path.first().copied() {
        Some("free" | "sweep") if path.last() != Some(&"gain_bound") => Compare::Kind,
        Some("passive_hinf") => NORM,
        _ => COMPUTED,
    }
}

/// `synth --sweep-limit --json`: the limits are the argument's, the rest the solver's.
fn limit_sweep(path: &[&str]) -> Compare {
    match path {
        ["points", "limit"] | ["breaks"] => COMPUTED,
        ["points", ..] => Compare::Kind,
        _ => COMPUTED,
    }
}

/// `build`'s `metrics.json`: its loops run the build's own (solver's) designs.
fn build_metrics(path: &[&str]) -> Compare {
    match path.first().copied() {
        Some("table" | "per_loop" | "robust_worst_case") => Compare::Kind,
        _ => COMPUTED,
    }
}

/// Every difference between `actual` and `golden` under `at`, one line each.
fn differences(actual: &Value, golden: &Value, policy: Policy) -> Vec<String> {
    let mut found = Vec::new();
    compare(actual, golden, policy, &mut Vec::new(), "", &mut found);
    found
}

fn compare<'a>(
    actual: &'a Value,
    golden: &'a Value,
    policy: Policy,
    keys: &mut Vec<&'a str>,
    at: &str,
    found: &mut Vec<String>,
) {
    let how = policy(keys);
    match (actual, golden) {
        (Value::Object(a), Value::Object(g)) => {
            let (a_keys, g_keys): (Vec<_>, Vec<_>) = (a.keys().collect(), g.keys().collect());
            if a_keys != g_keys {
                found.push(format!("{at}: keys {a_keys:?}, golden {g_keys:?}"));
                return;
            }
            for (key, value) in a {
                keys.push(key);
                compare(value, &g[key], policy, keys, &format!("{at}.{key}"), found);
                keys.pop();
            }
        }
        (Value::Array(a), Value::Array(g)) => {
            if a.len() != g.len() {
                found.push(format!("{at}: {} entries, golden {}", a.len(), g.len()));
                return;
            }
            for (i, (a, g)) in a.iter().zip(g).enumerate() {
                compare(a, g, policy, keys, &format!("{at}[{i}]"), found);
            }
        }
        (Value::Number(a), Value::Number(g)) => {
            if let Compare::Close { relative, absolute } = how {
                let (a, g) = (a.as_f64().unwrap(), g.as_f64().unwrap());
                if (a - g).abs() > absolute + relative * a.abs().max(g.abs()) {
                    found.push(format!("{at}: {a:e}, golden {g:e}"));
                }
            }
        }
        (Value::String(a), Value::String(g)) => {
            if how != Compare::Kind && a != g {
                found.push(format!("{at}: {a:?}, golden {g:?}"));
            }
        }
        (a, g) if a == g => {}
        (a, g) => found.push(format!("{at}: {a}, golden {g}")),
    }
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs ridegen with `args`; panics with its stderr unless it succeeds.
fn ridegen(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .expect("ridegen runs");
    assert!(
        out.status.success(),
        "ridegen {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Asserts that the document at `path` matches `tests/fixtures/export/GOLDEN` under `policy`.
fn assert_golden(path: &Path, golden: &str, policy: Policy) {
    let actual = read_json(path);
    let expected = read_json(&Path::new(GOLDEN).join(golden));
    let found = differences(&actual, &expected, policy);
    assert!(
        found.is_empty(),
        "{} differs from {GOLDEN}/{golden}:\n{}",
        path.display(),
        found.join("\n")
    );
}

/// Runs `ridegen ARGS --json FILE` and compares FILE with the golden copy.
fn assert_document(args: &[&str], golden: &str, policy: Policy) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("document.json");
    let mut all = args.to_vec();
    all.extend(["--json", json.to_str().unwrap()]);
    ridegen(&all);
    assert_golden(&json, golden, policy);
}

/// The comparison itself finds what it must: a changed key order, a renamed key, a
/// changed string, a number outside its tolerance, a number that became null, a shorter
/// array; and lets a solver's numbers and reasons differ.
#[test]
fn the_comparison_finds_every_kind_of_change() {
    let golden = serde_json::json!({
        "model": "car", "passive_hinf": 2.0, "A": [[1.0, 0.0]],
        "state_feedback": { "K": [[3.0]], "error": "γ 1.5" },
    });
    let same = differences(&golden, &golden, synthesis);
    assert!(same.is_empty(), "{same:?}");
    let solver = serde_json::json!({
        "model": "car", "passive_hinf": 2.000_000_1, "A": [[1.0 + 1e-12, 1e-13]],
        "state_feedback": { "K": [[-7.0]], "error": "γ 1.6" },
    });
    let same = differences(&solver, &golden, synthesis);
    assert!(same.is_empty(), "{same:?}");
    let changed = [
        serde_json::json!({
            "passive_hinf": 2.0, "model": "car", "A": [[1.0, 0.0]],
            "state_feedback": { "K": [[3.0]], "error": "γ 1.5" },
        }),
        serde_json::json!({
            "model": "car", "passive_hinf": 2.0, "A": [[1.0, 0.0]],
            "state_feedback": { "gain": [[3.0]], "error": "γ 1.5" },
        }),
        serde_json::json!({
            "model": "truck", "passive_hinf": 2.0, "A": [[1.0, 0.0]],
            "state_feedback": { "K": [[3.0]], "error": "γ 1.5" },
        }),
        serde_json::json!({
            "model": "car", "passive_hinf": 2.0, "A": [[1.000_001, 0.0]],
            "state_feedback": { "K": [[3.0]], "error": "γ 1.5" },
        }),
        serde_json::json!({
            "model": "car", "passive_hinf": 2.0, "A": [[1.0, 0.0]],
            "state_feedback": { "K": [[null]], "error": "γ 1.5" },
        }),
        serde_json::json!({
            "model": "car", "passive_hinf": 2.0, "A": [[1.0]],
            "state_feedback": { "K": [[3.0]], "error": "γ 1.5" },
        }),
    ];
    for document in &changed {
        assert_eq!(
            differences(document, &golden, synthesis).len(),
            1,
            "{document}"
        );
    }
}

#[test]
fn derive_json_of_the_quarter_car() {
    assert_document(
        &["derive", "specs/quarter_car.toml", "--quiet"],
        "derive_quarter_car.json",
        computed,
    );
}

#[test]
fn derive_json_of_the_full_car() {
    assert_document(
        &["derive", "specs/full_car_8dof_seat.toml", "--quiet"],
        "derive_full_car.json",
        computed,
    );
}

/// A spec with `[[operating_points]]`: `selected_operating_point` and `operating_points` (the
/// equilibria found by Newton's method, converged far below the tolerance).
#[test]
fn derive_json_with_operating_points() {
    assert_document(
        &[
            "derive",
            "tests/fixtures/export/double_pendulum_points.toml",
            "--quiet",
        ],
        "derive_double_pendulum_points.json",
        computed,
    );
}

#[test]
fn audit_json_of_the_full_car() {
    assert_document(
        &["audit", "specs/full_car_8dof_seat.toml"],
        "audit_full_car.json",
        computed,
    );
}

/// The realizable formulation with `[synthesis.robust]`: the nominal designs, the robust one
/// and the output feedback's analysis over its box.
#[test]
fn synth_json_of_the_quarter_car() {
    assert_document(
        &["synth", "specs/quarter_car.toml"],
        "synth_quarter_car.json",
        synthesis,
    );
    assert_document(
        &["synth", "specs/quarter_car.toml", "--formulation", "paper"],
        "synth_paper_quarter_car.json",
        synthesis,
    );
}

#[test]
fn synth_sweep_json_of_the_quarter_car() {
    assert_document(
        &["synth", "specs/quarter_car.toml", "--sweep"],
        "synth_sweep_quarter_car.json",
        gain_sweep,
    );
}

/// A limit sweep with a value that has no design (by a factor of two) and two that have.
#[test]
fn synth_sweep_limit_json_of_the_quarter_car() {
    assert_document(
        &[
            "synth",
            "specs/quarter_car.toml",
            "--sweep-limit",
            "travel=0.1..0.4:3",
        ],
        "synth_sweep_limit_quarter_car.json",
        limit_sweep,
    );
}

#[test]
fn simulate_json_of_the_quarter_car() {
    assert_document(
        &["simulate", "specs/quarter_car.toml"],
        "simulate_passive_quarter_car.json",
        computed,
    );
    let controllers = PathBuf::from(GOLDEN).join("synth_quarter_car.json");
    assert_document(
        &[
            "simulate",
            "specs/quarter_car.toml",
            "--controllers",
            controllers.to_str().unwrap(),
        ],
        "simulate_quarter_car.json",
        computed,
    );
}

/// `build`'s documents: the derivation as `derive --json` has it, the designs as `synth
/// --json` has them (the robust one in a file of its own), the metrics and the manifest.
#[test]
fn build_json_documents_of_the_quarter_car() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("build");
    ridegen(&[
        "build",
        "specs/quarter_car.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_golden(&out.join("model.json"), "derive_quarter_car.json", computed);
    assert_golden(
        &out.join("synth_paper.json"),
        "synth_paper_quarter_car.json",
        synthesis,
    );
    assert_golden(
        &out.join("synth_realizable.json"),
        "build_synth_realizable.json",
        synthesis,
    );
    assert_golden(
        &out.join("synth_robust.json"),
        "build_synth_robust.json",
        design,
    );
    assert_golden(
        &out.join("metrics.json"),
        "build_metrics.json",
        build_metrics,
    );
    assert_golden(
        &out.join("ridegen-build.json"),
        "build_ridegen-build.json",
        computed,
    );
}
