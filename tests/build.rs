//! `ridegen build` end to end on the paper's car: every artefact is written, the report renders
//! in headless Chromium, and the realizable state feedback meets the acceptance figures on the
//! default speed breaker (≥ 50 % lower RMS seat heave acceleration than the passive car, peak
//! actuator force below 3 kN, peak suspension travel at most 15 % above the passive car's).

mod browser;

use ridegen::report::FIGURE_NAMES;
use serde_json::Value;
use std::process::Command;

fn row<'a>(table: &'a [Value], metric: &str) -> &'a Value {
    table
        .iter()
        .find(|r| r["metric"] == metric)
        .unwrap_or_else(|| panic!("no metric `{metric}`"))
}

#[test]
fn build_runs_the_whole_pipeline_and_meets_the_acceptance_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(["build", "specs/full_car_8dof_seat.toml", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for n in 1..=6 {
        assert!(
            stderr.contains(&format!("[{n}/6]")),
            "progress step {n} missing: {stderr}"
        );
    }
    for file in [
        "model.json",
        "model.md",
        "model.tex",
        "audit.json",
        "synth_realizable.json",
        "metrics.json",
        "report.html",
        "code/c/full_car_8dof_seat.c",
        "code/c/full_car_8dof_seat.h",
        "code/rust/full_car_8dof_seat.rs",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
    }
    let c_source = std::fs::read_to_string(dir.path().join("code/c/full_car_8dof_seat.c")).unwrap();
    assert!(
        c_source.contains("full_car_8dof_seat_sf_control"),
        "the controller is not in the generated C"
    );

    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    let loops: Vec<&str> = metrics["loops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let sf = loops
        .iter()
        .position(|l| *l == "state feedback (realizable)")
        .expect("realizable state feedback simulated");
    let table = metrics["table"].as_array().unwrap();
    let value =
        |metric: &str, column: usize| row(table, metric)["values"][column].as_f64().unwrap();
    let rms_passive = value("RMS seat heave acceleration", 0);
    let rms_controlled = value("RMS seat heave acceleration", sf);
    assert!(
        rms_controlled <= 0.5 * rms_passive,
        "RMS seat acceleration {rms_controlled} vs passive {rms_passive}"
    );
    for corner in ["RL", "RR", "FL", "FR"] {
        let metric = format!("peak travel, suspension {corner}");
        let (passive, controlled) = (value(&metric, 0), value(&metric, sf));
        assert!(
            controlled <= 1.15 * passive,
            "{metric}: {controlled} vs passive {passive}"
        );
    }
    for actuator in ["f_RL", "f_RR", "f_FL", "f_FR", "f_seat"] {
        let force = value(&format!("peak actuator force, {actuator}"), sf);
        assert!(force < 3000.0, "{actuator}: {force} N");
    }

    let page = dir.path().join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("state feedback (realizable)") && html.contains("state feedback (paper)")
    );
    browser::assert_renders(&page, dir.path(), &FIGURE_NAMES);

    // The stages run side by side (the paper's synthesis beside the others, the figures
    // drawn each on a thread): a second build into the folder writes the same bytes and
    // reports the same designs.
    let before = files_under(dir.path());
    let again = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(["build", "specs/full_car_8dof_seat.toml", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let designs = |stderr: &[u8]| {
        String::from_utf8_lossy(stderr)
            .lines()
            .filter(|l| l.contains("γ =") || l.contains("no design"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(designs(&again.stderr), designs(&out.stderr));
    assert_eq!(designs(&out.stderr).len(), 4, "{stderr}");
    let after = files_under(dir.path());
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &before {
        if name.ends_with(".json") {
            // The synthesis records say how long each solve took (wall clock): all else equal.
            let parsed = |b: &[u8]| without_solve_times(serde_json::from_slice(b).unwrap());
            assert_eq!(parsed(&after[name]), parsed(bytes), "{name}");
        } else {
            assert!(after[name] == *bytes, "{name} differs between two builds");
        }
    }
}

/// `value` without its `solve_time` entries.
fn without_solve_times(value: Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.into_iter()
                .filter(|(k, _)| k != "solve_time")
                .map(|(k, v)| (k, without_solve_times(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.into_iter().map(without_solve_times).collect()),
        other => other,
    }
}

/// Every file under `dir` (relative path → bytes).
fn files_under(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        for entry in std::fs::read_dir(&folder).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                pending.push(path);
            } else {
                let name = path
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                files.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}

/// Every spec in `specs/` (not only the paper's car) runs the whole `build`: each step ends,
/// both realizable designs exist and verify, and the report is written. A spec that needs no
/// build (the reference file of the paper's equations has no `[model]`) is skipped by name.
#[test]
fn every_spec_in_specs_builds() {
    let mut specs: Vec<_> = std::fs::read_dir("specs")
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            let text = std::fs::read_to_string(p).unwrap();
            text.lines().any(|l| l.trim() == "[model]")
        })
        .collect();
    specs.sort();
    assert!(specs.len() >= 3, "{specs:?}");
    for spec in specs {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
            .arg("build")
            .arg(&spec)
            .arg("--out")
            .arg(dir.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{}: {stderr}", spec.display());
        // The realizable designs must exist; the paper's formulation is singular, and
        // whether its Theorem 2 verifies may depend on the CPU's rounding, so it is not asked.
        assert!(
            !stderr.contains("realizable: no design"),
            "{}: {stderr}",
            spec.display()
        );
        let synth: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("synth_realizable.json")).unwrap(),
        )
        .unwrap();
        for design in ["state_feedback", "output_feedback"] {
            let d = &synth[design];
            let (gamma, norm) = (d["gamma"].as_f64(), d["verified_hinf"].as_f64());
            assert!(
                matches!((gamma, norm), (Some(g), Some(n)) if n <= g),
                "{}: {design}: {d}",
                spec.display()
            );
        }
        assert!(dir.path().join("report.html").is_file());
    }
}
