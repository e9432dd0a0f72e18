//! Simulation: two independent integrators agree, the nonlinear path matches the linear one on
//! linear specs, and the metrics on the paper's speed breaker are what the physics says.

mod common;

use common::{derive, output_feedback, state_feedback};
use ridegen::sim::closed_loop::ClosedLoop;
use ridegen::sim::metrics::{self, MetricsTable};
use ridegen::sim::nonlinear::NonlinearPlant;
use ridegen::sim::response::{Method, road_input, simulate};
use ridegen::sim::{ScenarioSettings, run};

fn max_difference(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    (a - b).amax()
}

#[test]
fn exact_discretization_and_rk4_agree_on_the_8dof_car() {
    let d = derive("full_car_8dof_seat.toml");
    let settings = ScenarioSettings {
        duration: Some(1.0),
        time_step: 2.5e-4,
        wheelbase: Some(2.4),
        ..ScenarioSettings::default()
    };
    let sim = run(&d, &settings, &[]).unwrap();
    let w = road_input(&sim.road, &sim.mapping, &sim.grid);
    for controller in [None, Some(state_feedback(&d)), Some(output_feedback(&d))] {
        let lti = ClosedLoop::new(&d.state_space, controller.as_ref()).unwrap();
        let exact = simulate(&lti, &w, &sim.grid, Method::Exact).unwrap();
        let rk4 = simulate(&lti, &w, &sim.grid, Method::Rk4).unwrap();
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
        let d = derive(spec);
        let settings = ScenarioSettings {
            duration: Some(0.6),
            time_step: 2.5e-4,
            wheelbase,
            ..ScenarioSettings::default()
        };
        let sim = run(&d, &settings, &[]).unwrap();
        let w = road_input(&sim.road, &sim.mapping, &sim.grid);
        let plant = NonlinearPlant::new(&d).unwrap();
        let includes_rates = d.state_space.includes_rates;
        for controller in [None, Some(state_feedback(&d)), Some(output_feedback(&d))] {
            let lti = ClosedLoop::new(&d.state_space, controller.as_ref()).unwrap();
            let linear = simulate(&lti, &w, &sim.grid, Method::Exact).unwrap();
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
    let d = derive("full_car_8dof_seat.toml");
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
    let seat = passive.seat_acceleration.unwrap();
    assert!(seat.peak > 1.0 && seat.peak < 100.0, "{seat:?}");
    assert!(passive.roll_acceleration.unwrap().peak > 0.0);
    assert_eq!(passive.suspension_travel.len(), 4);
    assert_eq!(passive.tyre_load.len(), 4);
    assert!(passive.actuator_force.iter().all(|(_, f)| *f == 0.0));
    assert!(passive.tyre_load.iter().all(|t| t.static_load > 0.0));
    let table = MetricsTable::new(&m);
    assert_eq!(table.loops, ["passive", "LQR", "observer"]);
    let rms = table.row("RMS seat heave acceleration").unwrap();
    assert!(rms.relative_to_passive[1].unwrap() < 0.0, "{rms:?}");
    assert!(table.text().contains("W_k-weighted RMS seat acceleration"));
}

#[test]
fn random_road_and_sweep_scenarios_run_and_are_reproducible() {
    let d = derive("quarter_car.toml");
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
