//! Speed of the robust and constrained state feedback (`[synthesis.robust]`,
//! `src/control/robust.rs`): the whole design of a spec (vertices re-derived, the two LMI
//! solves, the verification at every vertex, inside the box and on the bump) for the quarter
//! car of `specs/` (2 corners × 2 fault modes, travel and force limits; also with the travel
//! at 0.2 m and `limits_proof = "per_vertex"`), and the LMI solves
//! alone for the 8-DOF car's load box (sprung mass −10 % … +25 %, seat 60 … 120 kg: 4
//! corners re-derived from the spec, the spec's gain bound and decay rate, no limits).
//!
//! Measured figures are in README "Speed" with the machine they come from.

/// The allocator of the `ridegen` binary (src/main.rs), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use ridegen::control::{RobustOptions, Vertex, robust_state_feedback};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::derive_with_parameters;
use ridegen::synthesis::{Formulation, generalized_plant, robust_design};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    let quarter = ridegen::spec::load(Path::new("specs/quarter_car.toml")).expect("spec");
    let qd = Derivation::from_spec(&quarter).expect("derivation");
    let mut group = c.benchmark_group("robust");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function("quarter car, [synthesis.robust] of specs/", |b| {
        b.iter(|| robust_design(black_box(&quarter), black_box(&qd)).expect("design"))
    });
    // The same with the travel at 0.2 m, which one Lyapunov matrix proves only raised by
    // 1.13: `limits_proof = "per_vertex"` (phase 1, the design at the raised limits, the
    // declared ones checked at every vertex and inside the box).
    let text = std::fs::read_to_string("specs/quarter_car.toml")
        .expect("spec")
        .replacen("limit = 0.25", "limit = 0.2", 1)
        .replacen(
            "energy_from = \"bump\"",
            "energy_from = \"bump\"\nlimits_proof = \"per_vertex\"",
            1,
        );
    let per_vertex =
        ridegen::spec::from_str(Path::new("specs/quarter_car.toml"), &text).expect("spec");
    let pd = Derivation::from_spec(&per_vertex).expect("derivation");
    group.bench_function("quarter car, travel 0.2 m, limits per vertex", |b| {
        b.iter(|| robust_design(black_box(&per_vertex), black_box(&pd)).expect("design"))
    });

    let car = ridegen::spec::load(Path::new("specs/full_car_8dof_seat.toml")).expect("spec");
    let d = Derivation::from_spec(&car).expect("derivation");
    let vertices: Vec<Vertex> = [
        (1260.0, 60.0),
        (1260.0, 120.0),
        (1750.0, 60.0),
        (1750.0, 120.0),
    ]
    .iter()
    .map(|&(m_s, m_seat)| {
        let values = [("m_s".to_string(), m_s), ("m_seat".to_string(), m_seat)];
        let corner = derive_with_parameters(&car, &d, &values).expect("corner");
        let plant =
            generalized_plant(&corner, Formulation::Realizable, &corner.synthesis).expect("plant");
        let p = plant.plant.plant();
        let road = plant.road_disturbances;
        Vertex {
            name: format!("m_s = {m_s}, m_seat = {m_seat}"),
            plant: ridegen::control::GeneralizedPlant::new(
                p.a().clone(),
                p.b1().columns(0, road).into_owned(),
                p.b2().clone(),
                p.c1().clone(),
                p.d11().columns(0, road).into_owned(),
                p.d12().clone(),
            )
            .expect("plant"),
            peaks: vec![],
        }
    })
    .collect();
    let opts = RobustOptions {
        decay_rate: d.synthesis.decay_rate,
        gain_bound: d.synthesis.gain_bound,
        ..RobustOptions::default()
    };
    group.bench_function("8-DOF car, load box (4 corners)", |b| {
        b.iter(|| robust_state_feedback(black_box(&vertices), black_box(&opts)).expect("design"))
    });
    group.finish();
}

criterion_group! {
    name = robust;
    // No plots: the machines these run on have no fonts for criterion's plotters backend.
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(robust);
