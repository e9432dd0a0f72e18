//! RK4 steps per second of the generated C closed loop (state feedback, the paper's 8-DOF
//! car), next to the same loop in the library ([`ridegen::sim::ClosedLoop`] stepped by
//! [`ridegen::sim::Rk4`]). Target: at
//! least 10⁶ steps/s on one core for the generated code, with the structural zeros of A and B
//! skipped.
//!
//! The bench generates the C for the 8-DOF spec with an LQR gain (the H∞ synthesis is not
//! needed to measure the loop), compiles it with `gcc -O2 -shared` (or `$CC`) into a shared
//! object in the target folder and loads it with `dlopen`.

/// The allocator of the `ridegen` binary (src/main.rs), so that the figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use ridegen::codegen::{self, Controllers, GenerateOptions};
use ridegen::control::{Controller, care};
use ridegen::mechanics::Derivation;
use ridegen::sim::{ClosedLoop, Rk4};
use std::ffi::{CString, c_char, c_int, c_void};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

unsafe extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
}

const RTLD_NOW: c_int = 2;
const STEP: f64 = 1e-3;

type DefaultParams = unsafe extern "C" fn(*mut f64);
type ModelInit = unsafe extern "C" fn(*mut f64, *const f64);
type Rk4Step = unsafe extern "C" fn(*const f64, *mut f64, *const f64, f64);

fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let r = 1e-6;
    let x = care(
        a,
        &(b * b.transpose() / r),
        &DMatrix::identity(a.nrows(), a.nrows()),
    )
    .expect("LQR Riccati equation")
    .x;
    -(b.transpose() * x) / r
}

/// Generates and compiles the C; returns the shared object.
fn build(derivation: &Derivation, controller: &Controller, dir: &Path) -> PathBuf {
    let controllers = Controllers {
        state_feedback: Some(controller),
        ..Controllers::default()
    };
    let options = GenerateOptions::new("specs/full_car_8dof_seat.toml", "bench");
    let files = codegen::generate(derivation, &controllers, &options).expect("generate");
    codegen::update_dir(dir, &files, &derivation.model.name).expect("write");
    let library = dir.join("libfull_car_8dof_seat.so");
    let status = std::process::Command::new(std::env::var("CC").unwrap_or_else(|_| "gcc".into()))
        .args(["-std=c99", "-O2", "-shared", "-fPIC", "-o"])
        .arg(&library)
        .arg(dir.join("c/full_car_8dof_seat.c"))
        .arg("-lm")
        .status()
        .expect("gcc");
    assert!(status.success(), "gcc failed");
    library
}

fn symbol<T: Copy>(handle: *mut c_void, name: &str) -> T {
    let name = CString::new(name).unwrap();
    // SAFETY: `handle` is a loaded library and the symbol has the C signature T stands for.
    let pointer = unsafe { dlsym(handle, name.as_ptr()) };
    assert!(!pointer.is_null(), "missing symbol {name:?}");
    assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
    // SAFETY: T is a function pointer type of the right signature (checked size above).
    unsafe { std::mem::transmute_copy(&pointer) }
}

fn bench(c: &mut Criterion) {
    let spec = ridegen::spec::load(Path::new("specs/full_car_8dof_seat.toml")).unwrap();
    let derivation = Derivation::from_spec(&spec).unwrap();
    let ss = &derivation.state_space;
    let k = lqr(&ss.a, &ss.b);
    let controller = Controller::StateFeedback { k };
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let dir = Path::new(&target).join("bench-codegen");
    let library = build(&derivation, &controller, &dir);
    let path = CString::new(library.to_str().unwrap()).unwrap();
    // SAFETY: loading a library we just compiled from generated C.
    let handle = unsafe { dlopen(path.as_ptr(), RTLD_NOW) };
    assert!(!handle.is_null(), "dlopen {}", library.display());
    let default_params: DefaultParams = symbol(handle, "full_car_8dof_seat_default_params");
    let model_init: ModelInit = symbol(handle, "full_car_8dof_seat_model_init");
    let step: Rk4Step = symbol(handle, "full_car_8dof_seat_sf_rk4_step");

    let (nx, nu) = (ss.a.nrows(), ss.b.ncols());
    let plan = codegen::Plan::new(&derivation, &Controllers::default(), None).unwrap();
    let nd = plan.disturbances.len();
    let ny = plan.measured.len();
    // Both structs hold doubles only: the parameters, and A, B, E, Cy, Dyu, Dyw.
    let mut params = vec![0.0; plan.parameters.len()];
    let mut model = vec![0.0; nx * nx + nx * nu + nx * nd + ny * nx + ny * nu + ny * nd];
    // SAFETY: buffers of the struct sizes, functions of the generated signatures.
    unsafe {
        default_params(params.as_mut_ptr());
        model_init(model.as_mut_ptr(), params.as_ptr());
    }
    // A constant road keeps the state away from zero (no subnormals).
    let d: Vec<f64> = (0..nd)
        .map(|i| if i < nd / 2 { 0.01 } else { 0.0 })
        .collect();

    let mut group = c.benchmark_group("closed_loop_rk4_step_8dof");
    group.throughput(Throughput::Elements(1));
    group.measurement_time(Duration::from_secs(3));
    group.warm_up_time(Duration::from_secs(1));
    let mut x = vec![0.01; nx];
    group.bench_function("generated_c", |b| {
        // SAFETY: as above; x and d have NX and ND entries.
        b.iter(|| unsafe { step(model.as_ptr(), black_box(x.as_mut_ptr()), d.as_ptr(), STEP) })
    });

    // The library's plant with E padded to the generated code's columns of w.
    let mut plant = ss.clone();
    plant.e = DMatrix::zeros(nx, nd);
    plant.e.columns_mut(0, ss.e.ncols()).copy_from(&ss.e);
    let closed_loop = ClosedLoop::new(&plant, Some(&controller)).unwrap();
    let mut rk4 = Rk4::new(closed_loop.states());
    let (mut xi, w) = (DVector::from_element(nx, 0.01), DVector::from_vec(d));
    group.bench_function("library", |b| {
        b.iter(|| closed_loop.rk4_step(&mut rk4, black_box(&mut xi), &w, STEP))
    });
    group.finish();
}

// No plots: the machine has no system fonts for criterion's plotters backend.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
