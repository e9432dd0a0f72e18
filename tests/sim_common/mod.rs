//! Test controllers computed here, independent of the H∞ synthesis: an LQR state feedback
//! (CARE) and an observer-based output feedback (LQR gain + Kalman-like observer by the dual
//! CARE). They only exercise the simulation and report layers.
#![allow(dead_code)]

use nalgebra::DMatrix;
use ridegen::control::{Controller, care};
use ridegen::mechanics::Derivation;
use std::path::Path;
use std::sync::Mutex;

/// Loads and derives a spec of `specs/`.
pub fn derive(name: &str) -> Derivation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name);
    let spec = ridegen::spec::load(&path).unwrap();
    Derivation::from_spec(&spec).unwrap()
}

/// LQR: minimise ∫ (q·zᵀz + r·uᵀu + ε xᵀx) with z = C_z x + D_zu u the performance outputs
/// (accelerations have feedthrough of u, hence the cross term N = q C_zᵀ D_zu).
pub fn lqr(d: &Derivation, q: f64, r: f64) -> DMatrix<f64> {
    let ss = &d.state_space;
    let n = ss.a.nrows();
    let nu = ss.b.ncols();
    let (cz, dzu) = (&ss.performance.c, &ss.performance.d_u);
    let weight = cz.transpose() * cz * q + DMatrix::identity(n, n) * 1e-3;
    let cross = cz.transpose() * dzu * q;
    let r_full = dzu.transpose() * dzu * q + DMatrix::identity(nu, nu) * r;
    let r_inv = r_full.clone().try_inverse().unwrap();
    let a_bar = &ss.a - &ss.b * &r_inv * cross.transpose();
    let q_bar = &weight - &cross * &r_inv * cross.transpose();
    let g = &ss.b * &r_inv * ss.b.transpose();
    let x = care(&a_bar, &g, &q_bar).unwrap().x;
    -(&r_inv * (ss.b.transpose() * x + cross.transpose()))
}

/// The LQR gain of a derivation, computed once per model name (tests share it).
fn cached_lqr(d: &Derivation) -> DMatrix<f64> {
    static CACHE: Mutex<Vec<(String, DMatrix<f64>)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap();
    if let Some((_, k)) = cache.iter().find(|(name, _)| *name == d.model.name) {
        return k.clone();
    }
    let k = lqr(d, 1.0, 1e-7);
    cache.push((d.model.name.clone(), k.clone()));
    k
}

/// State feedback by LQR.
pub fn state_feedback(d: &Derivation) -> Controller {
    Controller::StateFeedback { k: cached_lqr(d) }
}

/// Observer-based output feedback: x̂̇ = A x̂ + B u + L (y − C_y x̂ − D_yu u), u = K x̂.
pub fn output_feedback(d: &Derivation) -> Controller {
    let ss = &d.state_space;
    let n = ss.a.nrows();
    let k = cached_lqr(d);
    let cy = &ss.measured.c;
    let v = 1e-6;
    let g = cy.transpose() * cy / v;
    let p = care(&ss.a.transpose(), &g, &(DMatrix::identity(n, n) * 1e-2))
        .unwrap()
        .x;
    let l = &p * cy.transpose() / v;
    let ac = &ss.a + &ss.b * &k - &l * cy - &l * &ss.measured.d_u * &k;
    Controller::OutputFeedback {
        ac,
        bc: l,
        cc: k,
        dc: DMatrix::zeros(ss.b.ncols(), cy.nrows()),
    }
}
