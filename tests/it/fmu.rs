//! The FMUs of `ridegen fmu`, checked with a real importer: FMPy (PyPI `fmpy`) validates
//! every one (`fmpy.validation.validate_fmu`: the XML schema, names, model structure, start
//! values, units) and simulates the quarter car and the 8-DOF car, plant and closed loops,
//! on the speed breaker of `ridegen simulate`; the trajectories must match the library's.
//!
//! Tolerances:
//! * Co-Simulation integrates by RK4 with the road held over each step, which is
//!   `sim::response::simulate(…, Method::Rk4)` at the same step (1 ms): the same arithmetic
//!   up to the order of sums and the route to the matrix entries (the generated C evaluates
//!   the symbolic entries, the library its numeric model), rounding of order 1e-15 relative
//!   per step. 1e-6 of each signal's peak leaves orders of magnitude for its growth over
//!   3000 steps of a stable loop.
//! * Model Exchange is integrated by FMPy's CVode (variable order and step) on a staircase
//!   road (each sample held, the steps input events), which is exactly the problem the
//!   library's exact discretization (`Method::Exact`, the default of `ridegen simulate`)
//!   solves; CVode runs at rtol = atol = 1e-10 (nominals 1), and its global error, a small
//!   multiple of the local tolerance per restart over 3000 restarts, is bounded by 1e-6 of
//!   each signal's peak (signals are 1e-2…1e2 in SI units).
//! * The sampled controllers (Co-Simulation only: the output feedback, and the robust state
//!   feedback where it runs filters) are compared with a reference written here from the
//!   library's plant and the discretized controller of the plan: the same sample-and-hold, the
//!   plant stepped by the library's RK4 (`sim::Rk4`), 1e-6 as above.
//!
//! The robust state feedback of `[synthesis.robust]` is checked like the others: the quarter
//! car's committed design (u = K x), and a W_k-weighted design whose exported controller runs
//! its eight filter states (continuous, and sampled); the 8-DOF car declares none, and gets no
//! robust FMU.
//!
//! FMPy is `$RIDEGEN_FMPY` (a Python with fmpy), else `target/fmpy-venv/bin/python` (what
//! `.ci/run` creates). Under CI (`CI` or `RIDEGEN_FMPY` set) a missing FMPy fails the tests;
//! elsewhere they say that they were not run and pass.

use crate::support::spec_fixtures;

use nalgebra::{DMatrix, DVector};
use ridegen::codegen::{
    ControllerSource, Controllers, Plan, embedded_controllers, generate_from_spec,
};
use ridegen::control::{Controller, DiscreteController};
use ridegen::fmu::{Fmu, Kind, Loop, SpecFmuOptions, build_from_spec};
use ridegen::mechanics::Derivation;
use ridegen::sim::input_mapping;
use ridegen::sim::{ClosedLoop, Rk4, ScenarioSettings, TimeGrid};
use ridegen::sim::{Method, closed_loop_response, disturbance_input};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python with FMPy, or None (and a message) where the tests may skip.
fn fmpy() -> Option<PathBuf> {
    let required = std::env::var_os("CI").is_some() || std::env::var_os("RIDEGEN_FMPY").is_some();
    let candidate = match std::env::var_os("RIDEGEN_FMPY") {
        Some(path) => PathBuf::from(path),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmpy-venv/bin/python"),
    };
    let works = Command::new(&candidate)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    match (works, required) {
        (true, _) => Some(candidate),
        (false, true) => panic!(
            "FMPy is required here (CI or RIDEGEN_FMPY is set) but `{} -c 'import fmpy'` \
             fails; `.ci/run` installs it into target/fmpy-venv",
            candidate.display()
        ),
        (false, false) => {
            eprintln!(
                "NOT RUN: FMPy not found ({}; set RIDEGEN_FMPY to a Python with fmpy, or run \
                 .ci/run): the FMU tests with FMPy did not run",
                candidate.display()
            );
            None
        }
    }
}

/// Runs the jobs (see tests/fmu/fmpy_jobs.py) in one Python process.
fn run_jobs(python: &Path, jobs: &[Value]) -> Vec<Value> {
    let dir = tempfile::tempdir().unwrap();
    let (input, output) = (
        dir.path().join("jobs.json"),
        dir.path().join("results.json"),
    );
    std::fs::write(&input, serde_json::to_vec(jobs).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu/fmpy_jobs.py");
    let run = Command::new(python)
        .arg(&script)
        .arg(&input)
        .arg(&output)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "FMPy failed:\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&std::fs::read(&output).unwrap()).unwrap()
}

fn args(spec: &str, out: &Path) -> SpecFmuOptions {
    SpecFmuOptions {
        spec: PathBuf::from(spec),
        out: out.to_path_buf(),
        designs: Some(PathBuf::from(COMMITTED)),
        no_controllers: false,
        sample_time: None,
        step: 1e-3,
        operating_point: None,
    }
}

/// Where the committed designs are.
const COMMITTED: &str = "generated";

/// The FMUs of a spec (controllers from the designs record under `designs`), written to `dir`.
fn build(spec: &str, designs: &Path, dir: &Path) -> Vec<Fmu> {
    let mut arguments = args(spec, dir);
    arguments.designs = Some(designs.to_path_buf());
    let (fmus, failures) = build_from_spec(&arguments).unwrap();
    assert!(failures.is_empty(), "{failures:?}");
    for fmu in &fmus {
        std::fs::write(dir.join(fmu.file_name()), &fmu.bytes).unwrap();
    }
    fmus
}

/// A column of the results.
fn column(result: &Value, name: &str) -> Vec<f64> {
    result[name]
        .as_array()
        .unwrap_or_else(|| panic!("no column `{name}` in FMPy's result"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// `actual` is within `relative` of the peak of `expected`, sample by sample.
fn assert_close(what: &str, actual: &[f64], expected: &[f64], relative: f64) {
    assert_eq!(actual.len(), expected.len(), "{what}: number of samples");
    let peak = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (k, error) = actual
        .iter()
        .zip(expected)
        .map(|(a, e)| (a - e).abs())
        .enumerate()
        .fold(
            (0, 0.0f64),
            |best, (k, e)| if e > best.1 { (k, e) } else { best },
        );
    // A signal that stays 0 (a rate the model does not use) must stay 0 up to rounding.
    let bound = if peak > 0.0 { relative * peak } else { 1e-12 };
    assert!(
        error <= bound,
        "{what}: |FMU - library| = {error:.3e} at sample {k} (FMU {}, library {}), more than \
         {relative:e} of the peak {peak:.3e}",
        actual[k],
        expected[k]
    );
}

/// The signals of a loop, sample by sample: states, controls, measured and performance
/// outputs (samples × each).
struct Trajectory {
    x: DMatrix<f64>,
    u: DMatrix<f64>,
    /// L_u of u = K_u ξ + L_u w (the controls' feedthrough from the road).
    l_u: DMatrix<f64>,
}

/// The outputs z, y of the plant at (x, u, w), samples in rows.
fn outputs(
    d: &Derivation,
    x: &DMatrix<f64>,
    u: &DMatrix<f64>,
    w: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let ss = &d.state_space;
    let of = |m: &ridegen::mechanics::OutputMatrices| {
        x * m.c.transpose() + u * m.d_u.transpose() + w * m.d_w.transpose()
    };
    (of(&ss.performance), of(&ss.measured))
}

/// `m` one sample later: row k is row k − 1 (row 0 stays).
fn delayed(m: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |k, j| m[(k.saturating_sub(1), j)])
}

/// What a sampled controller reads: the measured outputs y = Cy x + Dyu u + Dyw d (the
/// output feedback), or the plant's states x (the robust state feedback).
enum Reads {
    Measured,
    States,
}

/// A sampled controller: at t_k, u_k = Cd w_k + Dd v_k with v_k what it reads, then
/// w_{k+1} = Ad w_k + Bd v_k; the plant integrates by RK4 from t_k to t_{k+1} with u_k and
/// d_k held. Returns x_k and u_k.
fn sampled_loop(
    d: &Derivation,
    of: &DiscreteController,
    reads: Reads,
    road: &DMatrix<f64>,
    h: f64,
) -> Trajectory {
    let ss = &d.state_space;
    let (samples, nx, nu) = (road.nrows(), ss.a.nrows(), ss.b.ncols());
    // v = C x + D_u u + D_w d: the measurement, or the states (C = I, no feedthrough).
    let (c, d_u, d_w) = match reads {
        Reads::Measured => (
            ss.measured.c.clone(),
            ss.measured.d_u.clone(),
            ss.measured.d_w.clone(),
        ),
        Reads::States => (
            DMatrix::identity(nx, nx),
            DMatrix::zeros(nx, nu),
            DMatrix::zeros(nx, road.ncols()),
        ),
    };
    // u = Cd w + Dd (C x + D_u u + D_w d): (I − Dd D_u) u = Cd w + Dd (C x + D_w d).
    let inverse = (DMatrix::identity(nu, nu) - &of.dd * &d_u)
        .try_inverse()
        .unwrap();
    let mut x = DVector::zeros(nx);
    let mut rk4 = Rk4::new(nx);
    let mut state = DVector::zeros(of.ad.nrows());
    let mut trajectory = Trajectory {
        x: DMatrix::zeros(samples, nx),
        u: DMatrix::zeros(samples, nu),
        l_u: DMatrix::zeros(nu, road.ncols()),
    };
    for k in 0..samples {
        let w = road.row(k).transpose();
        let open = &c * &x + &d_w * &w;
        let u = &inverse * (&of.cd * &state + &of.dd * &open);
        let y = open + &d_u * &u;
        trajectory.x.row_mut(k).copy_from(&x.transpose());
        trajectory.u.row_mut(k).copy_from(&u.transpose());
        state = &of.ad * &state + &of.bd * &y;
        // The plant under the held controls, stepped by the library's RK4.
        let stepped = rk4.step(&mut x, h, |x, out| {
            out.gemv(1.0, &ss.a, x, 0.0);
            out.gemv(1.0, &ss.b, &u, 1.0);
            out.gemv(1.0, &ss.e, &w, 1.0);
            Ok::<_, std::convert::Infallible>(())
        });
        let Ok(()) = stepped;
    }
    trajectory
}

/// Names of the FMU's variables of `kind` from `offset` on, `count` of them.
fn names(fmu: &Fmu, offset: usize, count: usize) -> Vec<String> {
    fmu.table.variables[offset..offset + count]
        .iter()
        .map(|v| v.name.clone())
        .collect()
}

/// Model Exchange against the exact discretization: CVode's global error is at most the sum
/// of its errors over the 3000 restarts at the road's steps, each within its tolerance
/// (1e-10): 3e-7, which is 1e-5 of the smallest peaks checked (2e-2 m).
const ME_TOLERANCE: f64 = 1e-5;

/// FMPy validates and simulates every FMU of `spec` (controllers from the record under
/// `designs`); the trajectories match the library's. There is a robust FMU exactly where the
/// record has a robust state feedback, and a sampled one where that runs filters.
fn check_spec(spec: &str, designs: &Path) {
    let Some(python) = fmpy() else { return };
    let dir = tempfile::tempdir().unwrap();
    let fmus = build(spec, designs, dir.path());
    let derivation = derive(Path::new(spec));
    let controllers = embedded_controllers(
        &derivation,
        Path::new(spec),
        designs,
        ControllerSource::Record,
    )
    .unwrap();
    let (sf, of) = (
        controllers.state_feedback.unwrap(),
        controllers.output_feedback.unwrap(),
    );
    let robust = controllers.robust;
    let plan = Plan::new(
        &derivation,
        &Controllers {
            state_feedback: Some(&sf),
            output_feedback: Some(&of),
            robust: robust.as_ref(),
        },
        Some(1e-3),
    )
    .unwrap();
    let mut loops = vec![
        Loop::Plant,
        Loop::StateFeedback,
        Loop::OutputFeedback,
        Loop::OutputFeedbackDiscrete,
    ];
    match &robust {
        None => {}
        Some(Controller::StateFeedback { .. }) => loops.push(Loop::RobustStateFeedback),
        Some(_) => loops.extend([Loop::RobustStateFeedback, Loop::RobustStateFeedbackDiscrete]),
    }
    let kinds: Vec<Loop> = fmus.iter().map(|f| f.kind).collect();
    assert_eq!(kinds, loops, "{spec}: the FMUs");
    let loaded = ridegen::spec::load(Path::new(spec)).unwrap();
    let settings = ScenarioSettings::from_spec(&loaded, &derivation.model).unwrap();
    let simulation = ridegen::sim::run(
        &derivation,
        &settings,
        &[("sf".into(), sf.clone()), ("of".into(), of.clone())],
    )
    .unwrap();
    let grid: TimeGrid = simulation.grid;
    assert_eq!(grid.step, 1e-3, "the FMUs' step is the scenario's");
    let road = simulation.loops[0].response.w.clone();
    // The generated code's w has the disturbances' rates even where the library's model,
    // their coefficients being 0 at the defaults, leaves them out (a parameter may make
    // them count): the FMUs are driven with them, the library without.
    let excitation = settings.excitation(&derivation.model).unwrap();
    let mapping = input_mapping(&derivation.model, &settings, plan.includes_rates).unwrap();
    let fmu_road = disturbance_input(&excitation, &mapping, &grid);
    assert_eq!(fmu_road.ncols(), plan.disturbances.len());
    let time = grid.times();

    let controller_of = |kind: Loop| -> Option<&Controller> {
        match kind {
            Loop::Plant | Loop::OutputFeedbackDiscrete | Loop::RobustStateFeedbackDiscrete => None,
            Loop::StateFeedback => Some(&sf),
            Loop::OutputFeedback => Some(&of),
            Loop::RobustStateFeedback => robust.as_ref(),
        }
    };
    let nx = derivation.state_space.a.nrows();
    let nu = derivation.state_space.b.ncols();
    let mut jobs = Vec::new();
    let mut expected = Vec::new();
    for fmu in &fmus {
        let path = dir.path().join(fmu.file_name());
        jobs.push(json!({"kind": "validate", "fmu": path}));
        expected.push(None);
        let t = &fmu.table;
        let inputs: Vec<String> = t
            .variables
            .iter()
            .filter(|v| v.kind == Kind::Input)
            .map(|v| v.name.clone())
            .collect();
        // The plant's inputs are its controls (held at 0: the passive car) and the road.
        let nd = fmu_road.ncols();
        let values: Vec<Vec<f64>> = (0..fmu_road.nrows())
            .map(|k| {
                let mut row = vec![0.0; inputs.len() - nd];
                row.extend(fmu_road.row(k).iter());
                row
            })
            .collect();
        let states = names(fmu, t.offsets.states, nx);
        let controls = names(fmu, t.offsets.controls, nu);
        let performance = names(fmu, t.offsets.performance, plan.performance.len());
        let measured = names(fmu, t.offsets.measured, plan.measured.len());
        let mut outputs_wanted: Vec<String> = states.clone();
        outputs_wanted.extend(performance.iter().cloned());
        outputs_wanted.extend(measured.iter().cloned());
        if fmu.kind != Loop::Plant {
            outputs_wanted.extend(controls.iter().cloned());
        }
        let types: &[(&str, Method)] = if fmu.kind.model_exchange() {
            &[
                ("CoSimulation", Method::Rk4),
                ("ModelExchange", Method::Exact),
            ]
        } else {
            &[("CoSimulation", Method::Rk4)]
        };
        for (fmi_type, method) in types {
            let model_exchange = *fmi_type == "ModelExchange";
            jobs.push(json!({
                "kind": "simulate", "fmu": path, "fmi_type": fmi_type,
                "inputs": inputs, "time": time, "values": values, "hold": model_exchange,
                "outputs": outputs_wanted, "step": grid.step, "stop_time": grid.duration,
                "rtol": if model_exchange { Some(1e-10) } else { None },
            }));
            let trajectory = match fmu.kind {
                Loop::OutputFeedbackDiscrete => {
                    let of = &plan.output_feedback.as_ref().unwrap().discretized;
                    sampled_loop(&derivation, of, Reads::Measured, &road, grid.step)
                }
                Loop::RobustStateFeedbackDiscrete => {
                    let robust = plan.robust.as_ref().unwrap();
                    let (_, sample_time, discretized) = robust.discrete.as_ref().unwrap();
                    assert_eq!(*sample_time, grid.step, "sampled at the FMU's step");
                    sampled_loop(&derivation, discretized, Reads::States, &road, grid.step)
                }
                kind => {
                    let lti =
                        ClosedLoop::new(&derivation.state_space, controller_of(kind)).unwrap();
                    let response = closed_loop_response(&lti, &road, &grid, *method).unwrap();
                    Trajectory {
                        x: response.x,
                        u: response.u,
                        l_u: lti.l_u.clone(),
                    }
                }
            };
            expected.push(Some((
                fmu.kind,
                *fmi_type,
                trajectory,
                states.clone(),
                controls.clone(),
                performance.clone(),
                measured.clone(),
            )));
        }
    }
    let results = run_jobs(&python, &jobs);
    for (result, expected) in results.iter().zip(&expected) {
        let Some((kind, fmi_type, trajectory, states, controls, performance, measured)) = expected
        else {
            assert_eq!(result["problems"], json!([]), "validate_fmu: {result}");
            continue;
        };
        let label = |name: &str| format!("{spec} {} {fmi_type} {name}", kind.suffix());
        let times = column(result, "time");
        assert_close(&label("time"), &times, &time, 1e-12);
        // In Co-Simulation, FMPy records the outputs at t_k after the step to t_k and before
        // it sets the input of t_k: they are of x_k and w_{k-1}, the controls too, through
        // L_u. In Model Exchange it records them after the input event at t_k: of w_k.
        let w_before = if *fmi_type == "ModelExchange" {
            road.clone()
        } else {
            delayed(&road)
        };
        let u = &trajectory.u + (&w_before - &road) * trajectory.l_u.transpose();
        // The sampled controller's controls at t_k are those it held over the step that ended
        // there (sampled at t_{k-1}); z and y mix them with x_k and w_{k-1}.
        let u = if kind.sampled() {
            delayed(&trajectory.u)
        } else {
            u
        };
        let (z, y) = outputs(&derivation, &trajectory.x, &u, &w_before);
        let column_of =
            |m: &DMatrix<f64>, j: usize| -> Vec<f64> { m.column(j).iter().copied().collect() };
        let tolerance = if *fmi_type == "ModelExchange" {
            ME_TOLERANCE
        } else {
            1e-6
        };
        let controls: &[String] = if *kind == Loop::Plant { &[] } else { controls };
        for (names, values) in [
            (states.as_slice(), &trajectory.x),
            (controls, &u),
            (performance.as_slice(), &z),
            (measured.as_slice(), &y),
        ] {
            for (j, name) in names.iter().enumerate() {
                assert_close(
                    &label(name),
                    &column(result, name),
                    &column_of(values, j),
                    tolerance,
                );
            }
        }
    }
}

/// With its committed robust state feedback, a static u = K x.
#[test]
fn quarter_car_fmus_match_the_library() {
    check_spec("specs/quarter_car.toml", Path::new(COMMITTED));
}

/// The committed designs; no `[synthesis.robust]`, so no robust FMU.
#[test]
fn full_car_fmus_match_the_library() {
    check_spec("specs/full_car_8dof_seat.toml", Path::new(COMMITTED));
}

/// `spec` with `keys` added to the quarter car's `[synthesis.robust]`, named `name`, written
/// to `dir`.
fn robust_quarter_car(dir: &Path, name: &str, keys: &str) -> PathBuf {
    let text = std::fs::read_to_string("specs/quarter_car.toml")
        .unwrap()
        .replacen(
            "energy_from = \"bump\"",
            &format!("energy_from = \"bump\"\n{keys}"),
            1,
        )
        .replace("name = \"quarter_car\"", &format!("name = \"{name}\""));
    let spec = dir.join(format!("{name}.toml"));
    std::fs::write(&spec, text).unwrap();
    spec
}

/// A robust design whose gain feeds back the W_k filter of the body acceleration: the robust
/// FMUs run the exported dynamic state feedback (its eight states are `controller.x1…x8`),
/// continuous (ME and CS) and sampled (CS), each against the library's loop.
#[test]
fn a_robust_controller_with_filter_states_matches_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let spec = robust_quarter_car(dir.path(), "quarter_car_wk", "wk = [\"body_acc\"]");
    // The designs record as `generate` writes it: one synthesis for the FMUs and the reference.
    let generation = generate_from_spec(
        &spec,
        dir.path(),
        None,
        ControllerSource::Resynthesize,
        None,
    )
    .unwrap();
    assert!(generation.failures.is_empty(), "{:?}", generation.failures);
    let record = generation
        .files
        .iter()
        .find(|f| f.path.starts_with("designs"))
        .unwrap();
    std::fs::create_dir_all(dir.path().join("designs")).unwrap();
    std::fs::write(dir.path().join(&record.path), &record.contents).unwrap();
    let fmus_dir = tempfile::tempdir().unwrap();
    let built = build(spec.to_str().unwrap(), dir.path(), fmus_dir.path());
    let robust = built
        .iter()
        .find(|f| f.kind == Loop::RobustStateFeedback)
        .unwrap();
    let controller_states: Vec<&str> = robust.table.variables
        [robust.table.offsets.states + 4..robust.table.offsets.derivatives]
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(
        controller_states,
        (1..=8)
            .map(|i| format!("controller.x{i}"))
            .collect::<Vec<_>>()
    );
    // The same bytes again, the controller's states and its Tustin step included.
    let again = build(spec.to_str().unwrap(), dir.path(), fmus_dir.path());
    for (a, b) in built.iter().zip(&again) {
        assert!(
            a.bytes == b.bytes,
            "{} differs between two runs",
            a.file_name()
        );
    }
    check_spec(spec.to_str().unwrap(), dir.path());
}

/// A robust design that cannot be exported (on `road = "velocity"`, W_k on the tyre
/// deflection, whose filter the road height drives: the controller could not run it from the
/// model's states): `ridegen fmu` writes the other FMUs, names the robust state feedback and
/// why in its error, and exits with 1.
#[test]
fn a_robust_design_that_cannot_be_exported_leaves_the_other_fmus() {
    let dir = tempfile::tempdir().unwrap();
    let spec = robust_quarter_car(
        dir.path(),
        "quarter_car_velocity",
        "road = \"velocity\"\ncutoff_wavenumber = 0.02\nwk = [\"tyre_defl\"]",
    );
    // Without the limits, which this road's energy makes infeasible: the design succeeds and
    // only its export is refused.
    let text =
        std::fs::read_to_string(&spec)
            .unwrap()
            .replacen("tyre_defl = 0", "tyre_defl = 10", 1);
    let text = &text[..text.find("[[synthesis.robust.limits]]").unwrap()];
    std::fs::write(&spec, text).unwrap();
    let out = dir.path().join("fmus");
    let run = Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .arg("fmu")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("the FMUs are written, without the loops of these controllers")
            && stderr.contains(
                "robust state feedback: the robust design on `road = \"velocity\"` is not \
                 exported: a weight's filter is driven by the road height"
            ),
        "{stderr}"
    );
    for suffix in [
        "plant",
        "state_feedback",
        "output_feedback",
        "output_feedback_discrete",
    ] {
        let path = out.join(format!("quarter_car_velocity_{suffix}.fmu"));
        assert!(path.exists(), "{} is missing: {stderr}", path.display());
    }
    assert!(
        !out.join("quarter_car_velocity_robust_state_feedback.fmu")
            .exists()
    );
}

/// A robust controller that does not fit the model (here a designs record whose gain has one
/// column too few) fails its loop only: the other FMUs are built, and the failure names the
/// robust state feedback and the gain's place in the record.
#[test]
fn a_robust_controller_that_cannot_be_generated_fails_its_loop_only() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("quarter_car.toml");
    std::fs::copy("specs/quarter_car.toml", &spec).unwrap();
    let record = std::fs::read_to_string("generated/designs/quarter_car.toml").unwrap();
    let start = record.find("[robust_state_feedback]").unwrap();
    let gain = start + record[start..].find("K = [[").unwrap() + "K = [[".len();
    let first_comma = gain + record[gain..].find(", ").unwrap() + ", ".len();
    // The record without the gain's first column.
    let edited = format!("{}{}", &record[..gain], &record[first_comma..]);
    std::fs::create_dir_all(dir.path().join("designs")).unwrap();
    std::fs::write(dir.path().join("designs/quarter_car.toml"), &edited).unwrap();
    let mut arguments = args(spec.to_str().unwrap(), &dir.path().join("fmus"));
    arguments.designs = Some(dir.path().to_path_buf());
    let (built, failures) = build_from_spec(&arguments).unwrap();
    let kinds: Vec<Loop> = built.iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [
            Loop::Plant,
            Loop::StateFeedback,
            Loop::OutputFeedback,
            Loop::OutputFeedbackDiscrete
        ]
    );
    assert_eq!(
        failures,
        [format!(
            "robust state feedback: {}:{}: not a ridegen designs record: [robust_state_feedback] \
             K is 1×3; expected 1×4 for this model (4 states, 1 control, 2 measured outputs)",
            dir.path().join("designs/quarter_car.toml").display(),
            spec_fixtures::line_column_at(&edited, gain - "[[".len())
        )]
    );
}

/// A state-feedback gain in the record that does not fit the model is the command's error
/// (exit code 2), located at the gain in the record as `generate` locates it.
#[test]
fn a_record_gain_that_does_not_fit_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("quarter_car.toml");
    std::fs::copy("specs/quarter_car.toml", &spec).unwrap();
    let record = std::fs::read_to_string("generated/designs/quarter_car.toml").unwrap();
    let start = record.find("[state_feedback]").unwrap();
    let value = start + record[start..].find("K = ").unwrap() + "K = ".len();
    let end = value + record[value..].find('\n').unwrap();
    let edited = format!("{}[[1.0, 2.0, 3.0]]{}", &record[..value], &record[end..]);
    std::fs::create_dir_all(dir.path().join("designs")).unwrap();
    std::fs::write(dir.path().join("designs/quarter_car.toml"), &edited).unwrap();
    let mut arguments = args(spec.to_str().unwrap(), &dir.path().join("fmus"));
    arguments.designs = Some(dir.path().to_path_buf());
    let error = build_from_spec(&arguments).unwrap_err();
    // An error of the input (`ridegen fmu` exits with code 2 on it), said as `generate` says it.
    assert!(
        matches!(&error, ridegen::fmu::FmuError::Codegen(e) if e.is_input_error()),
        "{error:?}"
    );
    assert_eq!(
        error.to_string(),
        format!(
            "{}:{}: not a ridegen designs record: [state_feedback] K is 1×3; expected 1×4 for \
             this model (4 states, 1 control, 2 measured outputs)",
            dir.path().join("designs/quarter_car.toml").display(),
            spec_fixtures::line_column_at(&edited, value)
        )
    );
}

/// Text that would break the XML (markup, entities, a CDATA end, a comment), the C (comment
/// ends, trigraphs, line breaks) or the HTML, in every free-text field.
const HOSTILE: &[&str] = &[
    "]]></ModelVariables><x a=\"1\" b='2'>&amp;&lt;",
    "*/ int pwned; /* ??/ \\",
    "line one\nline two\r\n\t<!-- -- -->",
    "Ünïcödé µ Ω ≤ 𝜃 — \"quoted\" & 'single'",
];

/// Hostile descriptions and units stay text: the wrapper compiles without a warning (the
/// build refuses any), FMPy's schema validation passes, and every description and unit reads
/// back as the spec wrote it (on one line, as every target shows free text).
#[test]
fn hostile_text_reads_back_as_text() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("hostile <&>.toml");
    std::fs::write(&spec, spec_fixtures::quarter_car_with_texts(HOSTILE)).unwrap();
    let mut arguments = args(spec.to_str().unwrap(), dir.path());
    arguments.designs = None;
    arguments.no_controllers = true;
    let (fmus, _) = build_from_spec(&arguments).unwrap();
    assert_eq!(fmus.len(), 1);
    let Some(python) = fmpy() else { return };
    let path = dir.path().join(fmus[0].file_name());
    std::fs::write(&path, &fmus[0].bytes).unwrap();
    let results = run_jobs(
        &python,
        &[
            json!({"kind": "validate", "fmu": path}),
            json!({"kind": "describe", "fmu": path}),
        ],
    );
    assert_eq!(results[0]["problems"], json!([]), "{}", results[0]);
    let read = &results[1]["variables"];
    for (i, v) in fmus[0].table.variables.iter().enumerate() {
        let got = &read[i];
        assert_eq!(got["name"], json!(v.name));
        let description = ridegen::escape::printable_line(&v.description);
        let description = (!description.is_empty()).then_some(description);
        assert_eq!(got["description"], json!(description), "{}", v.name);
        let unit = ridegen::escape::printable_line(v.unit.trim());
        let unit = (!unit.is_empty()).then_some(unit);
        assert_eq!(got["unit"], json!(unit), "{}", v.name);
    }
    let model = ridegen::escape::printable_line(HOSTILE[0]);
    assert_eq!(results[1]["description"], json!(model));
}

/// Parameters keep their units and defaults, and are tunable: the plant with a heavier body,
/// set through FMPy, moves as the library's model of a spec with that mass.
#[test]
fn parameters_are_tunable_with_their_units() {
    let Some(python) = fmpy() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut arguments = args("specs/quarter_car.toml", dir.path());
    arguments.no_controllers = true;
    let (fmus, _) = build_from_spec(&arguments).unwrap();
    let fmu = &fmus[0];
    let path = dir.path().join(fmu.file_name());
    std::fs::write(&path, &fmu.bytes).unwrap();
    // The library's model of the spec with m_s = 450 kg.
    let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let mut table: toml::Table = text.parse().unwrap();
    table["parameters"]["m_s"]
        .as_table_mut()
        .unwrap()
        .insert("value".into(), toml::Value::Float(450.0));
    // Only the plant is compared: the spec's synthesis settings (its robust design's range of
    // m_s, which 450 kg leaves) are not this test's.
    table.remove("synthesis");
    let heavier = dir.path().join("heavier.toml");
    std::fs::write(&heavier, toml::to_string(&table).unwrap()).unwrap();
    let derivation = derive(&heavier);
    let loaded = ridegen::spec::load(&heavier).unwrap();
    let settings = ScenarioSettings::from_spec(&loaded, &derivation.model).unwrap();
    let grid = settings.grid().unwrap();
    let road = disturbance_input(
        &settings.excitation(&derivation.model).unwrap(),
        &input_mapping(
            &derivation.model,
            &settings,
            derivation.state_space.includes_rates,
        )
        .unwrap(),
        &grid,
    );
    let lti = ClosedLoop::new(&derivation.state_space, None).unwrap();
    let response = closed_loop_response(&lti, &road, &grid, Method::Rk4).unwrap();
    let plan_road = disturbance_input(
        &settings.excitation(&derivation.model).unwrap(),
        &input_mapping(&derivation.model, &settings, true).unwrap(),
        &grid,
    );
    let inputs: Vec<&str> = vec!["f", "zr", "zr_dot"];
    let values: Vec<Vec<f64>> = (0..plan_road.nrows())
        .map(|k| vec![0.0, plan_road[(k, 0)], plan_road[(k, 1)]])
        .collect();
    let mut job = json!({
        "kind": "simulate", "fmu": path, "fmi_type": "CoSimulation", "inputs": inputs,
        "time": grid.times(), "values": values, "hold": false, "outputs": ["z_s", "z_u"],
        "step": grid.step, "stop_time": grid.duration, "rtol": null,
    });
    job["start_values"] = json!({"m_s": 450.0});
    let results = run_jobs(&python, &[json!({"kind": "describe", "fmu": path}), job]);
    let by_name = |name: &str| {
        results[0]["variables"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["name"] == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .clone()
    };
    for (name, unit, start) in [
        ("m_s", "kg", "300.0"),
        ("k_s", "N/m", "20000.0"),
        ("c_s", "N s/m", "1500.0"),
    ] {
        let v = by_name(name);
        assert_eq!(v["causality"], "parameter");
        assert_eq!(v["unit"], unit, "{name}");
        assert_eq!(v["start"], start, "{name}");
    }
    assert_eq!(by_name("der(z_s_dot)")["unit"], "m/s^2");
    for (j, name) in ["z_s", "z_u"].iter().enumerate() {
        let expected: Vec<f64> = response.x.column(j).iter().copied().collect();
        assert_close(
            &format!("m_s = 450: {name}"),
            &column(&results[1], name),
            &expected,
            1e-6,
        );
    }
}

/// The same spec gives the same bytes; a changed parameter default changes the GUID.
#[test]
fn regenerating_gives_identical_fmus() {
    let dir = tempfile::tempdir().unwrap();
    let committed = Path::new(COMMITTED);
    let first = build("specs/quarter_car.toml", committed, dir.path());
    let second = build("specs/quarter_car.toml", committed, dir.path());
    // Plant, state feedback, output feedback (continuous, sampled), robust state feedback.
    assert_eq!(first.len(), 5);
    for (a, b) in first.iter().zip(&second) {
        assert!(
            a.bytes == b.bytes,
            "{} differs between two runs",
            a.file_name()
        );
    }
    // Two specs that differ in one default, under the same name and command line.
    let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let plant = |text: &str| {
        let loaded = ridegen::spec::from_str(Path::new("quarter_car.toml"), text).unwrap();
        let derivation = Derivation::from_spec(&loaded).unwrap();
        let options = ridegen::fmu::FmuOptions {
            spec: "quarter_car.toml".into(),
            command: "ridegen fmu quarter_car.toml --out fmus".into(),
            sample_time: None,
            max_step: 1e-3,
            stop_time: 3.0,
            compiler: ridegen::fmu::Compiler::from_env(),
        };
        let fmus = ridegen::fmu::build(&derivation, &Controllers::default(), &options).unwrap();
        fmus.into_iter().next().unwrap().bytes
    };
    let mut table: toml::Table = text.parse().unwrap();
    table["parameters"]["k_s"]
        .as_table_mut()
        .unwrap()
        .insert("value".into(), toml::Value::Float(21000.0));
    let (plain, changed) = (plant(&text), plant(&toml::to_string(&table).unwrap()));
    let guid = |bytes: &[u8]| {
        let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
        let mut text = String::new();
        let mut file = archive.by_name("modelDescription.xml").unwrap();
        std::io::Read::read_to_string(&mut file, &mut text).unwrap();
        let start = text.find("guid=\"").unwrap() + 6;
        text[start..start + 38].to_string()
    };
    assert_ne!(guid(&plain), guid(&changed));
    // Entries in a fixed order, all with the zip format's earliest time.
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(&plain)).unwrap();
    let names: Vec<String> = archive
        .file_names()
        .map(|n| n.unwrap().into_owned())
        .collect();
    assert_eq!(names[0], "modelDescription.xml");
    assert_eq!(names[1], "binaries/linux64/quarter_car_plant.so");
    assert!(
        names.contains(&"sources/quarter_car.c".to_string()),
        "{names:?}"
    );
    for i in 0..archive.len() {
        let file = archive.by_index(i).unwrap();
        assert_eq!(
            file.last_modified(),
            Some(zip::DateTime::default()),
            "{:?}",
            file.name()
        );
    }
}

/// The command's errors: a step that is not a positive number is the user's (exit 2); a
/// missing C compiler says which and what to do (exit 1); nothing is left half-written.
#[test]
fn the_command_reports_its_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ridegen = env!("CARGO_BIN_EXE_ridegen");
    let out = dir.path().join("fmus");
    let run = |extra: &[&str], cc: &str| {
        Command::new(ridegen)
            .args(["fmu", "specs/quarter_car.toml", "--no-controllers", "--out"])
            .arg(&out)
            .args(extra)
            .env("CC", cc)
            .output()
            .unwrap()
    };
    let bad_step = run(&["--step", "0"], "cc");
    assert_eq!(bad_step.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad_step.stderr);
    assert!(
        stderr.contains("--step must be a positive number"),
        "{stderr}"
    );
    let no_compiler = run(&[], "/nonexistent/cc");
    assert_eq!(no_compiler.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&no_compiler.stderr);
    assert!(
        stderr.contains("cannot run the C compiler `/nonexistent/cc`") && stderr.contains("CC"),
        "{stderr}"
    );
    assert!(!out.join("quarter_car_plant.fmu").exists());
    let fine = run(&[], "cc");
    assert!(
        fine.status.success(),
        "{}",
        String::from_utf8_lossy(&fine.stderr)
    );
    assert!(out.join("quarter_car_plant.fmu").exists());
}

/// Parameters named like the wrapper's constants and locals or the FMI headers' macros
/// (`NV`, `U0`, `fmi2True`, …) compile (a macro would have replaced the struct field) and
/// keep their values.
#[test]
fn parameters_named_like_the_wrappers_identifiers() {
    const NAMES: &[&str] = &[
        "NV",
        "U0",
        "DS0",
        "fmi2True",
        "fmi2Version",
        "FMI2_Export",
        "max_step",
        "guid",
        "kinds",
        "instance_t",
        "update",
        "v",
        "c",
    ];
    let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
    let declarations: Vec<String> = NAMES
        .iter()
        .enumerate()
        .map(|(i, n)| format!("{n} = {{ value = {}, unit = \"1\" }}", i + 2))
        .collect();
    let text = text.replacen(
        "[parameters]\n",
        &format!("[parameters]\n{}\n", declarations.join("\n")),
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("names.toml");
    std::fs::write(&spec, text).unwrap();
    let mut arguments = args(spec.to_str().unwrap(), dir.path());
    arguments.designs = None;
    arguments.no_controllers = true;
    let (fmus, _) = build_from_spec(&arguments).unwrap();
    let Some(python) = fmpy() else { return };
    let path = dir.path().join(fmus[0].file_name());
    std::fs::write(&path, &fmus[0].bytes).unwrap();
    let results = run_jobs(
        &python,
        &[
            json!({"kind": "validate", "fmu": path}),
            json!({"kind": "describe", "fmu": path}),
            // The values the binary holds (its defaults come from the generated C).
            json!({
                "kind": "simulate", "fmu": path, "fmi_type": "CoSimulation", "inputs": [],
                "time": [0.0, 0.01], "values": [[], []], "hold": false, "outputs": NAMES,
                "step": 1e-3, "stop_time": 0.01, "rtol": null,
            }),
        ],
    );
    assert_eq!(results[0]["problems"], json!([]), "{}", results[0]);
    let variables = results[1]["variables"].as_array().unwrap();
    for (i, name) in NAMES.iter().enumerate() {
        let v = variables.iter().find(|v| v["name"] == *name).unwrap();
        assert_eq!(v["start"], format!("{}.0", i + 2), "{name}");
        assert!(
            column(&results[2], name)
                .iter()
                .all(|&x| x == (i + 2) as f64),
            "{name}"
        );
    }
}

/// The spec at `path` derived, as `ridegen fmu` derives it (the spec's own operating point).
fn derive(path: &Path) -> ridegen::Derivation {
    let spec = ridegen::spec::load(path).unwrap_or_else(|e| panic!("{e}"));
    ridegen::Derivation::from_spec(&spec).unwrap_or_else(|e| panic!("{e}"))
}
