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
use ridegen::synthesis::{robust_controller, robust_design};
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

/// `ridegen synth SPEC --json JSON`: exit code, stdout, stderr and the JSON document.
fn synth_json(text: &str) -> (Option<i32>, String, String, Value) {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = (dir.path().join("car.toml"), dir.path().join("synth.json"));
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .arg("synth")
        .arg(&path)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let document = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // The messages name the file: the same name in every run.
    let name = |bytes: &[u8]| {
        String::from_utf8_lossy(bytes).replace(&path.display().to_string(), "car.toml")
    };
    (
        out.status.code(),
        name(&out.stdout),
        name(&out.stderr),
        document,
    )
}

/// A promise that holds at some vertices and not at others, on the bump and on the spec's
/// ISO road (33 %: the bump's light corner is 37 … 46 % below the passive car, the heavy one
/// 22 … 29 %, the road 6 % above … 2 % below), against the same design with the promise
/// dropped (only reported: the promise is checked after the design, which it does not
/// change). `synth` ends with exit code 2 and one error per scenario, each located at the
/// promise and with a table of every vertex in the design's order, passing and failing ones
/// marked as the reported figures say, the figures those of the reported run; `synth --json`
/// has them as data beside the error, and, reported, without it.
#[test]
fn a_broken_comfort_promise_shows_every_vertex_on_every_scenario() {
    let reported = std::fs::read_to_string(SPEC)
        .unwrap()
        .replacen(
            "scenario = \"bump\"",
            "scenario = \"iso8608:C\"\nduration = 4.0",
            1,
        )
        .replacen("comfort_reduction = { body_acc = 0.2 }\n", "", 1);
    let promised = std::fs::read_to_string(SPEC)
        .unwrap()
        .replacen(
            "scenario = \"bump\"",
            "scenario = \"iso8608:C\"\nduration = 4.0",
            1,
        )
        .replacen("{ body_acc = 0.2 }", "{ body_acc = 0.33 }", 1);
    let required = 0.33;

    // Reported: every figure, and no verdict against a promise.
    let (code, stdout, stderr, document) = synth_json(&reported);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains(
            "comfort: W_k-weighted RMS of body_acc (m/s^2), scenario iso8608:C, reported"
        ),
        "{stdout}"
    );
    let comfort = document["robust"]["comfort"].as_array().unwrap().clone();
    let scenarios: Vec<&str> = comfort
        .iter()
        .map(|c| c["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(scenarios, ["bump", "iso8608:C"]);
    let vertex_names = [
        "m_s = 250",
        "m_s = 250, f at 50 %",
        "m_s = 400",
        "m_s = 400, f at 50 %",
    ];
    for c in &comfort {
        assert_eq!(c["output"], "body_acc");
        assert!(c["required_reduction"].is_null());
        let vertices = c["vertices"].as_array().unwrap();
        let names: Vec<&str> = vertices
            .iter()
            .map(|v| v["name"].as_str().unwrap())
            .collect();
        assert_eq!(names, vertex_names);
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
    // What the promise must then say: on the bump some vertices pass and some fail, on the
    // road none passes (else the case does not test what it is for).
    let verdicts: Vec<Vec<bool>> = comfort
        .iter()
        .map(|c| {
            c["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v["reduction"].as_f64().unwrap() >= required)
                .collect()
        })
        .collect();
    assert_eq!(verdicts[0], [true, true, false, false], "{comfort:?}");
    assert_eq!(verdicts[1], [false; 4], "{comfort:?}");

    // Promised: a located error per scenario, each with every vertex.
    let (code, _, stderr, failed) = synth_json(&promised);
    assert_eq!(code, Some(2), "{stderr}");
    let (line, column) = promised
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("0.33").map(|c| (i + 1, c + 1)))
        .unwrap();
    let lines: Vec<&str> = stderr.lines().collect();
    for (s, (scenario, words)) in [
        ("bump", "on the bump"),
        ("iso8608:C", "on the road iso8608:C"),
    ]
    .into_iter()
    .enumerate()
    {
        assert_eq!(comfort[s]["scenario"], scenario);
        let failing = verdicts[s].iter().filter(|&&pass| !pass).count();
        let head = format!(
            "error: car.toml:{line}:{column}: robust state feedback: the comfort promise of \
             `body_acc` {words} fails at {failing} of 4 vertices"
        );
        let at = lines
            .iter()
            .position(|l| l.starts_with(&head))
            .unwrap_or_else(|| panic!("{head}\n{stderr}"));
        assert!(
            lines[at].contains("expected at least 33.0 % below it"),
            "{}",
            lines[at]
        );
        let header: Vec<&str> = lines[at + 1].split_whitespace().collect();
        assert_eq!(
            header,
            [
                "vertex",
                "passive",
                "robust",
                "at",
                "most",
                "reduction",
                "required"
            ],
            "{stderr}"
        );
        let reported = comfort[s]["vertices"].as_array().unwrap();
        for (i, v) in reported.iter().enumerate() {
            let row = lines[at + 2 + i];
            let name = v["name"].as_str().unwrap();
            let rest = row
                .strip_prefix(&format!("    {name} "))
                .unwrap_or_else(|| panic!("`{name}` not in `{row}`\n{stderr}"));
            let cells: Vec<&str> = rest.split_whitespace().collect();
            let [passive, robust, at_most, reduction, "%", req, "%", verdict] = cells[..] else {
                panic!("{row}");
            };
            let figure = |cell: &str| cell.parse::<f64>().unwrap();
            let (p, r) = (
                v["passive_wk_rms"].as_f64().unwrap(),
                v["robust_wk_rms"].as_f64().unwrap(),
            );
            // Five significant digits: within half a unit of the last.
            for (cell, value) in [(passive, p), (robust, r), (at_most, (1.0 - required) * p)] {
                assert!(
                    (figure(cell) - value).abs() <= 5.01e-5 * value,
                    "{row}: {value}"
                );
            }
            let share = v["reduction"].as_f64().unwrap();
            assert!(
                (figure(reduction) - 100.0 * share).abs() <= 0.0501,
                "{row}: {share}"
            );
            assert_eq!(req, "33.0", "{row}");
            assert_eq!(
                verdict,
                if verdicts[s][i] { "pass" } else { "FAIL" },
                "{row}"
            );
        }
        // The table ends with the vertices.
        assert!(
            lines
                .get(at + 2 + reported.len())
                .is_none_or(|l| l.starts_with("error: ")),
            "{stderr}"
        );
    }
    assert_eq!(
        lines.iter().filter(|l| l.starts_with("error: ")).count(),
        2,
        "{stderr}"
    );
    // The JSON: the error, and the same figures as data, each vertex's verdict.
    let robust = &failed["robust"];
    assert!(
        robust["error"]
            .as_str()
            .unwrap()
            .starts_with("the comfort promise of `body_acc` on the bump fails at 2 of 4"),
        "{robust}"
    );
    let promised_comfort = robust["comfort"].as_array().unwrap();
    assert_eq!(promised_comfort.len(), comfort.len());
    for (s, (c, r)) in promised_comfort.iter().zip(&comfort).enumerate() {
        assert_eq!(c["required_reduction"], required);
        for (i, (v, w)) in c["vertices"]
            .as_array()
            .unwrap()
            .iter()
            .zip(r["vertices"].as_array().unwrap())
            .enumerate()
        {
            // The same design and simulations in the same process build: the same numbers.
            for key in ["name", "passive_wk_rms", "robust_wk_rms", "reduction"] {
                assert_eq!(v[key], w[key], "{key}: {v} against {w}");
            }
            assert_eq!(v["pass"], verdicts[s][i], "{v}");
        }
    }
}
