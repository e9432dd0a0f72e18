//! Frequency response from the road heights to chosen accelerations of a closed loop, and its
//! largest singular value over frequency.
//!
//! With ξ̇ = A_cl ξ + B_cl w, q̈ = H ξ + J w and w = d (or w = [d; ḋ] when the model takes the
//! road rates, so that ḋ = s d):
//!
//! ```text
//! G(s) = H_o (sI − A_cl)⁻¹ (B_d + s B_ḋ) + J_d + s J_ḋ,
//! ```
//!
//! with H_o, J_o the rows of the selected coordinates. σ_max(G(j2πf)) is the worst-case gain
//! over all directions of the road input (all wheels independent) at frequency f.

use super::SimError;
use super::closed_loop::ClosedLoop;
use nalgebra::{Complex, DMatrix};

/// `count` log-spaced frequencies from `low` to `high` (Hz).
pub(crate) fn log_frequencies(low: f64, high: f64, count: usize) -> Vec<f64> {
    if count < 2 {
        return vec![low];
    }
    let ratio = (high / low).ln() / (count - 1) as f64;
    (0..count).map(|i| low * (ratio * i as f64).exp()).collect()
}

/// σ_max of the road → acceleration response of `coordinates` at each frequency (Hz).
pub fn singular_values(
    lti: &ClosedLoop,
    coordinates: &[usize],
    includes_rates: bool,
    frequencies: &[f64],
) -> Result<Vec<f64>, SimError> {
    let n = lti.states();
    let nw = lti.b.ncols();
    let nd = if includes_rates { nw / 2 } else { nw };
    let complex = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let rows = |m: &DMatrix<f64>| {
        DMatrix::from_fn(coordinates.len(), m.ncols(), |i, j| m[(coordinates[i], j)])
    };
    let (h, j) = (complex(&rows(&lti.h)), complex(&rows(&lti.j)));
    let a = complex(&lti.a);
    let b = complex(&lti.b);
    frequencies
        .iter()
        .map(|f| {
            let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
            let mut b_eff = b.columns(0, nd).into_owned();
            let mut j_eff = j.columns(0, nd).into_owned();
            if includes_rates {
                b_eff += b.columns(nd, nd) * s;
                j_eff += j.columns(nd, nd) * s;
            }
            let m = DMatrix::<Complex<f64>>::identity(n, n) * s - &a;
            let x = crate::linalg::solve(&m, &b_eff).ok_or_else(|| {
                SimError::Unsupported(format!(
                    "the closed loop has a pole on the imaginary axis at {f} Hz"
                ))
            })?;
            let g = &h * x + j_eff;
            crate::linalg::sigma_max(&g).ok_or_else(|| {
                SimError::Unsupported(format!(
                    "the singular value decomposition of the response at {f} Hz did not converge"
                ))
            })
        })
        .collect()
}
