//! Speed of the H∞ syntheses on the paper's 8-DOF car (16 states, 5 actuators, 8 sensors):
//! the realizable state-feedback LMI (bounded-real LMI with the spec's gain bound and decay
//! rate) and the realizable full-order output-feedback LMI (Scherer/Gahinet–Apkarian), each
//! including the scaling, the solve, the reconstruction and the independent verification; and
//! the paper's Theorems 1 and 2. Reference point (the issue): CVXPY with Clarabel from Python
//! takes about 0.1 s for the state-feedback and about 1 s for the output-feedback LMI.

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
