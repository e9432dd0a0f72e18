//! The robust state feedback (`ridegen::control::robust_state_feedback`) on the 8-DOF car of
//! `specs/`: one gain for the corners of a load box (sprung mass −10 % … +25 %, seat 60 … 120
//! kg), each corner re-derived from the spec, verified at every corner and inside the box.

use ridegen::control::{RobustOptions, Vertex, hinf_norm, robust_state_feedback};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::{Formulation, generalized_plant};
use std::path::Path;

mod common;
use common::with_parameter;

const SPEC: &str = "specs/full_car_8dof_seat.toml";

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
    println!(
        "γ = {} (γ* = {}), ‖K‖₂ = {}",
        d.gamma, d.gamma_reached, d.gain_norm
    );
    for v in &d.vertices {
        println!(
            "{}: ‖T‖∞ = {}, max Re λ = {}",
            v.name, v.closed_loop_norm, v.max_real
        );
        assert!(v.closed_loop_norm <= d.gamma && v.max_real < -0.5);
    }
    // Inside the box: the nominal car and a point between the corners.
    for (ms, mseat) in [(m_s, m_seat), (1.1 * m_s, 100.0)] {
        let cl = plant_at(ms, mseat).closed_loop(&d.k).unwrap();
        let norm = hinf_norm(&cl).unwrap().value;
        println!("inside m_s = {ms}, m_seat = {mseat}: {norm}");
        assert!(
            norm <= d.gamma,
            "m_s = {ms}, m_seat = {mseat}: {norm} > {}",
            d.gamma
        );
    }
}
