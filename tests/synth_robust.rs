//! The robust state feedback: `ridegen::control::robust_state_feedback` on the 8-DOF car's load
//! box, and `[synthesis.robust]` of a spec (`ridegen::synthesis::robust_design`) on the quarter
//! car and the 8-DOF car, each promise checked here independently of the design code: every
//! vertex re-derived from the spec text, its H∞ norm by `hinf_norm`, its limits simulated by
//! the simulator (`ridegen::sim::run`) on the bump; and the keys' errors located.

use nalgebra::DMatrix;
use ridegen::control::{
    Controller, GeneralizedPlant, RobustOptions, Vertex, hinf_norm, robust_state_feedback,
};
use ridegen::mechanics::Derivation;
use ridegen::sim::ScenarioSettings;
use ridegen::synthesis::robust::RobustResult;
use ridegen::synthesis::{Formulation, generalized_plant, robust_design};
use std::path::Path;

mod common;
mod spec_fixtures;
use common::with_parameter;

const SPEC: &str = "specs/full_car_8dof_seat.toml";
const QUARTER: &str = "specs/quarter_car.toml";

fn plant_at(m_s: f64, m_seat: f64) -> ridegen::control::GeneralizedPlant {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let text = with_parameter(&with_parameter(&text, "m_s", m_s), "m_seat", m_seat);
    let spec = ridegen::spec::from_str(Path::new(SPEC), &text).unwrap();
    let d = Derivation::from_spec(&spec).unwrap();
    let p = generalized_plant(&d, Formulation::Realizable, &d.synthesis).unwrap();
    p.plant.plant().clone()
}

#[test]
fn one_gain_for_the_corners_of_the_load_box() {
    let (m_s, m_seat) = (1400.0, 90.0);
    let corners = [
        (0.9 * m_s, 60.0),
        (0.9 * m_s, 120.0),
        (1.25 * m_s, 60.0),
        (1.25 * m_s, 120.0),
    ];
    let vertices: Vec<Vertex> = corners
        .iter()
        .map(|&(ms, mseat)| Vertex {
            name: format!("m_s = {ms}, m_seat = {mseat}"),
            plant: plant_at(ms, mseat),
            peaks: vec![],
        })
        .collect();
    let d = robust_state_feedback(
        &vertices,
        &RobustOptions {
            decay_rate: 0.5,
            ..RobustOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for v in &d.vertices {
        assert!(v.closed_loop_norm <= d.gamma && v.max_real < -0.5);
    }
    // Inside the box: the nominal car and a point between the corners.
    for (ms, mseat) in [(m_s, m_seat), (1.1 * m_s, 100.0)] {
        let cl = plant_at(ms, mseat).closed_loop(&d.k).unwrap();
        let norm = hinf_norm(&cl).unwrap().value;
        assert!(
            norm <= d.gamma,
            "m_s = {ms}, m_seat = {mseat}: {norm} > {}",
            d.gamma
        );
    }
}

/// A spec's text, loaded and derived.
fn load(path: &str, text: &str) -> (ridegen::spec::Spec, Derivation) {
    let spec = ridegen::spec::from_str(Path::new(path), text).unwrap_or_else(|e| panic!("{e}"));
    let d = Derivation::from_spec(&spec).unwrap();
    (spec, d)
}

/// The robust plant of a derivation as the module docs define it, built here from the
/// realizable plant by hand: the robust weight overrides, the road columns only, the failed
/// actuators' B₂ column and D₁₂ entries scaled except in the `effort_*` rows.
fn robust_plant(d: &Derivation, failed: &[usize], effectiveness: f64) -> GeneralizedPlant {
    let mut settings = d.synthesis.clone();
    let robust = settings.robust.clone().unwrap();
    settings.output_weights.extend(robust.output_weights);
    let named = generalized_plant(d, Formulation::Realizable, &settings).unwrap();
    let p = named.plant.plant();
    let road = named.road_disturbances;
    let (mut b2, mut d12) = (p.b2().clone(), p.d12().clone());
    for &a in failed {
        b2.column_mut(a).scale_mut(effectiveness);
        for (row, name) in named.performance.iter().enumerate() {
            if !name.starts_with("effort_") {
                d12[(row, a)] *= effectiveness;
            }
        }
    }
    GeneralizedPlant::new(
        p.a().clone(),
        p.b1().columns(0, road).into_owned(),
        b2,
        p.c1().clone(),
        p.d11().columns(0, road).into_owned(),
        d12,
    )
    .unwrap()
}

/// The peaks of |coordinate difference| and |control| that the simulator gives the gain on
/// the bump, with the failed actuators' force scaled in the model.
fn simulated_on_bump(
    spec: &ridegen::spec::Spec,
    d: &Derivation,
    k: &DMatrix<f64>,
    failed: &[usize],
    effectiveness: f64,
    travel: (usize, usize),
    control: usize,
) -> (f64, f64) {
    let mut d = d.clone();
    for &a in failed {
        d.state_space.b.column_mut(a).scale_mut(effectiveness);
    }
    let settings = ScenarioSettings::from_spec(spec, &d.model).unwrap();
    let sim = ridegen::sim::run(
        &d,
        &settings,
        &[("robust".into(), Controller::StateFeedback { k: k.clone() })],
    )
    .unwrap();
    let r = &sim.loops[1].response;
    let travel_peak = (0..r.time.len())
        .map(|i| (r.x[(i, travel.0)] - r.x[(i, travel.1)]).abs())
        .fold(0.0, f64::max);
    let force_peak = r.u.column(control).amax();
    (travel_peak, force_peak)
}

/// Checks a design's report against what is computed here: the vertex norms, the limits'
/// guarantees and the simulated peaks (travel limit 0, control limit 1 of the spec).
#[allow(clippy::too_many_arguments)]
fn check_promises(
    spec_path: &str,
    text: &str,
    result: &RobustResult,
    corners: &[Vec<(&str, f64)>],
    may_fail: &[usize],
    effectiveness: f64,
    travel: (usize, usize),
    control: usize,
) {
    let gamma = result.design.gamma;
    let mut index = 0;
    for corner in corners {
        let mut corner_text = text.to_string();
        for (name, value) in corner {
            corner_text = with_parameter(&corner_text, name, *value);
        }
        let (spec, d) = load(spec_path, &corner_text);
        let modes: Vec<Vec<usize>> = std::iter::once(vec![])
            .chain(may_fail.iter().map(|&a| vec![a]))
            .collect();
        for failed in &modes {
            let report = &result.vertices[index];
            index += 1;
            let plant = robust_plant(&d, failed, effectiveness);
            let norm = hinf_norm(&plant.closed_loop(&result.design.k).unwrap())
                .unwrap()
                .value;
            assert!(
                norm <= gamma,
                "{}: ‖T‖∞ = {norm} > γ = {gamma}",
                report.name
            );
            // The same plant as the design's: the same norm to a relative 1e-6 (the norm's
            // own tolerance is far below).
            assert!(
                (norm - report.closed_loop_norm).abs() <= 1e-6 * norm,
                "{}: {norm} here, {} reported",
                report.name,
                report.closed_loop_norm
            );
            let (travel_peak, force_peak) = simulated_on_bump(
                &spec,
                &d,
                &result.design.k,
                failed,
                effectiveness,
                travel,
                control,
            );
            for (limit, simulated) in report.limits.iter().zip([travel_peak, force_peak]) {
                assert!(
                    simulated <= limit.limit && limit.guaranteed <= limit.limit,
                    "{}: {} simulated {simulated}, guaranteed {}, limit {}",
                    report.name,
                    limit.name,
                    limit.guaranteed,
                    limit.limit
                );
                // The bump has the energy the bound is: its peak is one the guarantee covers.
                assert!(
                    simulated <= limit.guaranteed * (1.0 + 1e-6),
                    "{}: {}",
                    report.name,
                    limit.name
                );
                assert!(
                    (simulated - limit.bump_peak.unwrap()).abs() <= 1e-6 * simulated.max(1e-12),
                    "{}: {} simulated {simulated} here, {:?} reported",
                    report.name,
                    limit.name,
                    limit.bump_peak
                );
            }
        }
    }
    assert_eq!(index, result.vertices.len());
}

/// The quarter car of `specs/`: its sprung-mass range times a half-force actuator, travel
/// and force limits; every promise recomputed, and a point inside the box checked too.
#[test]
fn the_quarter_cars_robust_design_keeps_every_promise() {
    let text = std::fs::read_to_string(QUARTER).unwrap();
    let (spec, d) = load(QUARTER, &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.vertices.len(), 4);
    assert_eq!(result.bump_energy, Some(result.energy));
    // x = [z_s, z_u, ż_s, ż_u]: the travel is z_s − z_u.
    let corners = [vec![("m_s", 250.0)], vec![("m_s", 400.0)]];
    check_promises(QUARTER, &text, &result, &corners, &[0], 0.5, (0, 1), 0);
    // The middle of the box, healthy and at half force.
    let (_, mid) = load(QUARTER, &with_parameter(&text, "m_s", 325.0));
    for failed in [vec![], vec![0]] {
        let cl = robust_plant(&mid, &failed, 0.5)
            .closed_loop(&result.design.k)
            .unwrap();
        assert!(hinf_norm(&cl).unwrap().value <= result.design.gamma);
    }
    assert_eq!(result.interior.plants, 2);
}

/// The 8-DOF car with its sprung mass from −10 % to +25 % and the front-left actuator failing:
/// one gain, the front-left force limited, each promise recomputed. (A travel limit on the
/// 8-DOF car ends in Clarabel's `NumericalError`: see the README.)
#[test]
fn the_8dof_cars_robust_design_keeps_every_promise() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let text = format!(
        "{text}\n[synthesis.robust]\nenergy_from = \"bump\"\n\n[synthesis.robust.parameters]\n\
         m_s = [1260, 1750]\n\n[synthesis.robust.faults]\nmay_fail = [\"f_FL\"]\n\n\
         [[synthesis.robust.limits]]\ncontrol = \"f_FL\"\nlimit = 5000\n"
    );
    let (_, d) = load(SPEC, &text);
    let result = robust_design(
        &ridegen::spec::from_str(Path::new(SPEC), &text).unwrap(),
        &d,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.vertices.len(), 4);
    let f_fl = d
        .state_space
        .control_names
        .iter()
        .position(|s| s == "f_FL")
        .unwrap();
    let mut index = 0;
    for m_s in [1260.0, 1750.0] {
        let (spec, d) = load(SPEC, &with_parameter(&text, "m_s", m_s));
        for failed in [vec![], vec![f_fl]] {
            let report = &result.vertices[index];
            index += 1;
            let plant = robust_plant(&d, &failed, 0.0);
            let norm = hinf_norm(&plant.closed_loop(&result.design.k).unwrap())
                .unwrap()
                .value;
            assert!(norm <= result.design.gamma, "{}", report.name);
            let mut faulty = d.clone();
            for &a in &failed {
                faulty.state_space.b.column_mut(a).fill(0.0);
            }
            let settings = ScenarioSettings::from_spec(&spec, &faulty.model).unwrap();
            let sim = ridegen::sim::run(
                &faulty,
                &settings,
                &[(
                    "robust".into(),
                    Controller::StateFeedback {
                        k: result.design.k.clone(),
                    },
                )],
            )
            .unwrap();
            let force = sim.loops[1].response.u.column(f_fl).amax();
            let limit = &report.limits[0];
            assert!(
                force <= limit.limit
                    && force <= limit.guaranteed * (1.0 + 1e-6)
                    && (force - limit.bump_peak.unwrap()).abs() <= 1e-6 * force,
                "{}: {} simulated {force}, reported {:?}, guaranteed {}",
                report.name,
                limit.name,
                limit.bump_peak,
                limit.guaranteed
            );
        }
    }
    assert_eq!(index, result.vertices.len());
}

/// Every `[synthesis.robust]` key's mistakes are errors at the line and column of the
/// offending value, saying what was expected.
#[test]
fn robust_keys_errors_are_located() {
    let text = std::fs::read_to_string(QUARTER).unwrap();
    let line_of = |t: &str, needle: &str| {
        t.lines()
            .position(|l| l.trim() == needle)
            .unwrap_or_else(|| panic!("{needle}"))
            + 1
    };
    for (from, to, message) in [
        ("m_s = [250, 400]", "m_s = [400, 250]", "expected min < max"),
        (
            "m_s = [250, 400]",
            "m_s = [310, 400]",
            "leaves out its value 300",
        ),
        ("m_s = [250, 400]", "m_x = [250, 400]", "is not a parameter"),
        ("m_s = [250, 400]", "m_s = [-1, 400]", "expected min > 0"),
        (
            "m_s = [250, 400]",
            "m_s = [250]",
            "expected two finite ones",
        ),
        (
            "travel = \"suspension\"",
            "travel = \"tyre\"",
            "is not a suspension spring",
        ),
        ("control = \"f\"", "control = \"g\"", "is not a control"),
        (
            "limit = 3000",
            "limit = 0",
            "expected a number in [1e-12, 1e12]",
        ),
        ("may_fail = [\"f\"]", "may_fail = [\"f\", \"f\"]", "twice"),
        (
            "effectiveness = 0.5",
            "effectiveness = 1.5",
            "expected a number in [0, 1)",
        ),
        (
            "effectiveness = 0.5",
            "effectiveness = 0.5\nat_once = 2",
            "expected 1 … 1",
        ),
        (
            "energy_from = \"bump\"",
            "energy_from = \"bump\"\nenergy = 1e-3",
            "expected one of them",
        ),
        (
            "travel = \"suspension\"",
            "travel = \"suspension\"\ncontrol = \"f\"",
            "expected exactly one of",
        ),
        (
            "tyre_defl = 0",
            "tyre_defl = 0\n[synthesis.robust.actuator_bandwidth]\nf = -3",
            "expected a number in [1e-12, 1e12] (rad/s)",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let changed = text.replacen(from, to, 1);
        let e = ridegen::spec::from_str(Path::new("quarter.toml"), &changed)
            .err()
            .unwrap_or_else(|| panic!("`{to}` is accepted"))
            .to_string();
        let line = line_of(&changed, to.lines().last().unwrap());
        assert!(e.contains(message) && e.contains("expected"), "`{to}`: {e}");
        // The error is at the line of the change (the key naming a limit for the limits).
        let located = e
            .lines()
            .any(|l| l.starts_with(&format!("error: quarter.toml:{line}:")))
            || e.lines().any(|l| {
                l.starts_with(&format!(
                    "error: quarter.toml:{}:",
                    line_of(&changed, to.lines().next().unwrap())
                ))
            });
        assert!(located, "`{to}` (line {line}): {e}");
    }
    // Limits without an energy bound.
    let e = ridegen::spec::from_str(
        Path::new("quarter.toml"),
        &text.replacen("energy_from = \"bump\"", "", 1),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("needs a disturbance energy bound"), "{e}");
}

/// What the model refuses: an output the road reaches directly (the tyre deflection when w is
/// the road height), as a robust output or as a limit, named at its setting.
#[test]
fn signals_the_road_reaches_directly_are_refused() {
    let text = std::fs::read_to_string(QUARTER).unwrap();
    let (spec, d) = load(
        QUARTER,
        &text.replacen("tyre_defl = 0", "tyre_defl = 10", 1),
    );
    let e = robust_design(&spec, &d).unwrap_err();
    assert!(e.to_string().contains("`tyre_defl = 0`"), "{e}");
    let changed = text.replacen("travel = \"suspension\"", "output = \"tyre_defl\"", 1);
    let (spec, d) = load(QUARTER, &changed);
    let e = robust_design(&spec, &d).unwrap_err();
    assert!(e.to_string().contains("no finite peak"), "{e}");
    assert_eq!(
        e.blames(),
        Some(ridegen::spec::synthesis::Setting::RobustLimit(0))
    );
    let at = d
        .synthesis
        .locations
        .of(&e.blames().unwrap())
        .unwrap()
        .to_string();
    let line = changed
        .lines()
        .position(|l| l.contains("output = \"tyre_defl\""))
        .unwrap()
        + 1;
    assert!(at.contains(&format!(":{line}:")), "{at}");
}

/// A model that is no car (a pendulum: its disturbance is a torque, which the bump does not
/// drive): the design needs its energy as a number, has no bump check, and keeps its limit
/// on the control torque at both corners of its mass range, by the Gramian recomputed here.
#[test]
fn a_model_without_road_inputs_gets_a_robust_design_on_a_declared_energy() {
    let text = spec_fixtures::pendulum()
        + r#"
[[performance_outputs]]
name = "angle"
expr = "th"
unit = "rad"

[synthesis.control_weights]
u = 0.1

[synthesis.robust]
energy = 0.5

[synthesis.robust.parameters]
m = [0.8, 1.5]

[[synthesis.robust.limits]]
control = "u"
limit = 2.0
"#;
    let (spec, d) = load("pendulum.toml", &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.bump_energy, None);
    assert_eq!(result.vertices.len(), 2);
    for (v, m) in result.vertices.iter().zip([0.8, 1.5]) {
        let (_, corner) = load("pendulum.toml", &with_parameter(&text, "m", m));
        let plant = robust_plant(&corner, &[], 0.0);
        let cl = plant.closed_loop(&result.design.k).unwrap();
        assert!(hinf_norm(&cl).unwrap().value <= result.design.gamma);
        // sup |u| = √(E · K W Kᵀ), W the Gramian: A_cl W + W A_clᵀ + B₁B₁ᵀ = 0, solved here
        // by the Kronecker form.
        let n = cl.a().nrows();
        let eye = DMatrix::<f64>::identity(n, n);
        let kron = eye.kronecker(cl.a()) + cl.a().kronecker(&eye);
        let rhs = -(plant.b1() * plant.b1().transpose());
        let w = kron
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(rhs.as_slice()))
            .unwrap();
        let w = DMatrix::from_column_slice(n, n, w.as_slice());
        let k = &result.design.k;
        let peak = (0.5 * (k * w * k.transpose())[(0, 0)]).sqrt();
        let limit = &v.limits[0];
        assert!(peak <= 2.0, "{}: {peak}", v.name);
        assert!(
            (peak - limit.guaranteed).abs() <= 1e-6 * peak,
            "{}: {peak} here, {} reported",
            v.name,
            limit.guaranteed
        );
        assert_eq!(limit.bump_peak, None);
    }
}

/// W_k on the quarter car's body acceleration: the gain feeds back the filter's eight states
/// too, and every promise of the spec still holds at every vertex.
#[test]
fn a_wk_weighted_output_adds_the_filter_to_the_design() {
    let text = std::fs::read_to_string(QUARTER).unwrap().replacen(
        "energy_from = \"bump\"",
        "energy_from = \"bump\"\nwk = [\"body_acc\"]",
        1,
    );
    let (spec, d) = load(QUARTER, &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.design.k.shape(), (1, 12));
    assert_eq!(result.states.len(), 12);
    for v in &result.vertices {
        assert!(v.closed_loop_norm <= result.design.gamma);
        for l in &v.limits {
            assert!(
                l.passes(result.energy, result.bump_energy),
                "{}: {l:?}",
                v.name
            );
        }
    }
}
