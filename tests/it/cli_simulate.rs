//! `ridegen simulate` end to end: controllers from a JSON file in the synthesis layout, the
//! metrics JSON, deterministic figures and report, and user errors with exit code 2.

use crate::support::spec_fixtures;

use crate::support::controllers::{output_feedback, state_feedback};
use crate::support::derive_file;
use nalgebra::DMatrix;
use ridegen::control::Controller;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

fn spec(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ridegen-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ridegen(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn rows(m: &DMatrix<f64>) -> Value {
    json!(
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    )
}

fn controllers_file(dir: &Path) -> PathBuf {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let Controller::StateFeedback { k } = state_feedback(&d) else {
        unreachable!()
    };
    let Controller::OutputFeedback { ac, bc, cc, dc } = output_feedback(&d) else {
        unreachable!()
    };
    let document = json!({
        "state_feedback": { "K": rows(&k), "gamma": 2.0 },
        "output_feedback": { "Ac": rows(&ac), "Bc": rows(&bc), "Cc": rows(&cc), "Dc": rows(&dc) },
    });
    let path = dir.join("controllers.json");
    std::fs::write(&path, serde_json::to_string(&document).unwrap()).unwrap();
    path
}

#[test]
fn simulate_writes_metrics_figures_and_report_deterministically() {
    let dir = scratch("simulate");
    let controllers = controllers_file(&dir);
    let spec = spec("full_car_8dof_seat.toml");
    let run = |out: &str| {
        let out_dir = dir.join(out);
        let json = dir.join(format!("{out}.json"));
        let (code, stdout, stderr) = ridegen(&[
            "simulate",
            spec.to_str().unwrap(),
            "--controllers",
            controllers.to_str().unwrap(),
            "--duration",
            "1.5",
            "--out",
            out_dir.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.contains("RMS seat heave acceleration"));
        (out_dir, json)
    };
    let (first, first_json) = run("a");
    let (second, second_json) = run("b");
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(&first_json).unwrap()).unwrap();
    assert_eq!(
        metrics["loops"],
        json!(["passive", "state feedback", "output feedback"])
    );
    assert_eq!(metrics["scenario"]["kind"], "bump");
    assert_eq!(metrics["scenario"]["wheelbase"], 2.4);
    let rms = metrics["table"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["metric"] == "RMS seat heave acceleration")
        .unwrap();
    assert!(rms["relative_to_passive"][1].as_f64().unwrap() < 0.0);
    assert_eq!(
        std::fs::read(&first_json).unwrap(),
        std::fs::read(&second_json).unwrap()
    );
    for name in ridegen::report::FIGURE_NAMES {
        for ext in ["svg", "png"] {
            let file = format!("{name}.{ext}");
            let a = std::fs::read(first.join(&file)).unwrap();
            assert_eq!(
                a,
                std::fs::read(second.join(&file)).unwrap(),
                "{file} differs"
            );
        }
    }
    let report = std::fs::read_to_string(first.join("report.html")).unwrap();
    assert_eq!(
        report,
        std::fs::read_to_string(second.join("report.html")).unwrap()
    );
    assert!(report.contains("Controller designs") && report.contains("K 5×16"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn passive_only_random_road_on_the_quarter_car() {
    let (code, stdout, stderr) = ridegen(&[
        "simulate",
        spec("quarter_car.toml").to_str().unwrap(),
        "--scenario",
        "iso8608:D",
        "--speed",
        "20",
        "--duration",
        "2",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("ISO 8608 class D"));
    assert!(stdout.contains("peak travel, suspension"));
}

#[test]
fn user_errors_exit_with_code_2_and_say_what_is_expected() {
    let dir = scratch("errors");
    let quarter = spec("quarter_car.toml");
    let (code, _, stderr) = ridegen(&[
        "simulate",
        quarter.to_str().unwrap(),
        "--scenario",
        "iso8608:Z",
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("unknown ISO 8608 road class `Z`"),
        "{stderr}"
    );

    let wrong = dir.join("wrong.json");
    std::fs::write(&wrong, r#"{"state_feedback": {"K": [[1, 2, 3]]}}"#).unwrap();
    let (code, _, stderr) = ridegen(&[
        "simulate",
        quarter.to_str().unwrap(),
        "--controllers",
        wrong.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("K of `state feedback` is 1×3; expected 1×4"),
        "{stderr}"
    );

    let none = dir.join("none.json");
    std::fs::write(&none, r#"{"gains": 1}"#).unwrap();
    let (code, _, stderr) = ridegen(&[
        "simulate",
        quarter.to_str().unwrap(),
        "--controllers",
        none.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no controller found"), "{stderr}");

    // A step so long that e^(A·h) overflows (the tyre's mode times 1e300 s): refused as a
    // setting, not simulated into infinities.
    let (code, _, stderr) = ridegen(&[
        "simulate",
        quarter.to_str().unwrap(),
        "--time-step",
        "1e300",
        "--duration",
        "1e301",
    ]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("the time step h = 1e300 s has no finite exact discretization"),
        "{stderr}"
    );

    // A full car without a wheelbase cannot place its rear wheels.
    let text = std::fs::read_to_string(spec("full_car_8dof_seat.toml")).unwrap();
    let no_wheelbase = dir.join("no_wheelbase.toml");
    // (By the name rules: declared positions need no wheelbase.)
    let text = spec_fixtures::without_declarations(&text);
    std::fs::write(&no_wheelbase, text.replace("wheelbase = \"L1 + L2\"\n", "")).unwrap();
    let (code, _, stderr) = ridegen(&["simulate", no_wheelbase.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(stderr.contains("no wheelbase is known"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulation_section_errors_are_located() {
    let text = std::fs::read_to_string(spec("full_car_8dof_seat.toml")).unwrap();
    let check = |from: &str, to: &str, expected: &str| {
        let broken = text.replace(from, to);
        assert_ne!(broken, text);
        let error = ridegen::spec::from_str(Path::new("car.toml"), &broken).unwrap_err();
        let message = error.to_string();
        assert!(message.starts_with("car.toml:"), "{message}");
        assert!(message.contains(expected), "{message}");
    };
    check(
        "speed = 5.0",
        "speed = -5.0",
        "`speed` in [simulation] is -5; expected a finite number > 0",
    );
    check(
        "scenario = \"bump\"",
        "scenario = \"hump\"",
        "unknown scenario `hump`",
    );
    check(
        "seat = \"z_seat\"",
        "seat = \"z_seet\"",
        "(did you mean `z_seat`?)",
    );
    check("speed = 5.0", "sped = 5.0", "unknown key `sped`");
    // The wheelbase is an expression in the parameters, checked when the scenario is built.
    let broken = text.replace("wheelbase = \"L1 + L2\"", "wheelbase = \"L1 + z_s\"");
    let spec = ridegen::spec::from_str(Path::new("car.toml"), &broken).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    let error = ridegen::sim::ScenarioSettings::from_spec(&spec, &d.model).unwrap_err();
    assert!(error.to_string().contains("parameters only"), "{error}");
}

#[test]
fn a_pendulum_is_refused_a_road_and_runs_its_declared_step_and_metrics() {
    let dir = scratch("pendulum");
    let bare = dir.join("pendulum.toml");
    let text = spec_fixtures::pendulum();
    std::fs::write(&bare, &text).unwrap();
    // Its disturbance is a torque: no road scenario may drive it, and the error says where
    // and what to declare.
    for scenario in ["bump", "iso8608:C", "sweep"] {
        let (code, stdout, stderr) =
            ridegen(&["simulate", bare.to_str().unwrap(), "--scenario", scenario]);
        assert_eq!(code, 2, "{stderr}");
        assert!(stdout.is_empty(), "{stdout}");
        let at = format!(
            "error: {}:{}: ",
            bare.display(),
            spec_fixtures::line_column(&text, "\"tau_d\"")
        );
        assert!(stderr.starts_with(&at), "{stderr}");
        for expected in [
            "no disturbance of `pendulum` is a road input (`tau_d` is in \"N m\")",
            &format!("the scenario `{scenario}` drives road inputs only"),
            "`road = { behind = \"0\" }`",
            "scenario = \"step\"",
            "[[metrics]]",
        ] {
            assert!(stderr.contains(expected), "{expected}: {stderr}");
        }
    }
    // `--scenario step` without steps names what is missing.
    let (code, _, stderr) = ridegen(&["simulate", bare.to_str().unwrap(), "--scenario", "step"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("steps no disturbance"), "{stderr}");

    // Declared: the step of the disturbance torque runs, with the declared rows and the
    // spec's units.
    let declared = dir.join("pendulum_declared.toml");
    std::fs::write(&declared, spec_fixtures::pendulum_declared()).unwrap();
    let json = dir.join("metrics.json");
    let (code, stdout, stderr) = ridegen(&[
        "simulate",
        declared.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    // The description names what is stepped, to what, in its unit.
    assert!(
        stdout.contains("steps of tau_d to 0.5 N m at 0.2 s (rise time 0.01 s)"),
        "{stdout}"
    );
    let metrics: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = metrics["table"].as_array().unwrap();
    let labels: Vec<&str> = rows.iter().map(|r| r["metric"].as_str().unwrap()).collect();
    assert_eq!(
        labels,
        [
            "peak angular acceleration",
            "peak joint angle",
            "RMS control torque"
        ]
    );
    let units: Vec<&str> = rows.iter().map(|r| r["unit"].as_str().unwrap()).collect();
    assert_eq!(units, ["rad/s^2", "rad", "N m"]);
    assert_eq!(
        metrics["inputs"],
        json!([{ "name": "tau_d", "source": "step", "value": 0.5 }])
    );
    // Critically damped, the angle creeps up to the static one, τ / (m g l), without
    // overshoot; after 4.8 s (15 time constants) it is within e^-15·16 ≈ 5e-6 of it.
    let angle = rows[1]["values"][0].as_f64().unwrap();
    let settled = 0.5 / 9.81;
    assert!(
        (angle - settled).abs() < 1e-4 * settled,
        "{angle} vs {settled}"
    );
    assert!(rows[0]["values"][0].as_f64().unwrap() > 0.0);
    assert_eq!(
        rows[2]["values"][0].as_f64().unwrap(),
        0.0,
        "passive: no control"
    );
    let report = std::fs::read_to_string(dir.join("out").join("report.html")).unwrap();
    assert!(report.contains("peak joint angle"));
    let road = std::fs::read_to_string(dir.join("out").join("road.svg")).unwrap();
    assert!(road.contains("input (N m)") && !road.contains("road height"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_disturbance_that_is_not_a_road_height_is_held_at_zero_on_the_road() {
    // The quarter car with a payload force: under the name rules only the height in m is a
    // road input; the force is held at 0 and said so.
    let text = std::fs::read_to_string(spec("quarter_car.toml")).unwrap()
        + "\n[[disturbances]]\nname = \"payload\"\nunit = \"N\"\n[[actuators]]\nforce = \
           \"payload\"\nalong = \"z_s\"\n";
    let dir = scratch("payload");
    let path = dir.join("payload.toml");
    std::fs::write(&path, text).unwrap();
    let json = dir.join("m.json");
    let (code, stdout, stderr) = ridegen(&[
        "simulate",
        path.to_str().unwrap(),
        "--duration",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("held at 0: payload"), "{stdout}");
    let metrics: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(
        metrics["inputs"][1],
        json!({ "name": "payload", "source": "held at 0" })
    );
    assert_eq!(metrics["inputs"][0]["source"], "road");
    let _ = std::fs::remove_dir_all(&dir);
}
