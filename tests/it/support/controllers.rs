//! Test controllers computed here, independent of the H∞ synthesis: an LQR state feedback
//! (CARE) and an observer-based output feedback (LQR gain + Kalman-like observer by the dual
//! CARE). They only exercise the simulation and report layers.
#![allow(dead_code)]

use nalgebra::DMatrix;
use ridegen::control::{Controller, care};
use ridegen::mechanics::Derivation;
use std::sync::Mutex;

/// The LQR gain u = K x minimising ∫ (xᵀQx + 2xᵀNu + uᵀRu) for ẋ = Ax + Bu, by the CARE of
/// the cross term's completed square.
pub fn lqr_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    cross: &DMatrix<f64>,
) -> DMatrix<f64> {
    let r_inv = r.clone().try_inverse().expect("R is invertible");
    let a_bar = a - b * &r_inv * cross.transpose();
    let q_bar = q - cross * &r_inv * cross.transpose();
    let g = b * &r_inv * b.transpose();
    let x = care(&a_bar, &g, &q_bar).unwrap().x;
    -(&r_inv * (b.transpose() * x + cross.transpose()))
}

/// LQR on the model's performance outputs: minimise ∫ (q·zᵀz + r·uᵀu + ε xᵀx) with
/// z = C_z x + D_zu u (accelerations have feedthrough of u, hence the cross term N = q C_zᵀ D_zu).
pub fn lqr(d: &Derivation, q: f64, r: f64) -> DMatrix<f64> {
    let ss = &d.state_space;
    let n = ss.a.nrows();
    let nu = ss.b.ncols();
    let (cz, dzu) = (&ss.performance.c, &ss.performance.d_u);
    let weight = cz.transpose() * cz * q + DMatrix::identity(n, n) * 1e-3;
    let cross = cz.transpose() * dzu * q;
    let r_full = dzu.transpose() * dzu * q + DMatrix::identity(nu, nu) * r;
    lqr_gain(&ss.a, &ss.b, &weight, &r_full, &cross)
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

/// Observer-based output feedback: x̂̇ = A x̂ + B u + L (y − C_y x̂ − D_yu u), u = K x̂, with the
/// observer gain L = P C_yᵀ / v of the dual CARE for process noise q·I and measurement noise v·I.
pub fn observer_controller(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    cy: &DMatrix<f64>,
    dyu: &DMatrix<f64>,
    k: &DMatrix<f64>,
    (q, v): (f64, f64),
) -> Controller {
    let n = a.nrows();
    let g = cy.transpose() * cy / v;
    let p = care(&a.transpose(), &g, &(DMatrix::identity(n, n) * q))
        .unwrap()
        .x;
    let l = &p * cy.transpose() / v;
    Controller::OutputFeedback {
        ac: a + b * k - &l * (cy + dyu * k),
        bc: l,
        cc: k.clone(),
        dc: DMatrix::zeros(k.nrows(), cy.nrows()),
    }
}

/// The observer-based output feedback around [`state_feedback`]'s gain.
pub fn output_feedback(d: &Derivation) -> Controller {
    let ss = &d.state_space;
    let k = cached_lqr(d);
    observer_controller(
        &ss.a,
        &ss.b,
        &ss.measured.c,
        &ss.measured.d_u,
        &k,
        (1e-2, 1e-6),
    )
}
