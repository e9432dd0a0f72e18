//! Simulation: two independent integrators agree, the nonlinear path matches the linear one on
//! linear specs, and the metrics on the paper's speed breaker are what the physics says.

use crate::support::spec_fixtures;

use crate::support::controllers::{output_feedback, state_feedback};
use crate::support::derive_file;
use ridegen::sim::ClosedLoop;
use ridegen::sim::NonlinearPlant;
use ridegen::sim::metrics::{self, MetricsTable};
use ridegen::sim::{Method, closed_loop_response, disturbance_input};
use ridegen::sim::{ScenarioSettings, run};

fn max_difference(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    (a - b).amax()
}

#[test]
fn exact_discretization_and_rk4_agree_on_the_8dof_car() {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let settings = ScenarioSettings {
        // Both axles over the bump and the first rebound.
        duration: Some(0.9),
        time_step: 5e-4,
        wheelbase: Some(2.4),
        ..ScenarioSettings::default()
    };
    let sim = run(&d, &settings, &[]).unwrap();
    let w = disturbance_input(&sim.excitation, &sim.mapping, &sim.grid);
    for controller in [None, Some(state_feedback(&d)), Some(output_feedback(&d))] {
        let lti = ClosedLoop::new(&d.state_space, controller.as_ref()).unwrap();
        let exact = closed_loop_response(&lti, &w, &sim.grid, Method::Exact).unwrap();
        let rk4 = closed_loop_response(&lti, &w, &sim.grid, Method::Rk4).unwrap();
        let scale = exact.acceleration.amax();
        assert!(scale > 1.0);
        assert!(max_difference(&exact.acceleration, &rk4.acceleration) < 1e-5 * scale);
        assert!(max_difference(&exact.x, &rk4.x) < 1e-5 * exact.x.amax());
    }
}

#[test]
fn nonlinear_rk4_matches_the_linear_model_of_a_linear_spec() {
    for (spec, wheelbase) in [
        ("quarter_car.toml", None),
        ("half_car_pitch.toml", Some(2.6)),
    ] {
        let d = derive_file(&format!("specs/{spec}"));
        let settings = ScenarioSettings {
            duration: Some(0.6),
            time_step: 2.5e-4,
            wheelbase,
            ..ScenarioSettings::default()
        };
        let sim = run(&d, &settings, &[]).unwrap();
        let w = disturbance_input(&sim.excitation, &sim.mapping, &sim.grid);
        let plant = NonlinearPlant::new(&d).unwrap();
        let includes_rates = d.state_space.includes_rates;
        for controller in [None, Some(state_feedback(&d)), Some(output_feedback(&d))] {
            let lti = ClosedLoop::new(&d.state_space, controller.as_ref()).unwrap();
            let linear = closed_loop_response(&lti, &w, &sim.grid, Method::Exact).unwrap();
            let nonlinear = plant
                .simulate(controller.as_ref(), &w, includes_rates, &sim.grid)
                .unwrap();
            let scale = linear.acceleration.amax();
            let error = max_difference(&linear.acceleration, &nonlinear.acceleration);
            assert!(error < 1e-5 * scale, "{spec}: {error} vs {scale}");
            assert!(max_difference(&linear.u, &nonlinear.u) < 1e-5 * (1.0 + linear.u.amax()));
        }
    }
}

#[test]
fn passive_8dof_car_on_the_speed_breaker() {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let sf = state_feedback(&d);
    let of = output_feedback(&d);
    let settings = ScenarioSettings::from_spec(
        &ridegen::spec::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/full_car_8dof_seat.toml"),
        )
        .unwrap(),
        &d.model,
    )
    .unwrap();
    assert_eq!(settings.wheelbase, Some(2.4));
    let sim = run(
        &d,
        &settings,
        &[("LQR".into(), sf), ("observer".into(), of)],
    )
    .unwrap();
    assert_eq!(sim.grid.samples(), 3001);
    let m = metrics::evaluate(&d, &sim).unwrap();
    let passive = &m[0];
    // Symmetric bump under both wheels of an axle: the passive car rolls only through the
    // lateral asymmetry of the paper's geometry (w1 ≠ w2).
    let seat = passive.get("peak seat heave acceleration").unwrap();
    assert!(seat > 1.0 && seat < 100.0, "{seat}");
    assert!(passive.get("peak roll acceleration").unwrap() > 0.0);
    let count = |prefix: &str| {
        passive
            .metrics
            .iter()
            .filter(|v| v.metric.starts_with(prefix))
            .count()
    };
    assert_eq!(count("peak travel, suspension"), 4);
    assert_eq!(count("peak dynamic load, tyre"), 4);
    // Every tyre carries a static load, so each has its ratio row.
    assert_eq!(count("peak dynamic / static load, tyre"), 4);
    assert!(
        passive
            .metrics
            .iter()
            .filter(|v| v.metric.starts_with("peak actuator force"))
            .all(|v| v.value == 0.0 && v.unit == "N")
    );
    let table = MetricsTable::new(&m);
    assert_eq!(table.loops, ["passive", "LQR", "observer"]);
    let rms = table.row("RMS seat heave acceleration").unwrap();
    assert!(rms.relative_to_passive[1].unwrap() < 0.0, "{rms:?}");
    assert!(table.text().contains("W_k-weighted RMS seat acceleration"));
}

#[test]
fn random_road_and_sweep_scenarios_run_and_are_reproducible() {
    let d = derive_file("specs/quarter_car.toml");
    for scenario in ["iso8608:C", "sweep"] {
        let settings = ScenarioSettings {
            kind: ridegen::sim::ScenarioKind::parse(scenario).unwrap(),
            duration: Some(2.0),
            ..ScenarioSettings::default()
        };
        let a = run(&d, &settings, &[]).unwrap();
        let b = run(&d, &settings, &[]).unwrap();
        assert_eq!(
            a.loops[0].response.acceleration,
            b.loops[0].response.acceleration
        );
        assert!(a.loops[0].response.w.amax() > 0.0);
    }
}

#[test]
fn static_output_feedback_equals_the_equivalent_state_feedback() {
    // Quarter car, y = [z_s − z_u, ż_s]: u = Dc y with Dc = [a b] is u = K x with
    // K = [a, −a, b, 0].
    use nalgebra::DMatrix;
    use ridegen::control::Controller;
    let d = derive_file("specs/quarter_car.toml");
    let (a, b) = (-2000.0, -1500.0);
    let of = Controller::OutputFeedback {
        ac: DMatrix::zeros(0, 0),
        bc: DMatrix::zeros(0, 2),
        cc: DMatrix::zeros(1, 0),
        dc: DMatrix::from_row_slice(1, 2, &[a, b]),
    };
    let sf = Controller::StateFeedback {
        k: DMatrix::from_row_slice(1, 4, &[a, -a, b, 0.0]),
    };
    let settings = ScenarioSettings {
        duration: Some(1.0),
        ..ScenarioSettings::default()
    };
    let sim = run(&d, &settings, &[("of".into(), of), ("sf".into(), sf)]).unwrap();
    let (of, sf) = (&sim.loops[1].response, &sim.loops[2].response);
    assert!(max_difference(&of.acceleration, &sf.acceleration) < 1e-9 * sf.acceleration.amax());
    assert!(max_difference(&of.u, &sf.u) < 1e-9 * sf.u.amax());
    assert!(sf.u.amax() > 10.0);
}

#[test]
fn nonlinear_spring_agrees_for_small_and_differs_for_large_bumps() {
    // A mass on a hardening spring over a tyre: V = k x²/2 + k3 x⁴/4 + k_t (x − zr)²/2.
    let text = r#"
[model]
name = "hardening"
[parameters]
m = { value = 300, positive = true }
k = { value = 20000, positive = true }
k3 = { value = 2e8, positive = true }
c = { value = 1500, positive = true }
k_t = { value = 190000, positive = true }
[[coordinates]]
name = "z_s"
[[disturbances]]
name = "zr"
[[masses]]
mass = "m"
position = "z_s"
[[dampers]]
damping = "c"
extension = "z_s"
[[springs]]
name = "tyre"
stiffness = "k_t"
extension = "z_s - zr"
[energies]
potential = "k*z_s^2/2 + k3*z_s^4/4"
"#;
    let spec = ridegen::spec::from_str(std::path::Path::new("hardening.toml"), text).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    let plant = NonlinearPlant::new(&d).unwrap();
    let relative_gap = |height: f64| {
        let settings = ScenarioSettings {
            duration: Some(1.0),
            bump: ridegen::sim::Bump {
                height,
                ..ridegen::sim::Bump::default()
            },
            ..ScenarioSettings::default()
        };
        let sim = run(&d, &settings, &[]).unwrap();
        let w = disturbance_input(&sim.excitation, &sim.mapping, &sim.grid);
        let nonlinear = plant.simulate(None, &w, false, &sim.grid).unwrap();
        let linear = &sim.loops[0].response;
        max_difference(&linear.x, &nonlinear.x) / linear.x.amax()
    };
    assert!(relative_gap(1e-4) < 1e-3);
    assert!(relative_gap(0.1) > 0.05);
}

#[test]
fn road_rates_drive_tyre_damping_the_same_way_in_both_paths() {
    // With tyre damping the disturbance vector carries ż_r; the bump's analytic rate feeds the
    // linear model through E and the full equations through ḋ.
    let text = spec_fixtures::without_declarations(&shipped_spec("quarter_car"))
        .replace("c_t = { value = 0,", "c_t = { value = 300,");
    let spec = ridegen::spec::from_str(std::path::Path::new("damped_tyre.toml"), &text).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    assert!(d.state_space.includes_rates);
    assert_eq!(d.state_space.disturbance_names, ["zr", "zr_dot"]);
    let settings = ScenarioSettings {
        duration: Some(0.6),
        time_step: 2.5e-4,
        ..ScenarioSettings::default()
    };
    let sim = run(&d, &settings, &[]).unwrap();
    let w = disturbance_input(&sim.excitation, &sim.mapping, &sim.grid);
    assert!(
        w.column(1).amax() > 1.0,
        "the bump's rate reaches the model"
    );
    let nonlinear = NonlinearPlant::new(&d)
        .unwrap()
        .simulate(None, &w, true, &sim.grid)
        .unwrap();
    let linear = &sim.loops[0].response;
    let scale = linear.acceleration.amax();
    assert!(max_difference(&linear.acceleration, &nonlinear.acceleration) < 1e-5 * scale);
}

#[test]
fn singular_values_agree_with_the_control_layer_sigma_max() {
    use ridegen::control::{StateSpace, sigma_max};
    use ridegen::sim::singular_values;
    let d = derive_file("specs/full_car_8dof_seat.toml");
    assert!(!d.state_space.includes_rates);
    let seat = 3;
    for controller in [None, Some(state_feedback(&d))] {
        let lti = ClosedLoop::new(&d.state_space, controller.as_ref()).unwrap();
        let system = StateSpace::new(
            lti.a.clone(),
            lti.b.clone(),
            lti.h.rows(seat, 1).into_owned(),
            lti.j.rows(seat, 1).into_owned(),
        )
        .unwrap();
        let frequencies = [0.3, 1.0, 4.0, 11.0, 40.0];
        let ours = singular_values(&lti, &[seat], false, &frequencies).unwrap();
        for (f, sigma) in frequencies.iter().zip(ours) {
            let theirs = sigma_max(&system, 2.0 * std::f64::consts::PI * f).unwrap();
            assert!(
                (sigma / theirs - 1.0).abs() < 1e-8,
                "{f} Hz: {sigma} vs {theirs}"
            );
        }
    }
}

/// The full equations start at rest at the operating point with its constant inputs: the
/// quarter car loaded by a payload and held at ride height by a trim force stays at rest on
/// a flat road (the trim force and the payload are part of the inputs, the controller's and
/// the road's are deviations from them).
#[test]
fn the_nonlinear_run_starts_at_rest_at_an_operating_point_with_constant_inputs() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/quarter_car.toml"),
    )
    .unwrap()
        + r#"
[[disturbances]]
name = "payload"
unit = "N"
[[actuators]]
force = "payload"
along = "z_s"
[operating_point]
inputs = { payload = -1500.0 }
fixed = { z_s = 0.0 }
trim = ["f"]
"#;
    let spec = ridegen::spec::from_str(std::path::Path::new("levelled.toml"), &text).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    assert!(
        d.linear.point.controls[0] > 1000.0,
        "a trim force holds the load"
    );
    let plant = NonlinearPlant::new(&d).unwrap();
    let settings = ScenarioSettings {
        duration: Some(1.0),
        ..ScenarioSettings::default()
    };
    let sim = run(&d, &settings, &[]).unwrap();
    let flat = nalgebra::DMatrix::zeros(sim.grid.samples(), d.model.disturbances.len());
    let at_rest = plant.simulate(None, &flat, false, &sim.grid).unwrap();
    assert!(at_rest.x.amax() < 1e-9, "drifts by {}", at_rest.x.amax());
}

/// The metrics table of a spec text on its own `[simulation]` settings: the passive car and
/// an LQR state feedback.
fn table_of(text: &str) -> MetricsTable {
    let spec = ridegen::spec::from_str(std::path::Path::new("car.toml"), text).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    let settings = ScenarioSettings {
        duration: Some(1.5),
        ..ScenarioSettings::from_spec(&spec, &d.model).unwrap()
    };
    let sf = state_feedback(&d);
    let sim = run(&d, &settings, &[("LQR".into(), sf)]).unwrap();
    MetricsTable::new(&metrics::evaluate(&d, &sim).unwrap())
}

fn shipped_spec(name: &str) -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("specs/{name}.toml")),
    )
    .unwrap()
}

/// Labels, units and values of two tables, equal exactly.
fn assert_same_table(a: &MetricsTable, b: &MetricsTable, what: &str) {
    let rows = |t: &MetricsTable| {
        t.rows
            .iter()
            .map(|r| (r.metric.clone(), r.unit.clone(), r.values.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(rows(a), rows(b), "{what}");
}

#[test]
fn the_shipped_specs_declare_what_simulate_reports_with_the_name_rules_results() {
    for name in ["quarter_car", "half_car_pitch", "full_car_8dof_seat"] {
        let shipped = shipped_spec(name);
        let spec = ridegen::spec::from_str(std::path::Path::new("car.toml"), &shipped).unwrap();
        // None of them relies on the name rules.
        assert!(ridegen::spec::declares_element_roles(&spec.file), "{name}");
        assert!(ridegen::spec::declares_road_inputs(&spec.file), "{name}");
        assert!(!spec.file.metrics.is_empty(), "{name}");
        let undeclared = spec_fixtures::without_declarations(&shipped);
        assert!(!undeclared.contains("\n[[metrics]]\n") && !undeclared.contains("\nrole = "));
        // The same arithmetic on the same numbers: equal, not merely close.
        let declared = table_of(&shipped);
        assert!(declared.rows.len() >= 9, "{name}: {}", declared.text());
        assert_same_table(&declared, &table_of(&undeclared), name);
    }
}

/// The shipped full car with every name that the name rules read replaced by a neutral one:
/// suspensions `corner XX`, tyres `contact XX`, road heights `h_XX` (no corner suffix); its
/// declared roles, road positions and metrics say the rest.
fn declared_full_car() -> String {
    let mut text = shipped_spec("full_car_8dof_seat");
    assert!(text.contains("role = \"suspension\"") && text.contains("road = {"));
    for corner in ["RL", "RR", "FL", "FR"] {
        text = text
            .replace(
                &format!("suspension {corner}\""),
                &format!("corner {corner}\""),
            )
            .replace(&format!("tyre {corner}\""), &format!("contact {corner}\""))
            .replace(
                &format!("zr_{corner}"),
                &format!("h{}", corner.to_lowercase()),
            );
    }
    text
}

#[test]
fn declared_roles_and_road_positions_give_exactly_the_results_of_the_name_rules() {
    let by_names = table_of(&spec_fixtures::without_declarations(&shipped_spec(
        "full_car_8dof_seat",
    )));
    let declared = declared_full_car();
    assert!(!declared.contains("zr_") && !declared.contains("\"suspension RL\""));
    let by_roles = table_of(&declared);
    assert_eq!(by_names.rows.len(), by_roles.rows.len());
    assert!(by_names.rows.len() > 20, "{}", by_names.text());
    for (named, roled) in by_names.rows.iter().zip(&by_roles.rows) {
        let renamed = named
            .metric
            .replace("suspension ", "corner ")
            .replace("tyre ", "contact ");
        assert_eq!(renamed, roled.metric);
        assert_eq!(named.unit, roled.unit, "{}", named.metric);
        // The same arithmetic on the same numbers (the rear position L1 + L2 is the
        // wheelbase L1 + L2): equal, not merely close.
        assert_eq!(named.values, roled.values, "{}", named.metric);
    }
}

#[test]
fn declared_metrics_reproduce_the_default_rows() {
    let undeclared = spec_fixtures::without_declarations(&shipped_spec("full_car_8dof_seat"));
    let declared_rows = [
        (
            "peak seat heave acceleration",
            "peak_acceleration",
            "z_seat",
        ),
        ("RMS pitch acceleration", "rms_acceleration", "theta"),
        (
            "W_k-weighted RMS seat acceleration",
            "wk_rms_acceleration",
            "z_seat",
        ),
        ("VDV seat (W_k)", "wk_vdv", "z_seat"),
        ("peak travel, suspension FL", "peak_travel", "suspension FL"),
        ("RMS travel, suspension RR", "rms_travel", "suspension RR"),
        ("peak dynamic load, tyre FL", "peak_tyre_load", "tyre FL"),
        (
            "peak dynamic / static load, tyre RR",
            "peak_tyre_load_ratio",
            "tyre RR",
        ),
        ("peak actuator force, f_seat", "peak_control", "f_seat"),
    ];
    let mut text = undeclared.clone();
    for (name, kind, of) in declared_rows {
        text.push_str(&format!(
            "\n[[metrics]]\nname = \"{name}\"\nkind = \"{kind}\"\nof = \"{of}\"\n"
        ));
    }
    let defaults = table_of(&undeclared);
    let declared = table_of(&text);
    let labels: Vec<&str> = declared.rows.iter().map(|r| r.metric.as_str()).collect();
    assert_eq!(labels, declared_rows.map(|(name, _, _)| name));
    for row in &declared.rows {
        let default = defaults.row(&row.metric).unwrap();
        assert_eq!(row.unit, default.unit, "{}", row.metric);
        assert_eq!(row.values, default.values, "{}", row.metric);
    }
}

#[test]
fn declarations_are_checked_with_located_errors() {
    // The appended [[metrics]] are the only ones.
    let shipped = spec_fixtures::without_declarations(&shipped_spec("full_car_8dof_seat"));
    let declared = declared_full_car();
    // (text, where the error points, what it says)
    let metric = |kind: &str, of: &str| {
        format!("{shipped}\n[[metrics]]\nname = \"x\"\nkind = \"{kind}\"\nof = \"{of}\"\n")
    };
    let cases: Vec<(String, &str, &str)> = vec![
        (
            declared.replace("role = \"tyre\"", "role = \"tire\""),
            "\"tire\"",
            "unknown value \"tire\" for `role` in [[springs]] #5; expected one of: \
             \"suspension\", \"tyre\" (did you mean \"tyre\"?)",
        ),
        (
            metric("peak_travel", "suspension XX"),
            "suspension XX",
            "`of = \"suspension XX\"` in [[metrics]] #1 is not a spring or damper `name`",
        ),
        (
            metric("wk_rms_acceleration", "theta"),
            "theta\"\n",
            "the ISO 2631-1 W_k weighting is defined for translational accelerations in m/s², \
             but `theta` is in \"rad\"",
        ),
        (
            metric("peak_tyre_load_ratio", "suspension FL"),
            "suspension FL\"\n",
            "`of = \"suspension FL\"` in [[metrics]] #1 is not a tyre spring",
        ),
        (
            metric("rms_control", "f_sat"),
            "f_sat",
            "is not a control; expected one of: f_RL, f_RR, f_FL, f_FR, f_seat (did you mean \
             `f_seat`?)",
        ),
        (
            declared.replacen(
                "track = \"left\" }\nunit = \"m\"",
                "track = \"left\" }\nunit = \"mm\"",
                1,
            ),
            "{ behind",
            "disturbance `hrl` is declared a road input but its unit is \"mm\"; expected \
             unit = \"m\"",
        ),
        (
            declared.replacen(
                "name = \"contact RL\"\nrole",
                "name = \"contact R1\"\nrole",
                1,
            ),
            "\"tyre\"\ndamping = \"c_t\"\nextension = \"z5\"",
            "has role \"tyre\" but no [[springs]] with role \"tyre\" has its name `contact RL`",
        ),
        (
            format!("{shipped}\n")
                .replace("roll = \"phi\"\n", "roll = \"phi\"\nstep = { zr_XX = 1 }\n"),
            "zr_XX",
            "`zr_XX` in `step` of [simulation] is not a disturbance",
        ),
    ];
    for (text, at, expected) in cases {
        let error = ridegen::spec::from_str(std::path::Path::new("car.toml"), &text)
            .unwrap_err()
            .to_string();
        // The appended [[metrics]] come last; everything else is found first.
        let needle_at = if text.len() > shipped.len() + 20 && text.starts_with(&shipped) {
            text.rfind(at).unwrap()
        } else {
            text.find(at).unwrap()
        };
        let location = format!(
            "car.toml:{}: ",
            spec_fixtures::line_column_at(&text, needle_at)
        );
        assert!(error.starts_with(&location), "{location} vs {error}");
        assert!(error.contains(expected), "{expected}\n  vs {error}");
    }
    // Positions are evaluated with the parameters: behind the front axle and on the vehicle.
    for (behind, expected) in [
        (
            "-L1",
            "evaluates to -1.44 m; expected a distance ≥ 0 behind the front axle",
        ),
        (
            "2*(L1 + L2)",
            "is 4.8 m behind the front axle, beyond the wheelbase (2.4 m)",
        ),
        ("L1 + z_s", "must be an expression in the parameters only"),
    ] {
        let text = declared.replacen("behind = \"L1 + L2\"", &format!("behind = \"{behind}\""), 1);
        let spec = ridegen::spec::from_str(std::path::Path::new("car.toml"), &text).unwrap();
        let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
        let error = ScenarioSettings::from_spec(&spec, &d.model)
            .unwrap_err()
            .to_string();
        let location = format!(
            "car.toml:{}: ",
            spec_fixtures::line_column(&text, &format!("\"{behind}\""))
        );
        assert!(error.starts_with(&location), "{location} vs {error}");
        assert!(error.contains(expected), "{expected}\n  vs {error}");
    }
}

#[test]
fn a_tyre_load_ratio_without_a_static_load_is_refused_at_the_metric() {
    // The quarter car without gravity: its tyre carries nothing at rest.
    let text = spec_fixtures::without_declarations(&shipped_spec("quarter_car"))
        .replace(
            "[[gravity]]\nname = \"body\"\nmass = \"m_s\"\nheight = \"z_s\"\n",
            "",
        )
        .replace(
            "[[gravity]]\nname = \"wheel\"\nmass = \"m_u\"\nheight = \"z_u\"\n",
            "",
        )
        + "\n[[metrics]]\nname = \"grip\"\nkind = \"peak_tyre_load_ratio\"\nof = \"tyre\"\n";
    assert!(!text.contains("\n[[gravity]]"));
    let spec = ridegen::spec::from_str(std::path::Path::new("q.toml"), &text).unwrap();
    let d = ridegen::mechanics::Derivation::from_spec(&spec).unwrap();
    let settings = ScenarioSettings::from_spec(&spec, &d.model).unwrap();
    let sim = run(&d, &settings, &[]).unwrap();
    let error = metrics::evaluate(&d, &sim).unwrap_err().to_string();
    let at = format!(
        "q.toml:{}: ",
        spec_fixtures::line_column_at(&text, text.rfind("tyre\"").unwrap())
    );
    assert!(error.starts_with(&at), "{at} vs {error}");
    assert!(
        error.contains("the static load of tyre `tyre` at the operating point is 0"),
        "{error}"
    );
}

/// A `[[metrics]]` entry's `unit` replaces the unit the spec gives it (a label: the values are
/// the same); an empty one is refused at the key.
#[test]
fn a_metric_s_unit_is_the_spec_s_to_override() {
    let undeclared = spec_fixtures::without_declarations(&shipped_spec("quarter_car"));
    let metric = |unit: &str| {
        format!(
            "{undeclared}\n[[metrics]]\nname = \"travel\"\nkind = \"peak_travel\"\n\
             of = \"suspension\"\n{unit}"
        )
    };
    let given = table_of(&metric(""));
    let labelled = table_of(&metric("unit = \"metre\"\n"));
    assert_eq!(given.rows[0].unit, "m");
    assert_eq!(labelled.rows[0].unit, "metre");
    assert_eq!(given.rows[0].values, labelled.rows[0].values);
    let text = metric("unit = \" \"\n");
    let error = ridegen::spec::from_str(std::path::Path::new("car.toml"), &text)
        .unwrap_err()
        .to_string();
    let at = format!(
        "car.toml:{}: ",
        spec_fixtures::line_column_at(&text, text.rfind("\" \"").unwrap() + 1)
    );
    assert!(error.starts_with(&at), "{at} vs {error}");
    assert!(error.contains("empty `unit` in [[metrics]] #1"), "{error}");
}
