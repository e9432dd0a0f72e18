//! `ridegen build` end to end on the paper's car: every artefact is written, the report renders
//! in headless Chromium, and the realizable state feedback meets the acceptance figures on the
//! default speed breaker (≥ 50 % lower RMS seat heave acceleration than the passive car, peak
//! actuator force below 3 kN, peak suspension travel at most 15 % above the passive car's).

use crate::support::browser;
use crate::support::harness;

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
    // Every file, the JSON records included (they carry no wall-clock times).
    for (name, bytes) in &before {
        assert!(after[name] == *bytes, "{name} differs between two builds");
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

/// The quarter car's `[synthesis.robust]` through `build`: the design's line, its section of
/// the report, and the metrics table's worst case over the box — each vertex's norm checked
/// by `hinf_norm` on a closed loop built here from the re-derived spec, each metric by a
/// simulation here of the vertex (the failed actuator's column scaled by hand).
#[test]
fn build_reports_the_robust_design_and_its_worst_case_over_the_box() {
    use nalgebra::DMatrix;
    use ridegen::control::{Controller, hinf_norm};
    let spec_path = "specs/quarter_car.toml";
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(["build", spec_path, "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("robust state feedback: γ = ") && stderr.contains("at all 4 vertices"),
        "{stderr}"
    );
    let read = |name: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(name)).unwrap()).unwrap()
    };
    let robust = read("synth_robust.json");
    let metrics = read("metrics.json");
    let k_rows: Vec<Vec<f64>> = serde_json::from_value(robust["K"].clone()).unwrap();
    let k = DMatrix::from_fn(k_rows.len(), k_rows[0].len(), |i, j| k_rows[i][j]);
    let gamma = robust["gamma"].as_f64().unwrap();
    let vertices = robust["vertices"].as_array().unwrap();
    // The spec's box and fault: m_s 250 … 400 kg, f at half force.
    let text = std::fs::read_to_string(spec_path).unwrap();
    let mut expected_worst: Vec<(f64, String, f64)> = Vec::new();
    let mut index = 0;
    for m_s in [250.0, 400.0] {
        for effectiveness in [1.0, 0.5] {
            let vertex = &vertices[index];
            index += 1;
            let loaded = ridegen::spec::from_str(
                std::path::Path::new(spec_path),
                &harness::with_parameter(&text, "m_s", m_s),
            )
            .unwrap();
            let mut d = ridegen::mechanics::Derivation::from_spec(&loaded).unwrap();
            // The robust plant with the actuator `f` (control 0) at this effectiveness.
            let plant = harness::robust_plant(&d, &[0], effectiveness);
            let norm = hinf_norm(&plant.closed_loop(&k).unwrap()).unwrap().value;
            let reported = vertex["verified_hinf"].as_f64().unwrap();
            // Two runs of the same bisection on the same matrices, to its tolerance (1e-6).
            assert!(
                (norm - reported).abs() <= 1e-6 * norm && norm <= gamma,
                "{}: {norm} against {reported}, γ {gamma}",
                vertex["name"]
            );
            // In time: the vertex's model, the actuator at `effectiveness`, on the scenario.
            let ss = &mut d.state_space;
            ss.b.column_mut(0).scale_mut(effectiveness);
            ss.performance.d_u.column_mut(0).scale_mut(effectiveness);
            ss.measured.d_u.column_mut(0).scale_mut(effectiveness);
            let settings = ridegen::sim::ScenarioSettings::from_spec(&loaded, &d.model).unwrap();
            let controller = Controller::StateFeedback { k: k.clone() };
            let simulation = ridegen::sim::run_with(
                &d,
                &settings,
                &[("robust".to_string(), controller)],
                ridegen::sim::Integrator::Linear,
            )
            .unwrap();
            let loops = ridegen::sim::metrics::evaluate(&d, &simulation).unwrap();
            let name = vertex["name"].as_str().unwrap().to_string();
            for (i, (passive, robust)) in loops[0].metrics.iter().zip(&loops[1].metrics).enumerate()
            {
                match expected_worst.get_mut(i) {
                    Some(w) if robust.value > w.0 => {
                        *w = (robust.value, name.clone(), passive.value)
                    }
                    Some(_) => {}
                    None => expected_worst.push((robust.value, name.clone(), passive.value)),
                }
            }
        }
    }
    let worst = metrics["robust_worst_case"].as_array().unwrap();
    assert_eq!(worst.len(), expected_worst.len());
    let columns = metrics["loops"].as_array().unwrap();
    let column = |name: &str| columns.iter().position(|c| c == name).unwrap();
    let (worst_column, passive_column) = (
        column("robust state feedback, worst case"),
        column("passive where robust state feedback is worst"),
    );
    // The same simulation of the same matrices: equal to rounding.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
    for (w, (value, vertex, passive)) in worst.iter().zip(&expected_worst) {
        let metric = w["metric"].as_str().unwrap();
        assert!(
            close(w["robust"].as_f64().unwrap(), *value),
            "{metric}: {w}"
        );
        assert!(
            close(w["passive"].as_f64().unwrap(), *passive),
            "{metric}: {w}"
        );
        assert_eq!(w["vertex"].as_str().unwrap(), vertex, "{metric}");
        let row = row(metrics["table"].as_array().unwrap(), metric);
        assert!(close(row["values"][worst_column].as_f64().unwrap(), *value));
        assert!(close(
            row["values"][passive_column].as_f64().unwrap(),
            *passive
        ));
    }
    // The nominal output feedback over the box is reported, as an analysis.
    let analysis = &robust["output_feedback_analysis"];
    assert_eq!(
        analysis["points"].as_array().unwrap().len(),
        6,
        "{analysis}"
    );
    assert_eq!(analysis["stable_everywhere"], true);
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert!(html.contains("<h2 id=\"robust\">Robust design</h2>"));
    assert!(html.contains("Output feedback over the box (analysis, not a guarantee)"));
    for v in vertices {
        assert!(html.contains(v["name"].as_str().unwrap()));
    }
    // The exported code carries it.
    let c = std::fs::read_to_string(dir.path().join("code/c/quarter_car.c")).unwrap();
    assert!(c.contains("void quarter_car_rsf_control(const double *x, double *u)"));
}
