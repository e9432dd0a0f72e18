//! Speed of the whole derivation, spec text → state space: the paper's 8-DOF car and N-mass
//! spring–damper chains (specs generated here). Targets: < 1 ms for the car, < 50 ms for
//! N = 128, cost close to linear in the number of energy terms.

/// The allocator of the `ridegen` binary (src/main.rs), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ridegen::mechanics::Derivation;
use std::hint::black_box;
use std::path::Path;

/// A chain of `n` masses joined by springs and dampers, the first one tied to a road input, an
/// actuator between each pair, and gravity on every mass.
pub fn chain_spec(n: usize) -> String {
    let mut s = String::from(
        "[model]\nname = \"chain\"\n[parameters]\nm = { value = 1.0 }\nk = { value = 1000.0 }\nc = { value = 10.0 }\ng = { value = 9.81 }\n",
    );
    for i in 1..=n {
        s += &format!("[[coordinates]]\nname = \"x{i}\"\n");
    }
    s += "[[disturbances]]\nname = \"r\"\n";
    for i in 1..n {
        s += &format!("[[controls]]\nname = \"u{i}\"\n");
    }
    for i in 1..=n {
        let below = if i == 1 {
            "r".to_string()
        } else {
            format!("x{}", i - 1)
        };
        s += &format!("[[masses]]\nmass = \"m\"\nposition = \"x{i}\"\n");
        s += &format!("[[gravity]]\nmass = \"m\"\nheight = \"x{i}\"\n");
        s += &format!("[[springs]]\nstiffness = \"k\"\nextension = \"x{i} - {below}\"\n");
        s += &format!("[[dampers]]\ndamping = \"c\"\nextension = \"x{i} - {below}\"\n");
        if i > 1 {
            s += &format!(
                "[[actuators]]\nforce = \"u{}\"\nalong = \"x{i} - x{}\"\n",
                i - 1,
                i - 1
            );
        }
    }
    s += &format!("[[performance_outputs]]\nname = \"top_acc\"\nexpr = \"der(x{n}, 2)\"\n");
    s
}

fn derive(text: &str) -> Derivation {
    let spec = ridegen::spec::from_str(Path::new("bench.toml"), text).expect("valid spec");
    Derivation::from_spec(&spec).expect("derivable")
}

fn benches(c: &mut Criterion) {
    let car = std::fs::read_to_string("specs/full_car_8dof_seat.toml").expect("spec file");
    c.bench_function("derive full_car_8dof_seat", |b| {
        b.iter(|| derive(black_box(&car)))
    });
    let mut group = c.benchmark_group("derive chain");
    group.sample_size(20);
    for n in [8, 16, 32, 64, 128] {
        let text = chain_spec(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &text, |b, text| {
            b.iter(|| derive(black_box(text)))
        });
    }
    group.finish();
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = derivation;
    config = Criterion::default().without_plots();
    targets = benches
}
criterion_main!(derivation);
