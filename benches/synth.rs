//! Speed of the H∞ syntheses on the paper's 8-DOF car (16 states, 5 actuators, 8 sensors):
//! the realizable state-feedback LMI (bounded-real LMI with the spec's gain bound and decay
//! rate) and the realizable full-order output feedback (elimination form, explicit controller),
//! each including the scaling, the solve, the reconstruction and the independent verification;
//! and the paper's Theorems 1 and 2. Reference point (the issue): CVXPY with Clarabel from
//! Python takes about 0.1 s for the state-feedback and about 1 s for the output-feedback LMI.
//!
//! The figures, beside CVXPY's for the same LMIs (`benches/cvxpy_reference.py` states them
//! the usual way), are in the README, "Speed".
//!
//! The realizable state feedback has D₁₁ = 0 and solves the two-block LMI in γ² (29×29; the
//! noise channels drop out) with γ in units of the open-loop norm, which takes Clarabel far
//! fewer iterations than γ in its own units. The output feedback solves the elimination form
//! (two projected LMIs of side 28 in X and Y and the 32×32 coupling, instead of one 57×57
//! LMI), whose iterations are several times cheaper. Each iteration is dominated by
//! Clarabel's dense factorization of the PSD cones' blocks in its KKT system and by its
//! iterative refinement.

/// The allocator of the `ridegen` binary (src/main.rs), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use ridegen::control::{
    OutputFeedbackOptions, StateFeedbackOptions, hinf_output_feedback_lmi, hinf_state_feedback_lmi,
    paper_output_feedback, paper_state_feedback,
};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::{Formulation, generalized_plant, synthesize, synthesize_all};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    // As the binary does (ridegen::cli::main): with mimalloc, huge pages made the kernel zero
    // fresh 2 MiB pages at every LMI iteration.
    ridegen::cli::without_transparent_huge_pages();
    let spec = ridegen::spec::load(Path::new("specs/full_car_8dof_seat.toml")).expect("spec");
    let d = Derivation::from_spec(&spec).expect("derivation");
    let realizable = generalized_plant(&d, Formulation::Realizable, &d.synthesis).expect("plant");
    let paper = generalized_plant(&d, Formulation::Paper, &d.synthesis).expect("plant");
    let sf = StateFeedbackOptions {
        gain_bound: d.synthesis.gain_bound,
        decay_rate: d.synthesis.decay_rate,
        ..StateFeedbackOptions::default()
    };
    let of = OutputFeedbackOptions {
        decay_rate: d.synthesis.decay_rate,
        ..OutputFeedbackOptions::default()
    };
    let mut paper_sf = StateFeedbackOptions::default();
    paper_sf.solver.accept_almost_solved = true;
    let mut paper_of = OutputFeedbackOptions::default();
    paper_of.solver.accept_almost_solved = true;

    let mut group = c.benchmark_group("synth full_car_8dof_seat");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("realizable state feedback", |b| {
        b.iter(|| hinf_state_feedback_lmi(black_box(realizable.plant.plant()), &sf).unwrap())
    });
    group.bench_function("realizable state feedback, no bound, no decay", |b| {
        b.iter(|| {
            hinf_state_feedback_lmi(
                black_box(realizable.plant.plant()),
                &StateFeedbackOptions::default(),
            )
            .unwrap()
        })
    });
    group.bench_function("paper Theorem 1", |b| {
        b.iter(|| paper_state_feedback(black_box(paper.plant.plant()), &paper_sf).unwrap())
    });
    group.bench_function("paper Theorem 2", |b| {
        b.iter(|| paper_output_feedback(black_box(&paper.plant), &paper_of).unwrap())
    });
    group.bench_function("realizable output feedback", |b| {
        b.iter(|| hinf_output_feedback_lmi(black_box(&realizable.plant), &of).unwrap())
    });
    // What `ridegen synth SPEC` does: both designs (side by side), their norms and notes.
    group.bench_function("realizable synthesis, both designs", |b| {
        b.iter(|| synthesize(black_box(&d), Formulation::Realizable).unwrap())
    });
    // What `ridegen build` solves in its synthesis step: both formulations side by side. The
    // paper's Theorem 2 with its back-off solves is the critical path (README, "Speed").
    group.bench_function("build's synthesis step, both formulations", |b| {
        b.iter(|| {
            synthesize_all(
                black_box(&d),
                &[Formulation::Realizable, Formulation::Paper],
            )
        })
    });
    group.finish();
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = synthesis;
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(synthesis);
