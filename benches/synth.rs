//! Speed of the H∞ syntheses on the paper's 8-DOF car (16 states, 5 actuators, 8 sensors):
//! the realizable state-feedback LMI (bounded-real LMI with the spec's gain bound and decay
//! rate) and the realizable full-order output-feedback LMI (Scherer/Gahinet–Apkarian), each
//! including the scaling, the solve, the reconstruction and the independent verification; and
//! the paper's Theorems 1 and 2. Reference point (the issue): CVXPY with Clarabel from Python
//! takes about 0.1 s for the state-feedback and about 1 s for the output-feedback LMI.
//!
//! Measured (criterion medians, one solver thread, a 2-core machine shared with other jobs,
//! load average about 1):
//!
//! | design                                              | time    |
//! |-----------------------------------------------------|---------|
//! | realizable state feedback (‖K‖₂ ≤ 1e5, Re λ ≤ −0.5) | 0.28 s  |
//! | realizable state feedback, no bound, no decay rate  | 0.16 s  |
//! | paper Theorem 1                                     | 0.13 s  |
//! | paper Theorem 2 (including its back-off solves)     | 4.2 s   |
//! | realizable output feedback (Re λ ≤ −0.5)            | 5.9 s   |
//!
//! The realizable state feedback has D₁₁ = 0 and solves the two-block LMI in γ² (29×29; the
//! noise channels drop out), 18 iterations. The realizable problems are larger than the
//! paper's (w: 4 roads + 8 noise channels, z: 8 outputs + 5 efforts): the output-feedback LMI
//! is 57×57, so every interior-point
//! iteration factors a dense 1653-row block of the KKT system (≈ 0.15 s). The reference figures
//! are not beaten; the way to do so is the elimination form of the output-feedback LMI (two
//! projected LMIs of side 36 and 33 in X and Y only) with explicit controller formulas.

/// The allocator of the `ridegen` binary (src/main.rs), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, criterion_group, criterion_main};
use ridegen::control::{
    Formulation, OutputFeedbackOptions, SynthesisOptions, generalized_plant,
    hinf_output_feedback_lmi, hinf_state_feedback_lmi, paper_output_feedback, paper_state_feedback,
};
use ridegen::mechanics::Derivation;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    let spec = ridegen::spec::load(Path::new("specs/full_car_8dof_seat.toml")).expect("spec");
    let d = Derivation::from_spec(&spec).expect("derivation");
    let realizable = generalized_plant(&d, Formulation::Realizable, &d.synthesis).expect("plant");
    let paper = generalized_plant(&d, Formulation::Paper, &d.synthesis).expect("plant");
    let sf = SynthesisOptions {
        gain_bound: d.synthesis.gain_bound,
        decay_rate: d.synthesis.decay_rate,
        ..SynthesisOptions::default()
    };
    let of = OutputFeedbackOptions {
        decay_rate: d.synthesis.decay_rate,
        ..OutputFeedbackOptions::default()
    };
    let mut paper_sf = SynthesisOptions::default();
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
                &SynthesisOptions::default(),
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
    group.finish();
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = synthesis;
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(synthesis);
