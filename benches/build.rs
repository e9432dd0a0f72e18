//! The whole `ridegen build specs/full_car_8dof_seat.toml --out DIR` process, as a user runs
//! it (README, "Speed"; the goal is 2 s on a 2-core machine): derivation, audit, the
//! realizable and the paper's syntheses with their verification, simulation, code generation
//! and the report with its figures, into a folder that already holds an earlier build (as
//! when rebuilding). Besides criterion's wall-clock figures it prints the CPU time (user and
//! system) per build, from the children's resource usage: on a machine shared with other jobs
//! the wall clock depends on their load, the CPU time much less.
//!
//! `RIDEGEN_BIN=path cargo bench --bench build` measures another `ridegen` binary the same
//! way (for before/after figures); by default, this package's.

use criterion::{Criterion, criterion_group, criterion_main};
use std::process::{Command, Stdio};
use std::time::Duration;

#[path = "support/process.rs"]
mod process;
use process::{children_cpu, ridegen_binary};

fn benches(c: &mut Criterion) {
    let binary = ridegen_binary();
    let out = tempfile::tempdir().expect("temporary folder");
    let build = || {
        let status = Command::new(&binary)
            .args(["build", "specs/full_car_8dof_seat.toml", "--out"])
            .arg(out.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("ridegen runs");
        assert!(status.success(), "ridegen build failed: {status}");
    };
    let mut group = c.benchmark_group("build full_car_8dof_seat");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(40));
    let (user0, sys0) = children_cpu();
    let mut runs = 0u32;
    group.bench_function("whole ridegen build process", |b| {
        b.iter(|| {
            build();
            runs += 1;
        })
    });
    group.finish();
    let (user, sys) = children_cpu();
    let per_run = |d: Duration| d.as_secs_f64() / f64::from(runs.max(1));
    println!(
        "CPU per build over {runs} runs: user {:.2} s, system {:.2} s ({})",
        per_run(user - user0),
        per_run(sys - sys0),
        binary.display()
    );
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = build;
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(build);
