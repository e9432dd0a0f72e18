//! The robust design's ride-comfort promise per vertex (`comfort_reduction` of
//! `[synthesis.robust]`, `ridegen::synthesis::robust_comfort`), checked apart from the code
//! that computes it: every vertex re-derived here from the spec's text, the failed actuator's
//! force scaled in the model, the exported controller and the passive car simulated by
//! `ridegen::sim::run`, and the body's W_k-weighted RMS taken from the simulated coordinate
//! acceleration (not from the output's C x + D u + D w rows the library uses).

use ridegen::control::Controller;
use ridegen::mechanics::Derivation;
use ridegen::sim::ScenarioSettings;
use ridegen::sim::iso2631::{Weighting, rms};
use ridegen::synthesis::ComfortCheck;
use ridegen::synthesis::{RobustError, robust_controller, robust_design};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

use crate::support::harness::with_parameter;

const SPEC: &str = "specs/quarter_car_robust.toml";

/// A spec's text, loaded and derived.
fn load(text: &str) -> (ridegen::spec::Spec, Derivation) {
    let spec = ridegen::spec::from_str(Path::new(SPEC), text).unwrap_or_else(|e| panic!("{e}"));
    let d = Derivation::from_spec(&spec).unwrap();
    (spec, d)
}

/// The W_k-weighted RMS of the body's acceleration (coordinate `z_s`), passive and with
/// `controller`, on the spec's bump, for the model of `text` at sprung mass `m_s` with the
/// actuator at `effectiveness` of its force (1: healthy).
fn body_wk_rms(text: &str, m_s: f64, effectiveness: f64, controller: &Controller) -> (f64, f64) {
    let (spec, mut d) = load(&with_parameter(text, "m_s", m_s));
    // The failed actuator delivers its share of the command: the model's B column and the
    // outputs' control feedthrough (the acceleration here comes from B).
    d.state_space.b.column_mut(0).scale_mut(effectiveness);
    let settings = ScenarioSettings::from_spec(&spec, &d.model).unwrap();
    assert_eq!(settings.kind, ridegen::sim::ScenarioKind::Bump);
    let sim = ridegen::sim::run(&d, &settings, &[("robust".into(), controller.clone())]).unwrap();
    let body = d
        .state_space
        .state_names
        .iter()
        .position(|s| s == "z_s")
        .unwrap();
    let wk = Weighting::wk();
    let weighted = |i: usize| {
        let r = &sim.loops[i].response;
        let acc: Vec<f64> = r.acceleration.column(body).iter().copied().collect();
        rms(&wk.apply(&acc, sim.grid.step).unwrap())
    };
    (weighted(0), weighted(1))
}

/// The shipped robust quarter car keeps its promise (W_k RMS of the body acceleration at least
/// 20 % below the passive car's at each of its four vertices on the bump), and each reported
/// number is the one computed here.
#[test]
fn the_robust_quarter_car_keeps_its_comfort_promise_at_every_vertex() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let (spec, d) = load(&text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let controller = robust_controller(&d, &result).unwrap();
    // The W_k filter runs inside the exported controller.
    assert!(controller.order() > 0);
    let [check]: &[ComfortCheck; 1] = result.comfort.as_slice().try_into().unwrap();
    assert_eq!(
        (
            check.output.as_str(),
            check.required,
            check.scenario.as_str()
        ),
        ("body_acc", Some(0.2), "bump")
    );
    // Corners (m_s 250, 400) in spec order, each healthy then with f at half force.
    let vertices = [(250.0, 1.0), (250.0, 0.5), (400.0, 1.0), (400.0, 0.5)];
    assert_eq!(check.vertices.len(), vertices.len());
    for (v, &(m_s, effectiveness)) in check.vertices.iter().zip(&vertices) {
        let (passive, robust) = body_wk_rms(&text, m_s, effectiveness, &controller);
        // The same simulation (exact discretization of the same model) and the same filter:
        // equal but for the rounding of C x + D u against the solved acceleration.
        for (here, reported, what) in [
            (passive, v.passive, "passive"),
            (robust, v.robust, "robust"),
        ] {
            assert!(
                (here - reported).abs() <= 1e-9 * here,
                "{}: {what} {here} here, {reported} reported",
                v.vertex
            );
        }
        assert!(
            robust <= 0.8 * passive && check.passes(v),
            "{}: {robust} against passive {passive}",
            v.vertex
        );
        assert!((v.reduction() - (1.0 - robust / passive)).abs() <= 1e-9);
    }
    // A failed actuator changes nothing of the passive car.
    for pair in check.vertices.chunks(2) {
        assert!((pair[0].passive - pair[1].passive).abs() <= 1e-12 * pair[0].passive);
    }
}

/// A reduction no design reaches here (99 %) is a broken promise: `synth` ends with exit code
/// 2 and the error at the demanded value, naming the vertex with the least reduction.
#[test]
fn a_comfort_promise_not_kept_is_a_located_error() {
    let text = std::fs::read_to_string(SPEC).unwrap().replacen(
        "{ body_acc = 0.2 }",
        "{ body_acc = 0.99 }",
        1,
    );
    let (spec, d) = load(&text);
    match robust_design(&spec, &d) {
        Err(RobustError::Promise { setting, message }) => {
            assert_eq!(
                setting,
                ridegen::spec::Setting::RobustComfort("body_acc".into())
            );
            assert!(
                message.contains("expected at least 99.0 % below"),
                "{message}"
            );
        }
        other => panic!("a 99 % reduction is accepted: {other:?}"),
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("car.toml");
    std::fs::write(&path, &text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .arg("synth")
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let (line, column) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("0.99").map(|c| (i + 1, c + 1)))
        .unwrap();
    let located = format!(
        "error: {}:{line}:{column}: robust state feedback: at vertex `",
        path.display()
    );
    assert!(stderr.contains(&located), "{located}\n{stderr}");
    // The least reduction of the design (the same gain as with 20 %: the promise is checked
    // after the design, which it does not change) is at the heavy corner with f at half force.
    assert!(
        stderr.contains("at vertex `m_s = 400, f at 50 %` on the bump"),
        "{stderr}"
    );
}

/// `comfort_reduction`'s mistakes are errors at the offending name or value.
#[test]
fn comfort_reduction_errors_are_located() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    for (to, message) in [
        ("{ body_acc = 1.0 }", "expected a number in [0, 1)"),
        ("{ body_acc = -0.1 }", "expected a number in [0, 1)"),
        ("{ body_acc = nan }", "expected a number in [0, 1)"),
        ("{ body_ac = 0.5 }", "is not a performance output"),
    ] {
        let changed = text.replacen("{ body_acc = 0.2 }", to, 1);
        let e = ridegen::spec::from_str(Path::new("car.toml"), &changed)
            .err()
            .unwrap_or_else(|| panic!("`{to}` is accepted"))
            .to_string();
        let line = changed
            .lines()
            .position(|l| l.contains(to))
            .map(|i| i + 1)
            .unwrap();
        assert!(
            e.contains(message) && e.starts_with(&format!("car.toml:{line}:")),
            "`{to}` (line {line}): {e}"
        );
    }
}

/// An output of `wk` without a promise is reported, on the bump and on the ISO road the spec
/// declares, in `synth --json` (`"robust"."comfort"`), never failing the design.
#[test]
fn comfort_outputs_are_reported_on_the_bump_and_the_declared_road() {
    let text = std::fs::read_to_string(SPEC)
        .unwrap()
        .replacen("comfort_reduction = { body_acc = 0.2 }\n", "", 1)
        .replacen(
            "scenario = \"bump\"",
            "scenario = \"iso8608:C\"\nduration = 4.0",
            1,
        );
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = (dir.path().join("car.toml"), dir.path().join("synth.json"));
    std::fs::write(&path, &text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .arg("synth")
        .arg(&path)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains(
            "comfort: W_k-weighted RMS of body_acc (m/s^2), scenario iso8608:C, reported"
        ),
        "{stdout}"
    );
    let document: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let comfort = document["robust"]["comfort"].as_array().unwrap();
    let scenarios: Vec<&str> = comfort
        .iter()
        .map(|c| c["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(scenarios, ["bump", "iso8608:C"]);
    for c in comfort {
        assert_eq!(c["output"], "body_acc");
        assert!(c["required_reduction"].is_null());
        let vertices = c["vertices"].as_array().unwrap();
        assert_eq!(vertices.len(), 4);
        for v in vertices {
            let (passive, robust) = (
                v["passive_wk_rms"].as_f64().unwrap(),
                v["robust_wk_rms"].as_f64().unwrap(),
            );
            assert!(passive > 0.0 && robust > 0.0, "{v}");
            let reduction = v["reduction"].as_f64().unwrap();
            assert!((reduction - (1.0 - robust / passive)).abs() <= 1e-12, "{v}");
            assert_eq!(v["pass"], true);
        }
    }
}
