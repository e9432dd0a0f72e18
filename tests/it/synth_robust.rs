//! The robust state feedback: `ridegen::control::robust_state_feedback` on the 8-DOF car's load
//! box, and `[synthesis.robust]` of a spec (`ridegen::synthesis::robust_design`) on the quarter
//! car and the 8-DOF car, each promise checked here independently of the design code: every
//! vertex re-derived from the spec text, its H∞ norm by `hinf_norm`, its limits simulated by
//! the simulator (`ridegen::sim::run`) on the bump; and the keys' errors located.

use nalgebra::DMatrix;
use ridegen::control::{
    Controller, GeneralizedPlant, LevelPoint, RobustOptions, Vertex, hinf_norm,
    robust_state_feedback,
};
use ridegen::mechanics::Derivation;
use ridegen::sim::ScenarioSettings;
use ridegen::synthesis::RobustSynthesis;
use ridegen::synthesis::{Formulation, generalized_plant, robust_design};
use std::path::Path;

use crate::support::harness::{robust_plant, with_parameter};
use crate::support::spec_fixtures;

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
    result: &RobustSynthesis,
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

/// The quarter car's travel at 0.2 m with 3 kN: limits one Lyapunov matrix proves together
/// only raised (by about 1.13), so the common proof refuses them; with `limits_proof =
/// "per_vertex"` the gain designed at the raised limits keeps the declared ones at every
/// vertex and in the middle of the box, each worst case recomputed here from the re-derived
/// spec with a Gramian of the Kronecker form, and on the bump; the report says what proves them.
#[test]
fn limits_per_vertex_are_kept_where_the_common_matrix_cannot_prove_them() {
    let text = std::fs::read_to_string(QUARTER)
        .unwrap()
        .replacen("limit = 0.25", "limit = 0.2", 1);
    let (spec, d) = load(QUARTER, &text);
    let e = robust_design(&spec, &d).unwrap_err().to_string();
    assert!(
        e.contains("together they hold only raised by a factor"),
        "{e}"
    );
    let per_vertex = text.replacen(
        "energy_from = \"bump\"",
        "energy_from = \"bump\"\nlimits_proof = \"per_vertex\"",
        1,
    );
    let (spec, d) = load(QUARTER, &per_vertex);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let (factor, raised) = (
        result.design.limits_factor.unwrap(),
        result.design.limits_raised.unwrap(),
    );
    assert!(factor > 1.0 && raised > factor, "{factor} {raised}");
    let proof = result.limits_proof().unwrap();
    assert!(proof.contains("limits_proof = \"per_vertex\""), "{proof}");
    let json = ridegen::export::robust_json(&Ok(result.clone()));
    assert_eq!(json["limits_proof"]["proved_by"], "per_vertex");
    assert_eq!(json["limits_proof"]["raised_by"].as_f64(), Some(raised));
    assert_eq!(
        json["limits_proof"]["least_common_factor"].as_f64(),
        Some(factor)
    );
    let corners = [vec![("m_s", 250.0)], vec![("m_s", 400.0)]];
    check_promises(
        QUARTER,
        &per_vertex,
        &result,
        &corners,
        &[0],
        0.5,
        (0, 1),
        0,
    );
    for m_s in [250.0, 400.0, 325.0] {
        let (_, at) = load(QUARTER, &with_parameter(&per_vertex, "m_s", m_s));
        for failed in [vec![], vec![0]] {
            let plant = robust_plant(&at, &failed, 0.5);
            let cl = plant.closed_loop(&result.design.k).unwrap();
            let w = gramian_by_kronecker(cl.a(), plant.b1());
            // x = [z_s, z_u, ż_s, ż_u]: the travel z_s − z_u; the command u = Kx.
            let travel = DMatrix::from_row_slice(1, 4, &[1.0, -1.0, 0.0, 0.0]);
            let force = result.design.k.rows(0, 1).into_owned();
            for (row, limit) in [(travel, 0.2), (force, 3000.0)] {
                let peak = (result.energy * (&row * &w * row.transpose())[(0, 0)]).sqrt();
                assert!(peak <= limit, "m_s = {m_s}, {failed:?}: {peak} > {limit}");
            }
        }
    }
    assert!(result.interior.worst_limit_ratio.unwrap().0 <= 1.0);
    // Limits the common matrix proves keep the common proof, with phase 1's room.
    let (spec, d) = load(
        QUARTER,
        &std::fs::read_to_string(QUARTER).unwrap().replacen(
            "energy_from = \"bump\"",
            "energy_from = \"bump\"\nlimits_proof = \"per_vertex\"",
            1,
        ),
    );
    let roomy = robust_design(&spec, &d).unwrap();
    assert_eq!(roomy.design.limits_raised, None);
    assert!(roomy.design.limits_factor.unwrap() < 1.0);
    assert!(
        roomy
            .limits_proof()
            .unwrap()
            .contains("proves every limit on the hull")
    );
    let json = ridegen::export::robust_json(&Ok(roomy));
    assert_eq!(json["limits_proof"]["proved_by"], "common_lyapunov");
    assert!(json["limits_proof"]["raised_by"].is_null());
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
        (
            "energy_from = \"bump\"",
            "energy_from = \"bump\"\nlimits_proof = \"hull\"",
            "per_vertex",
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
            .any(|l| l.starts_with(&format!("quarter.toml:{line}:")))
            || e.lines().any(|l| {
                l.starts_with(&format!(
                    "quarter.toml:{}:",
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
    // A proof of limits without a limit.
    let limits = text.find("[[synthesis.robust.limits]]").unwrap();
    let without_limits = text[..limits].replacen(
        "energy_from = \"bump\"",
        "energy_from = \"bump\"\nlimits_proof = \"per_vertex\"",
        1,
    );
    let e = ridegen::spec::from_str(Path::new("quarter.toml"), &without_limits)
        .unwrap_err()
        .to_string();
    let line = line_of(&without_limits, "limits_proof = \"per_vertex\"");
    assert!(
        e.contains("`limits_proof` in [synthesis.robust] without a limit")
            && e.contains(&format!("quarter.toml:{line}:")),
        "{e}"
    );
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
    assert_eq!(e.blames(), Some(ridegen::spec::Setting::RobustLimit(0)));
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

/// A travel limit on the 8-DOF car with the front-left actuator failing ended in Clarabel's
/// `NumericalError` (the limits bound Q but not Y, and the solver's point drifted to gains of
/// ‖K‖₂ ≈ 6e7): with the spec's `gain_bound` imposed on the robust gain as on the nominal
/// ones, the solve decides, here that no gain within the bound keeps 0.12 m with that actuator
/// failed (the passive car’s worst case is 0.41 m; 0.3 m too, but that verdict is closer to the edge), an input error located at the section.
#[test]
fn a_travel_limit_on_the_8dof_car_is_decided_not_a_solver_failure() {
    let text = std::fs::read_to_string(SPEC).unwrap();
    let text = format!(
        "{text}\n[synthesis.robust]\nenergy_from = \"bump\"\n\n[synthesis.robust.faults]\n\
         may_fail = [\"f_FL\"]\n\n[[synthesis.robust.limits]]\ntravel = \"suspension FL\"\n\
         limit = 0.12\n"
    );
    let (spec, d) = load(SPEC, &text);
    let e = robust_design(&spec, &d).unwrap_err();
    assert!(e.is_input_error(), "{e}");
    let message = e.to_string();
    assert!(
        message.contains("cannot be met") && message.contains("‖K‖₂ ≤ 1e5"),
        "{message}"
    );
}

/// The quarter car's spec on `road = "velocity"` (n₀ = 0.02 cycles/m), its tyre deflection
/// weighted and its force limit replaced by a tyre-load-ratio limit of 8.
fn velocity_road_quarter_car() -> String {
    std::fs::read_to_string(QUARTER)
        .unwrap()
        .replacen(
            "energy_from = \"bump\"",
            "energy_from = \"bump\"\nroad = \"velocity\"\ncutoff_wavenumber = 0.02",
            1,
        )
        .replacen("tyre_defl = 0", "tyre_defl = 10", 1)
        .replacen(
            "control = \"f\"\nlimit = 3000",
            "tyre_load = \"tyre\"\nlimit = 8.0",
            1,
        )
}

/// The quarter car with `road = "velocity"`: w drives the first-order road ż_r = −a z_r + w
/// (a = 2π n₀ v), so the tyre deflection may be a robust output and the tyre load a limit.
/// Checked here independently of the design code: the energy E by inverting the filter on
/// the simulator's own bump samples; each vertex's norm on the plant augmented by hand; the
/// travel and the tyre-load ratio simulated with the model driven by the simulator's held
/// road heights and the gain's road part fed forward, u = K_x x + K_r z_r.
#[test]
fn the_velocity_road_makes_the_tyre_load_a_limit() {
    let text = velocity_road_quarter_car();
    assert!(text.contains("tyre_load = \"tyre\""));
    let (spec, d) = load(QUARTER, &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let speed = ScenarioSettings::from_spec(&spec, &d.model).unwrap().speed;
    let a = 2.0 * std::f64::consts::PI * 0.02 * speed;
    assert!((result.road_pole.unwrap() - a).abs() <= 1e-12 * a);
    assert_eq!(result.states.len(), 5);

    // The bump's heights as the simulator holds them, and the filter input reproducing them.
    let settings = ScenarioSettings::from_spec(&spec, &d.model).unwrap();
    let passive = ridegen::sim::run(&d, &settings, &[]).unwrap();
    let r = &passive.loops[0].response;
    let h = r.time[1] - r.time[0];
    let heights: Vec<f64> = r.w.column(0).iter().copied().collect();
    let (phi, g) = ((-a * h).exp(), (1.0 - (-a * h).exp()) / a);
    let energy: f64 = heights
        .windows(2)
        .map(|p| ((p[1] - phi * p[0]) / g).powi(2) * h)
        .sum();
    assert!(
        (energy - result.energy).abs() <= 1e-9 * energy,
        "{energy} here, {} reported",
        result.energy
    );

    let k = &result.design.k;
    let (k_x, k_r) = (k.columns(0, 4).into_owned(), k.columns(4, 1).into_owned());
    // The gain does not use the road filter's state (the road height no sensor measures).
    assert_eq!(k_r[(0, 0)], 0.0);
    // Each vertex's norm, of x_aug = [x; z_r]: ẋ = A x + B_h z_r + B₂ u, ż_r = −a z_r + w.
    assert_vertex_norms(&text, &result, |p| {
        assert_eq!(p.ndisturbances(), 1, "w of the model: the height");
        let mut aug_a = DMatrix::zeros(5, 5);
        aug_a.view_mut((0, 0), (4, 4)).copy_from(p.a());
        aug_a.view_mut((0, 4), (4, 1)).copy_from(p.b1());
        aug_a[(4, 4)] = -a;
        let mut aug_b1 = DMatrix::zeros(5, 1);
        aug_b1[(4, 0)] = 1.0;
        let aug_b2 = p.b2().clone().insert_row(4, 0.0);
        let mut aug_c1 = p.c1().clone().insert_column(4, 0.0);
        aug_c1.column_mut(4).copy_from(&p.d11().column(0));
        GeneralizedPlant::new(
            aug_a,
            aug_b1,
            aug_b2,
            aug_c1,
            DMatrix::zeros(p.nperformance(), 1),
            p.d12().clone(),
        )
        .unwrap()
    });
    let (k_t, m_s, m_u, grav) = (190000.0, [250.0, 400.0], 40.0, 9.81);
    let mut index = 0;
    for ms in m_s {
        let (_, corner) = load(QUARTER, &with_parameter(&text, "m_s", ms));
        for failed in [vec![], vec![0]] {
            let report = &result.vertices[index];
            index += 1;
            let p = robust_plant(&corner, &failed, 0.5);
            // The model driven by the road heights, ẋ = (A + B₂K_x)x + (B_h + B₂K_r) z_r, two
            // ways: z_r held over each step (as `simulate` feeds it), and z_r linear between
            // the samples (exactly: [x; z_r; ż_r] with ż_r constant over the step), which is
            // the filter's path between samples to O(a h²) (a h ≈ 6e-4).
            let (a_cl, b_cl) = (p.a() + p.b2() * &k_x, p.b1() + p.b2() * &k_r);
            let (phi_d, gamma_d) = ridegen::sim::discretize(&a_cl, &b_cl, h).unwrap();
            let mut ramp = DMatrix::zeros(6, 6);
            ramp.view_mut((0, 0), (4, 4)).copy_from(&a_cl);
            ramp.view_mut((0, 4), (4, 1)).copy_from(&b_cl);
            ramp[(4, 5)] = 1.0;
            let ramp = (ramp * h).exp();
            let static_load = (ms + m_u) * grav;
            let peaks = |linear: bool| {
                let (mut x, mut travel, mut tyre) =
                    (nalgebra::DVector::<f64>::zeros(4), 0.0f64, 0.0f64);
                for (i, &zr) in heights.iter().enumerate() {
                    travel = travel.max((x[0] - x[1]).abs());
                    tyre = tyre.max((k_t * (x[1] - zr) / static_load).abs());
                    let next = heights.get(i + 1).copied().unwrap_or(zr);
                    x = if linear {
                        ramp.view((0, 0), (4, 4)) * &x
                            + ramp.view((0, 4), (4, 1)) * zr
                            + ramp.view((0, 5), (4, 1)) * ((next - zr) / h)
                    } else {
                        &phi_d * &x + &gamma_d * zr
                    };
                }
                [travel, tyre]
            };
            for ((limit, linear), held) in report.limits.iter().zip(peaks(true)).zip(peaks(false)) {
                // The linear road is (to O(a h²)) the input the design's energy is of: its
                // peaks are the design's own bump check, within the guarantee.
                let reported = limit.bump_peak.unwrap();
                assert!(
                    (linear - reported).abs() <= 1e-4 * linear,
                    "{}: {} simulated {linear} here, {reported} reported",
                    report.name,
                    limit.name
                );
                assert!(
                    linear <= limit.guaranteed && limit.guaranteed <= limit.limit,
                    "{}: {} simulated {linear}, guaranteed {}",
                    report.name,
                    limit.name,
                    limit.guaranteed
                );
                // The held road lags the filter's by h/2: a tyre deflection of 1.4 cm moves
                // by up to h/2·|ż_r| ≈ 1.3 mm. It is another input, not covered exactly by
                // the bound, but this design keeps its limit on it too.
                assert!(
                    held <= limit.limit,
                    "{}: {} held {held}",
                    report.name,
                    limit.name
                );
            }
        }
    }
    assert_eq!(index, result.vertices.len());
}

/// A road that enters through a damper as well (tyre damping c_t > 0: w of the model is the
/// heights and their rates). Each road filter is one per road *height*, not per column of w:
/// counting the rate columns as roads sliced past the end of the plant (a panic) on either
/// road. On `road = "velocity"` the rate is ż_r = −a z_r + w, so the plant augmented here by
/// hand is ẋ = A x + (B_h − a B_r) z_r + B_r w + B₂ u; on `road = "height"` the height and its
/// rate are two inputs of w. Each vertex's norm is `hinf_norm` of that plant's closed loop.
#[test]
fn a_road_through_a_damper_is_one_filter_per_height() {
    let damped = |text: String| {
        let text = text.replacen("c_t = { value = 0,", "c_t = { value = 150,", 1);
        assert!(text.contains("c_t = { value = 150,"));
        text
    };

    // road = "velocity". The tyre load k_t d_t + c_t ḋ_t now has ż_r = −a z_r + w in it, so
    // w reaches it directly: no finite peak, which is said; the force limit instead.
    let (spec, d) = load(QUARTER, &damped(velocity_road_quarter_car()));
    let e = robust_design(&spec, &d).unwrap_err();
    assert!(e.is_input_error(), "{e}");
    assert!(e.to_string().contains("depends on the road's rate"), "{e}");
    // The shipped robust quarter car (its long low bump, travel ≤ 0.05 m, force ≤ 3 kN),
    // damped, without its W_k filter (whose states the hand-built plant would need too).
    let text = damped(std::fs::read_to_string("specs/quarter_car_robust.toml").unwrap()).replacen(
        "wk = [\"body_acc\"]\ncomfort_reduction = { body_acc = 0.2 }\n",
        "",
        1,
    );
    assert!(!text.contains("wk = "));
    let (spec, d) = load(QUARTER, &text);
    assert!(d.state_space.includes_rates);
    assert_eq!(d.state_space.disturbance_displacements(), ["zr"]);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let a = result.road_pole.unwrap();
    assert_eq!(result.states.len(), 5, "{:?}", result.states);
    assert_eq!(result.states[4], "road_zr");
    assert_eq!(
        result.design.k[(0, 4)],
        0.0,
        "the gain uses the road height"
    );
    assert_vertex_norms(&text, &result, |p| {
        assert_eq!(
            p.ndisturbances(),
            2,
            "w of the model: the height and its rate"
        );
        let (b_h, b_r) = (p.b1().column(0), p.b1().column(1));
        let (d_h, d_r) = (p.d11().column(0), p.d11().column(1));
        assert!(b_r.amax() > 0.0, "the damper brings the road's rate in");
        let mut aug_a = DMatrix::zeros(5, 5);
        aug_a.view_mut((0, 0), (4, 4)).copy_from(p.a());
        aug_a.view_mut((0, 4), (4, 1)).copy_from(&(b_h - b_r * a));
        aug_a[(4, 4)] = -a;
        let mut aug_b1 = DMatrix::zeros(5, 1);
        aug_b1.view_mut((0, 0), (4, 1)).copy_from(&b_r);
        aug_b1[(4, 0)] = 1.0;
        let mut aug_c1 = p.c1().clone().insert_column(4, 0.0);
        aug_c1.column_mut(4).copy_from(&(d_h - d_r * a));
        GeneralizedPlant::new(
            aug_a,
            aug_b1,
            p.b2().clone().insert_row(4, 0.0),
            aug_c1,
            DMatrix::from_column_slice(d_r.nrows(), 1, d_r.as_slice()),
            p.d12().clone(),
        )
        .unwrap()
    });

    // road = "height": w is the height and its rate, two inputs of the design; without the
    // travel and force limits (the rate's energy on the bump puts them out of reach).
    let text = damped(std::fs::read_to_string(QUARTER).unwrap());
    let start = text.find("[[synthesis.robust.limits]]").unwrap();
    let text = text[..start].to_string();
    let (spec, d) = load(QUARTER, &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.road_pole, None);
    assert_eq!(result.states.len(), 4, "{:?}", result.states);
    assert_vertex_norms(&text, &result, |p| {
        assert_eq!(
            p.ndisturbances(),
            2,
            "w of the model: the height and its rate"
        );
        p.clone()
    });
}

/// Each vertex's reported norm of a quarter-car design (m_s = 250 and 400 kg, each without
/// and with the actuator at half effectiveness) against `hinf_norm` of the closed loop of
/// `plant_of` the corner's robust plant (the road's augmentation built by hand), in the
/// design's order of vertices; the norm within γ.
fn assert_vertex_norms(
    text: &str,
    result: &RobustSynthesis,
    plant_of: impl Fn(&GeneralizedPlant) -> GeneralizedPlant,
) {
    let mut index = 0;
    for ms in [250.0, 400.0] {
        let (_, corner) = load(QUARTER, &with_parameter(text, "m_s", ms));
        for failed in [vec![], vec![0]] {
            let report = &result.vertices[index];
            index += 1;
            let p = robust_plant(&corner, &failed, 0.5);
            let closed = plant_of(&p).closed_loop(&result.design.k).unwrap();
            let norm = hinf_norm(&closed).unwrap().value;
            assert!(norm <= result.design.gamma, "{}", report.name);
            assert!(
                (norm - report.closed_loop_norm).abs() <= 1e-6 * norm,
                "{}: {norm} here, {} reported",
                report.name,
                report.closed_loop_norm
            );
        }
    }
    assert_eq!(index, result.vertices.len());
}

/// The velocity road with the spec's `gain_bound = 1e5` (it ended in Clarabel's
/// `InsufficientProgress` when the gain fed back the road state) and without it (‖K‖₂ was
/// 1.8e8): both are designs, and both export as a gain on the model's states alone, the
/// design's gain without its (zero) road column.
#[test]
fn velocity_road_designs_are_bounded_and_exported() {
    let base = velocity_road_quarter_car();
    for (text, bound) in [
        (base.clone(), None),
        (
            base.replacen("[synthesis]\n", "[synthesis]\ngain_bound = 1e5\n", 1),
            Some(1e5),
        ),
    ] {
        let (spec, d) = load(QUARTER, &text);
        assert_eq!(d.synthesis.gain_bound, bound);
        let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{bound:?}: {e}"));
        let k = &result.design.k;
        assert_eq!(k.ncols(), 5);
        assert_eq!(k[(0, 4)], 0.0);
        // Of the order the level needs, not the 1e8 the feasibility point reached.
        assert!(result.design.gain_norm <= bound.unwrap_or(2e5), "{bound:?}");
        let controller =
            ridegen::synthesis::robust_controller(&d, &result).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            controller,
            Controller::StateFeedback {
                k: k.columns(0, 4).into_owned()
            }
        );
    }
}

/// The velocity road's keys: its cut-off only with it, in range; a filter slower than the
/// decay rate refused (no feedback moves the road's mode); a model whose disturbances are
/// not declared roads refused at `road`.
#[test]
fn velocity_road_errors_are_located() {
    let text = std::fs::read_to_string(QUARTER).unwrap();
    for (to, message) in [
        (
            "energy_from = \"bump\"\ncutoff_wavenumber = 0.02",
            "without `road = \"velocity\"`",
        ),
        (
            "energy_from = \"bump\"\nroad = \"velocity\"\ncutoff_wavenumber = -1",
            "expected a number in [1e-12, 1e12] (cycles/m)",
        ),
        (
            "energy_from = \"bump\"\nroad = \"speed\"",
            "expected one of: \"height\", \"velocity\"",
        ),
    ] {
        let changed = text.replacen("energy_from = \"bump\"", to, 1);
        let e = ridegen::spec::from_str(Path::new("quarter.toml"), &changed)
            .err()
            .unwrap_or_else(|| panic!("`{to}` is accepted"))
            .to_string();
        let line = changed
            .lines()
            .position(|l| l == to.lines().last().unwrap())
            .unwrap()
            + 1;
        assert!(e.contains(message), "`{to}`: {e}");
        assert!(e.contains(&format!("quarter.toml:{line}:")), "`{to}`: {e}");
    }
    // n₀ = 0.01 cycles/m at 5 m/s is a pole at 0.31 rad/s, slower than decay_rate = 0.5.
    let slow = text.replacen(
        "energy_from = \"bump\"",
        "energy_from = \"bump\"\nroad = \"velocity\"",
        1,
    );
    let (spec, d) = load(QUARTER, &slow);
    let e = robust_design(&spec, &d).unwrap_err();
    assert!(
        e.is_input_error() && e.to_string().contains("decay_rate"),
        "{e}"
    );
    // A pendulum's torque is no road.
    let pendulum = spec_fixtures::pendulum()
        + "\n[[performance_outputs]]\nname = \"angle\"\nexpr = \"th\"\nunit = \"rad\"\n\n\
           [synthesis.control_weights]\nu = 0.1\n\n[synthesis.robust]\nroad = \"velocity\"\n";
    let e = ridegen::spec::from_str(Path::new("pendulum.toml"), &pendulum)
        .expect_err("a velocity road without roads is accepted")
        .to_string();
    assert!(e.contains("has no road position"), "{e}");
}

/// `synth --sweep-limit`'s library part on the quarter car: the force limit from 1 kN to 3 kN.
/// Where there is a design it keeps its (changed) limit, verified as any robust design; a
/// looser limit never needs a higher γ (each point's γ* is the optimum of a larger feasible
/// set, to the solver's accuracy; the back-off is the same factor); and feasibility breaks
/// once, between an infeasible tight limit and a feasible loose one.
#[test]
fn a_limit_sweep_finds_where_feasibility_breaks() {
    use ridegen::synthesis::{LimitSelector, feasibility_breaks, limit_sweep};
    let text = std::fs::read_to_string(QUARTER).unwrap();
    let (spec, d) = load(QUARTER, &text);
    let selector = LimitSelector {
        kind: "control".into(),
        name: Some("f".into()),
    };
    let values = [1000.0, 1500.0, 2000.0, 3000.0];
    let points = limit_sweep(&spec, &d, &selector, &values).unwrap();
    assert_eq!(points.len(), values.len());
    let mut last_gamma = f64::INFINITY;
    for p in &points {
        if let Ok(r) = &p.outcome {
            let force = &r.vertices[0].limits[1];
            assert_eq!(force.limit, p.limit);
            for v in &r.vertices {
                assert!(v.limits[1].guaranteed <= p.limit, "{}", v.name);
            }
            assert!(r.design.gamma_reached <= last_gamma * (1.0 + 1e-3));
            last_gamma = r.design.gamma_reached;
        }
    }
    let breaks = feasibility_breaks(&points);
    assert_eq!(breaks.len(), 1, "{breaks:?}");
    assert!(points[0].outcome.is_err() && points[3].outcome.is_ok());
    // A selector that names no declared limit is an error, not an empty sweep.
    let none = LimitSelector {
        kind: "tyre_load".into(),
        name: None,
    };
    assert!(limit_sweep(&spec, &d, &none, &values).is_err());
}

/// `ridegen synth --sweep-limit` on the quarter car, as a long run uses it: each value's row
/// is on stderr as it is designed (in the order swept, with its place and wall time), the
/// same row as in the table on stdout that follows; the JSON has every point; one value
/// (`KIND:NAME=VALUE`) is a sweep of one whose design is the same as that value's in a
/// longer sweep; and a selector that names no limit is an error before any row.
#[test]
fn the_limit_sweep_command_shows_each_value_as_it_is_designed() {
    let sweep = |arg: &str, json: Option<&Path>| {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_ridegen"));
        command.args(["synth", QUARTER, "--sweep-limit", arg]);
        if let Some(path) = json {
            command.arg("--json").arg(path);
        }
        let out = command.output().unwrap();
        (
            out.status.code(),
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("sweep.json");
    let (code, table, progress) = sweep("control:f=1500..3000:2", Some(&json));
    assert_eq!(code, Some(0), "{progress}");
    let table: Vec<&str> = table.lines().collect();
    let progress: Vec<&str> = progress.lines().collect();
    // Title and column header, two rows, where feasibility breaks (1.5 kN has no design).
    assert_eq!(table.len(), 5, "{table:#?}");
    assert!(table[4].contains("feasibility breaks between 1.5000e3 and 3.0000e3"));
    // Title, header, the 1.5 kN row; the 3 kN row and its two limits' peaks.
    assert_eq!(progress.len(), 6, "{progress:#?}");
    assert_eq!(progress[..2], table[..2]);
    let rows = [progress[2], progress[3]];
    for (i, (line, row)) in rows.iter().zip(&table[2..4]).enumerate() {
        let (shown, place) = line.rsplit_once("  [").expect("a place and time");
        assert_eq!(shown, *row);
        let (place, seconds) = place
            .strip_suffix(" s]")
            .and_then(|p| p.split_once(", "))
            .unwrap_or_else(|| panic!("{line}"));
        assert_eq!(place, format!("{}/2", i + 1));
        assert!(seconds.parse::<f64>().is_ok_and(|s| s >= 0.0), "{line}");
    }
    // The limits' lines: the guaranteed peak within the limit, the bump's within that.
    for (line, name) in progress[4..]
        .iter()
        .zip(["travel of suspension", "control f"])
    {
        let numbers: Vec<f64> = line
            .split(|c: char| !(c.is_ascii_digit() || "+-.e".contains(c)))
            .filter_map(|t| t.parse().ok())
            .collect();
        assert!(line.trim_start().starts_with(name), "{line}");
        let [guaranteed, limit, bump] = numbers[..] else {
            panic!("{line}: {numbers:?}")
        };
        assert!(bump <= guaranteed && guaranteed <= limit, "{line}");
    }
    assert!(table[2].trim_start().starts_with("1.5000e3") && !table[2].ends_with("ok"));
    assert!(table[3].trim_start().starts_with("3.0000e3") && table[3].ends_with("ok"));
    let document: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let points = document["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert!(points[0]["error"].is_string() && points[1]["gamma"].is_number());

    // One value, written alone or as a range of one: the 3 kN design again, the same γ.
    for one in ["control:f=3000", "control:f=3000..3000:1"] {
        let single = dir.path().join("single.json");
        let (code, table, progress) = sweep(one, Some(&single));
        assert_eq!(code, Some(0), "{one}: {progress}");
        assert_eq!(table.lines().count(), 4, "{table}");
        assert_eq!(progress.lines().count(), 5, "{progress}");
        let document: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&single).unwrap()).unwrap();
        assert_eq!(document["points"].as_array().unwrap().len(), 1);
        assert_eq!(document["points"][0]["gamma"], points[1]["gamma"], "{one}");
    }
    // N = 1 with two different ends is a mistake, said so.
    let (code, _, error) = sweep("control:f=1000..3000:1", None);
    assert_eq!(code, Some(2));
    assert!(error.contains("N = 1 is a single value"), "{error}");
    // No limit on tyre load is declared: the error alone, no progress header.
    let (code, table, error) = sweep("tyre_load=1..2:2", None);
    assert_eq!(code, Some(2));
    assert!(table.is_empty(), "{table}");
    assert!(
        error.starts_with("error: ") && error.lines().count() == 1,
        "{error}"
    );
}

/// The solution W of A W + W Aᵀ + B Bᵀ = 0 by the Kronecker form (I ⊗ A + A ⊗ I) vec W =
/// −vec(B Bᵀ): independent of the library's Lyapunov solver (small systems only).
fn gramian_by_kronecker(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let identity = DMatrix::<f64>::identity(n, n);
    let op = identity.kronecker(a) + a.kronecker(&identity);
    let q = b * b.transpose();
    let rhs = nalgebra::DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let w = op.lu().solve(&rhs).expect("a stable A");
    DMatrix::from_column_slice(n, n, w.as_slice())
}

/// The nominal realizable output feedback over the quarter car's box (an analysis, not a
/// guarantee): at every vertex and grid point its closed loop, built here from the
/// re-derived spec and the spec's sensors, is stable exactly when reported, with the
/// reported ‖T_zw‖∞ (by `hinf_norm` here) and each limit's worst-case peak (a Gramian by
/// the Kronecker form here).
#[test]
fn the_nominal_output_feedback_is_analysed_over_the_box() {
    use ridegen::synthesis::{Place, output_feedback_over_box};
    let text = std::fs::read_to_string(QUARTER).unwrap();
    let (spec, d) = load(QUARTER, &text);
    let synthesis = ridegen::synthesis::synthesize(&d, Formulation::Realizable).unwrap();
    let of = synthesis.output_feedback_controller().unwrap();
    let robust = robust_design(&spec, &d).unwrap();
    let analysis = output_feedback_over_box(&spec, &d, &of, robust.energy).unwrap();
    // Corners 250 and 400 kg, then the middle 325 kg; each nominal and with f at 50 %.
    let expected: Vec<(f64, bool, Place)> = [250.0, 400.0, 325.0]
        .iter()
        .flat_map(|&m| {
            let place = if m == 325.0 {
                Place::Interior
            } else {
                Place::Vertex
            };
            [(m, false, place), (m, true, place)]
        })
        .collect();
    assert_eq!(analysis.points.len(), expected.len());
    for (point, &(m_s, failed, place)) in analysis.points.iter().zip(&expected) {
        assert_eq!(point.place, place, "{}", point.name);
        let failed: Vec<usize> = if failed { vec![0] } else { vec![] };
        check_output_feedback_point(
            QUARTER,
            &with_parameter(&text, "m_s", m_s),
            &d,
            point,
            &of,
            &failed,
            0.5,
            robust.energy,
        );
    }
    assert!(analysis.stable_everywhere());
}

/// The nominal output feedback over the box of a design on `road = "velocity"`: the analysed
/// plant carries the road filter's states (the heights under the wheels), which the
/// controller does not see and the sensors measure only as the model's outputs do. Checked
/// here by another route: the controller's closed loop on the road *height* built by hand,
/// then driven through the filter ż_r = −a z_r + w (heights, and rates −a z_r + w, into the
/// loop), ‖T_zw‖∞ by `hinf_norm` and each limit's worst-case peak by the Kronecker Gramian.
#[test]
// nalgebra's `stack!` binds its blocks with `let ref`, which clippy flags outside the crate.
#[allow(clippy::toplevel_ref_arg)]
fn the_output_feedback_is_analysed_over_the_box_on_the_velocity_road() {
    use ridegen::synthesis::output_feedback_over_box;
    let text = velocity_road_quarter_car();
    let (spec, d) = load(QUARTER, &text);
    let synthesis = ridegen::synthesis::synthesize(&d, Formulation::Realizable).unwrap();
    let of = synthesis.output_feedback_controller().unwrap();
    let robust = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let a = robust.road_pole.unwrap();
    let analysis =
        output_feedback_over_box(&spec, &d, &of, robust.energy).unwrap_or_else(|e| panic!("{e}"));
    let points = [250.0, 400.0, 325.0]
        .iter()
        .flat_map(|&m| [(m, false), (m, true)]);
    assert_eq!(analysis.points.len(), 6);
    for (point, (m_s, failed)) in analysis.points.iter().zip(points) {
        let failed: Vec<usize> = if failed { vec![0] } else { vec![] };
        let (_, dv) = load(QUARTER, &with_parameter(&text, "m_s", m_s));
        let plant = robust_plant(&dv, &failed, 0.5);
        let lp = of_closed_loop(&dv, &plant, &of, &failed, 0.5);
        // The loop's road inputs: the heights, then (if the model takes them) their rates.
        let heights = dv.state_space.disturbance_names.len();
        let rates = lp.b.ncols() > heights;
        let split = |m: &DMatrix<f64>| {
            let h = m.columns(0, heights).into_owned();
            let r = if rates {
                m.columns(heights, heights).into_owned()
            } else {
                DMatrix::zeros(m.nrows(), heights)
            };
            (h, r)
        };
        let ((b_h, b_r), (d_h, d_r), (uw_h, uw_r)) = (split(&lp.b), split(&lp.d), split(&lp.uw));
        let eye = DMatrix::<f64>::identity(heights, heights);
        let a_v = nalgebra::stack![
            lp.a, &b_h - &b_r * a;
            DMatrix::zeros(heights, lp.a.ncols()), &eye * -a
        ];
        let b_v = nalgebra::stack![b_r; eye];
        let c_v = nalgebra::stack![lp.c, &d_h - &d_r * a];
        let max_real = a_v
            .complex_eigenvalues()
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(point.stable && max_real < 0.0, "{}", point.name);
        let cl = ridegen::control::StateSpace::new(a_v.clone(), b_v.clone(), c_v, d_r).unwrap();
        let norm = hinf_norm(&cl).unwrap().value;
        let reported = point.norm.unwrap();
        assert!(
            (norm - reported).abs() <= 1e-6 * norm,
            "{}: {norm} here, {reported} reported",
            point.name
        );
        // Each limit's row on [x; xc; z_r] (the library's rows: [x, z_r] and the control).
        let (_, peaks) = ridegen::synthesis::robust_plant_at(&d, &dv, &failed, Some(a)).unwrap();
        assert_eq!(peaks.len(), 2);
        let n = dv.state_space.a.nrows();
        let w = gramian_by_kronecker(&a_v, &b_v);
        for (p, got) in peaks.iter().zip(&point.peaks) {
            let (c_x, c_r) = (p.c.columns(0, n), p.c.columns(n, heights));
            assert_eq!((&p.d * &uw_r).amax(), 0.0, "{}", p.name);
            let row = nalgebra::stack![
                c_x + &p.d * &lp.ux,
                &p.d * &lp.uc,
                c_r + &p.d * (&uw_h - &uw_r * a)
            ];
            let peak = (robust.energy * (&row * &w * row.transpose())[(0, 0)]).sqrt();
            let got = got.unwrap();
            assert!(
                (peak - got).abs() <= 1e-6 * peak,
                "{}, {}: {peak} here, {got} reported",
                point.name,
                p.name
            );
        }
    }
}

/// The closed loop of a plant with the measurements of `dv`'s sensors (the failed
/// actuators' D_yu columns scaled) and the output feedback `of`, in the states [x; xc], and
/// the control as u = ux x + uc xc + uw w.
struct OfLoop {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    ux: DMatrix<f64>,
    uc: DMatrix<f64>,
    uw: DMatrix<f64>,
}

// nalgebra's `stack!` binds its blocks with `let ref`, which clippy flags outside the crate.
#[allow(clippy::toplevel_ref_arg)]
fn of_closed_loop(
    dv: &Derivation,
    plant: &GeneralizedPlant,
    of: &Controller,
    failed: &[usize],
    effectiveness: f64,
) -> OfLoop {
    let Controller::OutputFeedback { ac, bc, cc, dc } = of else {
        panic!("output feedback")
    };
    let m = &dv.state_space.measured;
    let road = plant.ndisturbances();
    let mut d22 = m.d_u.clone();
    for &a in failed {
        d22.column_mut(a).scale_mut(effectiveness);
    }
    let (c2, d21) = (m.c.clone(), m.d_w.columns(0, road).into_owned());
    // u = Cc xc + Dc (C₂ x + D₂₁ w + D₂₂ u), solved for u.
    let nu = plant.ncontrols();
    let r = (DMatrix::identity(nu, nu) - dc * &d22)
        .try_inverse()
        .unwrap();
    let (ux, uc, uw) = (&r * dc * &c2, &r * cc, &r * dc * &d21);
    let yx = &c2 + &d22 * &ux;
    let (a11, a12) = (plant.a() + plant.b2() * &ux, plant.b2() * &uc);
    let (a21, a22) = (bc * &yx, ac + bc * &d22 * &uc);
    let (b1, b2) = (plant.b1() + plant.b2() * &uw, bc * (&d21 + &d22 * &uw));
    let (c1, c2_) = (plant.c1() + plant.d12() * &ux, plant.d12() * &uc);
    OfLoop {
        a: nalgebra::stack![a11, a12; a21, a22],
        b: nalgebra::stack![b1; b2],
        c: nalgebra::stack![c1, c2_],
        d: plant.d11() + plant.d12() * &uw,
        ux,
        uc,
        uw,
    }
}

/// One point of an output feedback's analysis over the box against its closed loop built
/// here: the spec re-derived from `text`, the robust plant by hand ([`robust_plant`]), the
/// spec's sensors (the failed actuators' D_yu columns scaled); stability by nalgebra's
/// eigenvalues, ‖T_zw‖∞ by `hinf_norm`, each limit's worst-case peak by a Gramian from the
/// Kronecker form.
// nalgebra's `stack!` binds its blocks with `let ref`, which clippy flags outside the crate.
#[allow(clippy::too_many_arguments, clippy::toplevel_ref_arg)]
fn check_output_feedback_point(
    spec_path: &str,
    text: &str,
    nominal: &Derivation,
    point: &ridegen::synthesis::OutputFeedbackPoint,
    of: &Controller,
    failed: &[usize],
    effectiveness: f64,
    energy: f64,
) {
    let (_, dv) = load(spec_path, text);
    let plant = robust_plant(&dv, failed, effectiveness);
    let OfLoop {
        a: a_cl,
        b: b_cl,
        c: c_cl,
        d: d_cl,
        ux,
        uc,
        ..
    } = of_closed_loop(&dv, &plant, of, failed, effectiveness);
    let max_real = a_cl
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(point.stable, max_real < 0.0, "{}", point.name);
    // Eigenvalues of the same matrix by two routes: to 1e-6 of the matrix's scale.
    assert!(
        (point.max_real - max_real).abs() <= 1e-6 * a_cl.amax(),
        "{}: {} against {max_real}",
        point.name,
        point.max_real
    );
    let cl = ridegen::control::StateSpace::new(a_cl.clone(), b_cl.clone(), c_cl, d_cl).unwrap();
    let norm = hinf_norm(&cl).unwrap().value;
    let reported = point.norm.unwrap();
    assert!(
        (norm - reported).abs() <= 1e-6 * norm,
        "{}: {norm} here, {reported} reported",
        point.name
    );
    let (_, peaks) = ridegen::synthesis::robust_plant_at(nominal, &dv, failed, None).unwrap();
    if peaks.is_empty() {
        return;
    }
    let w = gramian_by_kronecker(&a_cl, &b_cl);
    for (p, got) in peaks.iter().zip(&point.peaks) {
        let (on_x, on_xc) = (&p.c + &p.d * &ux, &p.d * &uc);
        let row = nalgebra::stack![on_x, on_xc];
        let peak = (energy * (&row * &w * row.transpose())[(0, 0)]).sqrt();
        let got = got.unwrap();
        // Two Lyapunov solutions of the same stable system: to 1e-6 relative (the Kronecker
        // solve's condition here is about 10⁷, so its error is near ε·10⁷ ≈ 1e-9).
        assert!(
            (peak - got).abs() <= 1e-6 * peak,
            "{}, {}: {peak} here, {got} reported",
            point.name,
            p.name
        );
    }
}

/// A copy of the 8-DOF car with a load box (m_s 1260 … 1750 kg, no fault, no limit): the
/// exported robust controller is its gain, its worst case over the box on the bump is the
/// worst of the corners simulated here, and the nominal output feedback's analysis over the
/// box is the closed loops built here.
#[test]
fn the_8dof_cars_robust_design_over_its_box_in_time_and_for_output_feedback() {
    use ridegen::synthesis::{output_feedback_over_box, vertex_models, worst_case_metrics};
    let text = std::fs::read_to_string(SPEC).unwrap();
    let text = format!(
        "{text}\n[synthesis.robust]\nenergy_from = \"bump\"\n\n[synthesis.robust.parameters]\n\
         m_s = [1260, 1750]\n"
    );
    let (spec, d) = load(SPEC, &text);
    let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{e}"));
    let controller = ridegen::synthesis::robust_controller(&d, &result).unwrap();
    assert_eq!(
        controller,
        Controller::StateFeedback {
            k: result.design.k.clone()
        }
    );
    let settings = ScenarioSettings::from_spec(&spec, &d.model).unwrap();
    let vertices = vertex_models(&spec, &d, &result).unwrap();
    let (worst, _) = worst_case_metrics(&vertices, &controller, &settings).unwrap();
    let mut expected: Vec<(f64, String, f64)> = Vec::new();
    for m_s in [1260.0, 1750.0] {
        let (spec_v, dv) = load(SPEC, &with_parameter(&text, "m_s", m_s));
        let settings = ScenarioSettings::from_spec(&spec_v, &dv.model).unwrap();
        let sim = ridegen::sim::run(&dv, &settings, &[("r".into(), controller.clone())]).unwrap();
        let loops = ridegen::sim::metrics::evaluate(&dv, &sim).unwrap();
        for (i, (p, r)) in loops[0].metrics.iter().zip(&loops[1].metrics).enumerate() {
            let name = format!("m_s = {m_s}");
            match expected.get_mut(i) {
                Some(e) if r.value > e.0 => *e = (r.value, name, p.value),
                Some(_) => {}
                None => expected.push((r.value, name, p.value)),
            }
        }
    }
    assert_eq!(worst.len(), expected.len());
    for (w, (value, vertex, passive)) in worst.iter().zip(&expected) {
        // The same simulation of the same matrices: equal to rounding.
        assert!(
            (w.robust - value).abs() <= 1e-9 * value.abs(),
            "{}",
            w.metric
        );
        assert!(
            (w.passive - passive).abs() <= 1e-9 * passive.abs(),
            "{}",
            w.metric
        );
        assert_eq!(&w.vertex, vertex, "{}", w.metric);
    }
    let synthesis = ridegen::synthesis::synthesize(&d, Formulation::Realizable).unwrap();
    let of = synthesis.output_feedback_controller().unwrap();
    let analysis = output_feedback_over_box(&spec, &d, &of, result.energy).unwrap();
    assert_eq!(analysis.points.len(), 3);
    for (point, m_s) in analysis.points.iter().zip([1260.0, 1750.0, 1505.0]) {
        check_output_feedback_point(
            SPEC,
            &with_parameter(&text, "m_s", m_s),
            &d,
            point,
            &of,
            &[],
            0.0,
            result.energy,
        );
    }
}

/// `[synthesis.robust]` of `specs/quarter_car.toml` with a 300 rad/s actuator on `f`, and
/// with W_k on the body acceleration besides: the controller is the least-effort point at
/// the backed-off level, not the feasibility fallback (whose ‖K‖₂ was 1.7e4 … 3.9e7 between
/// OpenBLAS kernels), and it is the same gain on another kernel. Checked apart from the
/// design code: each vertex's norm by `hinf_norm` of the corner's plant with the actuator
/// added by hand (ḟ = ω(u − f), the command weighed by ρ), and the gain of `ridegen synth`
/// run with `OPENBLAS_CORETYPE=Prescott` (the x86-64 baseline kernel every such CPU runs)
/// against this process's kernel: within 1e-3 of ‖K‖₂ (Clarabel's tolerances are 1e-8, so
/// the minimizer is known to about their square root, 1e-4, in its flat directions; ‖K‖₂ on
/// four kernels differed by up to 4.4e-4 at dac17cb, README "OpenBLAS kernels").
#[test]
fn an_actuator_bandwidth_gets_the_least_effort_controller_on_any_kernel() {
    let base = std::fs::read_to_string(QUARTER).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (omega, rho) = (300.0, 1e-3);
    for (name, keys) in [
        ("actuator", "actuator_bandwidth = { f = 300.0 }\n"),
        (
            "actuator_wk",
            "actuator_bandwidth = { f = 300.0 }\nwk = [\"body_acc\"]\n",
        ),
    ] {
        let text = base.replacen(
            "[synthesis.robust]\n",
            &format!("[synthesis.robust]\n{keys}"),
            1,
        );
        assert_ne!(text, base);
        let (spec, d) = load(QUARTER, &text);
        assert_eq!(d.synthesis.control_weights["f"], rho);
        let result = robust_design(&spec, &d).unwrap_or_else(|e| panic!("{name}: {e}"));
        let design = &result.design;
        assert_eq!(design.point, LevelPoint::LeastEffort, "{name}");
        if name == "actuator" {
            assert_vertex_norms(&text, &result, |p| with_actuator(p, omega, rho));
        }
        #[cfg(target_arch = "x86_64")]
        {
            let path = dir.path().join(format!("{name}.toml"));
            let json = dir.path().join(format!("{name}.json"));
            std::fs::write(&path, &text).unwrap();
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_ridegen"))
                .env("OPENBLAS_CORETYPE", "Prescott")
                .arg("synth")
                .arg("--json")
                .arg(&json)
                .arg(&path)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let doc: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
            let row: Vec<f64> = doc["robust"]["K"][0]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let other = DMatrix::from_row_slice(1, row.len(), &row);
            assert!(
                (&other - &design.k).norm() <= 1e-3 * design.gain_norm,
                "{name}: K = {} here, {other} with Prescott's kernels",
                design.k
            );
        }
    }
}

/// `plant` with a first-order actuator on its one control, written out: the state f after
/// the others, ḟ = ω(u − f); f acts where u did, and z gets the row ρ·u of the command.
fn with_actuator(plant: &GeneralizedPlant, omega: f64, rho: f64) -> GeneralizedPlant {
    let (n, nw, nz) = (plant.nstates(), plant.ndisturbances(), plant.nperformance());
    let mut a = DMatrix::zeros(n + 1, n + 1);
    a.view_mut((0, 0), (n, n)).copy_from(plant.a());
    a.view_mut((0, n), (n, 1)).copy_from(plant.b2());
    a[(n, n)] = -omega;
    let mut b1 = DMatrix::zeros(n + 1, nw);
    b1.view_mut((0, 0), (n, nw)).copy_from(plant.b1());
    let mut b2 = DMatrix::zeros(n + 1, 1);
    b2[(n, 0)] = omega;
    let mut c1 = DMatrix::zeros(nz + 1, n + 1);
    c1.view_mut((0, 0), (nz, n)).copy_from(plant.c1());
    c1.view_mut((0, n), (nz, 1)).copy_from(plant.d12());
    let mut d11 = DMatrix::zeros(nz + 1, nw);
    d11.view_mut((0, 0), (nz, nw)).copy_from(plant.d11());
    let mut d12 = DMatrix::zeros(nz + 1, 1);
    d12[(nz, 0)] = rho;
    GeneralizedPlant::new(a, b1, b2, c1, d11, d12).unwrap()
}
