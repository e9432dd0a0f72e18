//! Start-up: whole `ridegen` processes that solve no LMI, as a user runs them (README,
//! "Speed"; the goal is 1000× a SymPy script of the same derivation, ≈ 2.7 ms): `--version`
//! (loading, the libraries' constructors, argument parsing), `derive` of the 8-DOF car with
//! its report on stdout, and the same with `--json FILE`. Besides criterion's wall-clock
//! figures it prints each command's median CPU time (user + system) over many runs, from the
//! children's resource usage, which the load of a shared machine changes much less.
//!
//! `RIDEGEN_BIN=path cargo bench --bench startup` measures another `ridegen` binary the same
//! way (for before/after figures); by default, this package's.

use criterion::{Criterion, criterion_group, criterion_main};
use std::process::{Command, Stdio};
use std::time::Duration;

#[path = "support/process.rs"]
mod process;
use process::{children_cpu, ridegen_binary};

/// Runs for the CPU-time medians.
const CPU_RUNS: usize = 200;

fn benches(c: &mut Criterion) {
    let binary = ridegen_binary();
    let out = tempfile::tempdir().expect("temporary folder");
    let json = out.path().join("model.json");
    let spec = "specs/full_car_8dof_seat.toml";
    let json_arg = json.to_str().expect("a UTF-8 temporary path");
    let commands: [(&str, Vec<&str>); 3] = [
        ("--version", vec!["--version"]),
        ("derive", vec!["derive", spec]),
        ("derive --json", vec!["derive", spec, "--json", json_arg]),
    ];
    let run = |args: &[&str]| {
        let status = Command::new(&binary)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("ridegen runs");
        assert!(status.success(), "ridegen {args:?} failed: {status}");
    };
    let mut group = c.benchmark_group("whole process");
    group.sample_size(100);
    group.measurement_time(Duration::from_secs(5));
    for (name, args) in &commands {
        group.bench_function(*name, |b| b.iter(|| run(args)));
    }
    group.finish();
    for (name, args) in &commands {
        let mut cpu: Vec<Duration> = (0..CPU_RUNS)
            .map(|_| {
                let (user0, system0) = children_cpu();
                run(args);
                let (user, system) = children_cpu();
                (user - user0) + (system - system0)
            })
            .collect();
        cpu.sort();
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        println!(
            "{name}: CPU per process over {CPU_RUNS} runs: median {:.2} ms, quartiles {:.2}–{:.2} ms ({})",
            ms(cpu[CPU_RUNS / 2]),
            ms(cpu[CPU_RUNS / 4]),
            ms(cpu[3 * CPU_RUNS / 4]),
            binary.display()
        );
    }
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = startup;
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(startup);
