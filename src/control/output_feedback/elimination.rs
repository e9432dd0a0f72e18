//! H∞ output feedback of full order by the elimination (projection) lemma (Gahinet &
//! Apkarian 1994; Iwasaki & Skelton 1994): LMIs in the two Lyapunov blocks X, Y and γ only,
//! and the controller from an explicit formula afterwards.
//!
//! # Why
//!
//! The convexified LMI of [`crate::control::output_feedback`] (Scherer et al.) carries the controller
//! data K̂, L̂, M̂, N̂ as variables and is one PSD block of side 2n + n_w + n_z: 57 on the 8-DOF
//! car, whose dense block of 1653 rows every interior-point iteration factors. Eliminating the
//! controller leaves two projected LMIs of side about n + n_w − n_y + n_z and
//! n + n_z − n_u + n_w (28 each on the car, after dropping the channels that decouple, below)
//! and the 2n × 2n coupling: the same γ, a fraction of the work.
//!
//! # The LMIs
//!
//! Plant ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₁w + D₁₂u, y = C₂x + D₂₁w (D₂₂ = 0, as in
//! [`crate::control::output_feedback`]). With N_S an orthonormal basis of ker [C₂ D₂₁] and N_R one of
//! ker [B₂ᵀ D₁₂ᵀ], a controller of order n with ‖T_zw‖∞ < γ exists iff there are X, Y with
//!
//! ```text
//! ⎡N_S 0⎤ᵀ ⎡ AᵀX + XA   XB₁    C₁ᵀ  ⎤ ⎡N_S 0⎤
//! ⎣ 0  I⎦  ⎢ B₁ᵀX      −γI    D₁₁ᵀ ⎥ ⎣ 0  I⎦ ≺ 0,
//!          ⎣ C₁        D₁₁    −γI  ⎦
//!
//! ⎡N_R 0⎤ᵀ ⎡ AY + YAᵀ   YC₁ᵀ   B₁  ⎤ ⎡N_R 0⎤
//! ⎣ 0  I⎦  ⎢ C₁Y       −γI    D₁₁ ⎥ ⎣ 0  I⎦ ≺ 0,          ⎡ Y  I ⎤
//!          ⎣ B₁ᵀ       D₁₁ᵀ   −γI ⎦                       ⎣ I  X ⎦ ≻ 0 .
//! ```
//!
//! These are the projections of the closed loop's bounded-real inequality onto the kernels of
//! the controller's input and output maps, so X and Y are the same blocks of the closed-loop
//! Lyapunov matrix P and P⁻¹ as in [`crate::control::output_feedback`]. A disturbance channel with zero
//! columns of B₁ and D₁₁ (sensor noise) only adds −γ to the diagonal of the second LMI, and a
//! performance output with zero rows of C₁ and D₁₁ (control effort) to the first: they are
//! left out there.
//!
//! Decay rate α: A → A + αI in both LMIs, which are then those of the shifted closed loop
//! A_cl + αI, as in [`crate::control::output_feedback`]. Scaling, margins and the −γS_w², −γS_z⁻²
//! blocks are those of [`crate::control::output_feedback`].
//!
//! # The controller
//!
//! With D₁₁ = 0, D₁₂ of full column rank and D₂₁ of full row rank (the regular case, which
//! this form requires; otherwise [`crate::control::output_feedback`] solves its convexified LMI), the
//! variables K̂, L̂, M̂, N̂ of that LMI follow from X, Y and γ in closed form. Take N̂ = 0 (Dc = 0)
//! and the Schur complement of the −Γ_w = −γS_w², −Γ_z = −γS_z⁻² blocks: the 2n × 2n
//! remainder has the diagonal blocks
//!
//! ```text
//! R(Y, M̂) = A_αY + YA_αᵀ + B₂M̂ + M̂ᵀB₂ᵀ + B₁Γ_w⁻¹B₁ᵀ + (C₁Y + D₁₂M̂)ᵀΓ_z⁻¹(C₁Y + D₁₂M̂),
//! S(X, L̂) = XA_α + A_αᵀX + L̂C₂ + C₂ᵀL̂ᵀ + (XB₁ + L̂D₂₁)Γ_w⁻¹(XB₁ + L̂D₂₁)ᵀ + C₁ᵀΓ_z⁻¹C₁
//! ```
//!
//! (A_α = A + αI) and the off-diagonal block K̂ᵀ + A + 2αI + B₁Γ_w⁻¹(XB₁ + L̂D₂₁)ᵀ +
//! (C₁Y + D₁₂M̂)ᵀΓ_z⁻¹C₁, which the choice of K̂ sets to zero. R is a completed square in M̂,
//! R(Y, M̂) = R(Y, M̂*) + (M̂ − M̂*)ᵀE(M̂ − M̂*) with E = D₁₂ᵀΓ_z⁻¹D₁₂ ≻ 0 and
//!
//! ```text
//! M̂* = −E⁻¹(B₂ᵀ + D₁₂ᵀΓ_z⁻¹C₁Y),      L̂* = −(C₂ᵀ + XB₁Γ_w⁻¹D₂₁ᵀ)F⁻¹,  F = D₂₁Γ_w⁻¹D₂₁ᵀ,
//! ```
//!
//! so some M̂ makes R ≺ 0 iff M̂* does, and by the elimination lemma one does iff the second
//! LMI above holds (likewise L̂* and the first). The convexified LMI then holds with these
//! variables, and [`crate::control::output_feedback`] recovers Ac, Bc, Cc, Dc = 0 from them as usual; the
//! same independent verification follows.

use nalgebra::{DMatrix, DVector, stack};

use super::{Level, OutputFeedbackOptions, OutputFeedbackScaling, constrain_level, lmi_decay_rate};
use crate::control::design::DesignError;
use crate::control::lmi::{LmiProblem, MatExpr, Var};
use crate::control::system::OutputFeedbackPlant;
use crate::linalg::{self, kernel_basis};

/// The LMI problem and its variables (scaled coordinates).
pub(crate) struct EliminationLmi {
    pub problem: LmiProblem,
    pub x: Var,
    pub y: Var,
    pub gamma: Var,
}

/// Indices `0..len` without the ones `drop` says.
fn kept(len: usize, drop: impl Fn(usize) -> bool) -> Vec<usize> {
    (0..len).filter(|&i| !drop(i)).collect()
}

/// The LMIs of the module docs for the scaled plant `sp` (D₂₂ = 0), or `None` when the rank
/// conditions do not hold (the caller then uses the convexified LMI), for the solve `level`
/// asks for. With `controller` the regular case the explicit controller needs is required
/// too; without (the optimal level alone), the LMIs hold for any D₁₁ and are solved then as
/// well: they have no controller variables, which the convexified LMI's minimum drives
/// without bound where the optimum is approached only by high gains (the same loss of
/// accuracy as the state feedback's joint LMI, [`crate::control::state_feedback`]).
pub(crate) fn build(
    sp: &OutputFeedbackPlant,
    scaling: &OutputFeedbackScaling,
    opts: &OutputFeedbackOptions,
    level: Level,
    controller: bool,
) -> Result<Option<EliminationLmi>, DesignError> {
    let p = sp.plant();
    let (n, nw, _, nz, _) = sp.dimensions();
    let (b1, b2, c1, d11, d12) = (p.b1(), p.b2(), p.c1(), p.d11(), p.d12());
    let (c2, d21) = (sp.c2(), sp.d21());
    let c2d21 = stack![c2, d21];
    let b2d12_t = stack![b2.transpose(), d12.transpose()];
    // The regular case the explicit controller needs (module docs, "The controller").
    let regular = d11.iter().all(|v| *v == 0.0)
        && linalg::is_positive_definite(&(d12.transpose() * d12))
        && linalg::is_positive_definite(&(d21 * d21.transpose()));
    if controller && !regular {
        return Ok(None);
    }
    let (Some(ns), Some(nr)) = (kernel_basis(&c2d21), kernel_basis(&b2d12_t)) else {
        return Ok(None);
    };

    let eps = opts.margin;
    let a = p.a() + DMatrix::<f64>::identity(n, n) * lmi_decay_rate(opts);
    let mut lmi = LmiProblem::new();
    lmi.set_strict_margin(eps)?;
    let x = lmi.symmetric(n);
    let y = lmi.symmetric(n);
    let gamma = lmi.scalar();
    let (xe, ye, ge) = (x.expr(), y.expr(), gamma.expr());
    let sw2 = scaling.base.disturbance.map(|v| -(1.0 + eps) * v * v);
    let szm2 = scaling.base.performance.map(|v| -(1.0 + eps) / (v * v));
    let gamma_block = |weights: &DVector<f64>| ge.scalar_times(&DMatrix::from_diagonal(weights));

    // First LMI, in (x, w, z): the outputs with zero rows of C₁ and D₁₁ decouple.
    let zs = kept(nz, |i| {
        c1.row(i).iter().all(|v| *v == 0.0) && d11.row(i).iter().all(|v| *v == 0.0)
    });
    let xw = MatExpr::sym_block(&[
        vec![
            Some(xe.left_mul(&a.transpose())?.plus_transpose()?),
            Some(xe.right_mul(b1)?),
        ],
        vec![None, Some(gamma_block(&sw2)?)],
    ])?;
    let c1s_t = c1.select_rows(&zs).transpose();
    let d11s_t = d11.select_rows(&zs).transpose();
    lmi.nsd(&projected(
        &xw,
        &ns,
        &stack![c1s_t; d11s_t],
        &gamma_block(&szm2.select_rows(&zs))?,
        eps,
    )?)?;

    // Second LMI, in (x, z, w): the disturbances with zero columns of B₁ and D₁₁ decouple.
    let ws = kept(nw, |j| {
        b1.column(j).iter().all(|v| *v == 0.0) && d11.column(j).iter().all(|v| *v == 0.0)
    });
    let xz = MatExpr::sym_block(&[
        vec![
            Some(ye.left_mul(&a)?.plus_transpose()?),
            Some(ye.right_mul(&c1.transpose())?),
        ],
        vec![None, Some(gamma_block(&szm2)?)],
    ])?;
    let b1s = b1.select_columns(&ws);
    let d11s = d11.select_columns(&ws);
    lmi.nsd(&projected(
        &xz,
        &nr,
        &stack![b1s; d11s],
        &gamma_block(&sw2.select_rows(&ws))?,
        eps,
    )?)?;

    let coupling = MatExpr::sym_block(&[
        vec![Some(ye.clone()), Some(MatExpr::identity(n))],
        vec![None, Some(xe.clone())],
    ])?;
    lmi.pd(&coupling)?;
    constrain_level(&mut lmi, &gamma, level, |l| l)?;
    // At a level, a feasibility problem: the interior-point iterates stay central (no
    // objective pulls them to the boundary).
    if level == Level::Minimize {
        lmi.minimize(&ge)?;
    }
    Ok(Some(EliminationLmi {
        problem: lmi,
        x,
        y,
        gamma,
    }))
}

/// [Nᵀ F N + εI, Nᵀ G; ∗, H]: the LMI F projected by the basis N, with the margin ε, bordered
/// by the constant coupling G to the channels of the γ block H.
pub(crate) fn projected(
    f: &MatExpr,
    basis: &DMatrix<f64>,
    coupling: &DMatrix<f64>,
    gamma_block: &MatExpr,
    eps: f64,
) -> Result<MatExpr, DesignError> {
    let k = basis.ncols();
    let inner = f
        .left_mul(&basis.transpose())?
        .right_mul(basis)?
        .add_constant(&(DMatrix::identity(k, k) * eps))?;
    Ok(MatExpr::sym_block(&[
        vec![
            Some(inner),
            Some(MatExpr::constant(basis.transpose() * coupling)),
        ],
        vec![None, Some(gamma_block.clone())],
    ])?)
}

/// The variables (K̂, L̂, M̂, N̂ = 0) of the convexified LMI of [`crate::control::output_feedback`] for
/// the X, Y and γ of the elimination form, by the explicit formulas of the module docs ("The
/// controller"); the caller recovers (Ac, Bc, Cc, Dc) from them as for the convexified LMI.
pub(crate) fn controller_variables(
    sp: &OutputFeedbackPlant,
    scaling: &OutputFeedbackScaling,
    opts: &OutputFeedbackOptions,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    gamma: f64,
) -> Result<ControllerVariables, DesignError> {
    let p = sp.plant();
    let n = p.nstates();
    let (a, b1, b2, c1, d12) = (p.a(), p.b1(), p.b2(), p.c1(), p.d12());
    let (c2, d21) = (sp.c2(), sp.d21());
    let eps = opts.margin;
    let alpha = lmi_decay_rate(opts);
    let fail = |why: &str| DesignError::Reconstruction(why.to_string());
    // Γ_w⁻¹ and Γ_z⁻¹ of the γ blocks −Γ_w = −(1 + ε)γS_w², −Γ_z = −(1 + ε)γS_z⁻².
    let gw_inv = DMatrix::from_diagonal(
        &scaling
            .base
            .disturbance
            .map(|v| 1.0 / ((1.0 + eps) * gamma * v * v)),
    );
    let gz_inv = DMatrix::from_diagonal(
        &scaling
            .base
            .performance
            .map(|v| v * v / ((1.0 + eps) * gamma)),
    );
    // M̂ = −E⁻¹(B₂ᵀ + D₁₂ᵀΓ_z⁻¹C₁Y), E = D₁₂ᵀΓ_z⁻¹D₁₂: the minimizer of the Riccati expression
    // R(Y, M̂) (module docs), which is ≺ 0 for some M̂ iff for this one.
    let e = d12.transpose() * &gz_inv * d12;
    let m_hat =
        -linalg::solve_positive_definite(e, &(b2.transpose() + d12.transpose() * &gz_inv * c1 * y))
            .ok_or_else(|| fail("D₁₂ has no full column rank"))?;
    // L̂ = −(C₂ᵀ + XB₁Γ_w⁻¹D₂₁ᵀ)F⁻¹, F = D₂₁Γ_w⁻¹D₂₁ᵀ: the same for S(X, L̂).
    let f = d21 * &gw_inv * d21.transpose();
    let l_hat = -linalg::solve_positive_definite(f, &(c2 + d21 * &gw_inv * b1.transpose() * x))
        .ok_or_else(|| fail("D₂₁ has no full row rank"))?
        .transpose();
    // K̂ makes the (1,2) block of the Schur complement vanish:
    // K̂ᵀ = −(A + 2αI) − B₁Γ_w⁻¹(XB₁ + L̂D₂₁)ᵀ − (C₁Y + D₁₂M̂)ᵀΓ_z⁻¹C₁.
    let k_hat_t = -(a + DMatrix::<f64>::identity(n, n) * (2.0 * alpha))
        - b1 * &gw_inv * (x * b1 + &l_hat * d21).transpose()
        - (c1 * y + d12 * &m_hat).transpose() * &gz_inv * c1;
    Ok(ControllerVariables {
        k: k_hat_t.transpose(),
        l: l_hat,
        m: m_hat,
        n: DMatrix::zeros(p.ncontrols(), sp.nmeasured()),
    })
}

/// K̂, L̂, M̂, N̂ of the convexified LMI.
pub(crate) struct ControllerVariables {
    pub k: DMatrix<f64>,
    pub l: DMatrix<f64>,
    pub m: DMatrix<f64>,
    pub n: DMatrix<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::output_feedback::{OfForm, hinf_output_feedback_lmi};
    use crate::control::system::GeneralizedPlant;
    use crate::control::test_support::lcg;

    /// A random plant in the regular case: two process disturbances and a noise channel per
    /// sensor (D₂₁ = [0 0.2I]), two performance outputs of the state and a control weight per
    /// input (D₁₂ = [0; 0.5I]), D₁₁ = 0 unless `d11`.
    fn random_plant(seed: u64, d11: bool) -> OutputFeedbackPlant {
        let mut r = lcg(seed);
        let (n, nu, ny) = (4, 2, 2);
        let (nw, nz) = (2 + ny, 2 + nu);
        let a = DMatrix::from_fn(n, n, |i, j| r() - if i == j { 1.5 } else { 0.0 });
        let b1 = DMatrix::from_fn(n, nw, |_, j| if j < 2 { r() } else { 0.0 });
        let b2 = DMatrix::from_fn(n, nu, |_, _| r());
        let c1 = DMatrix::from_fn(nz, n, |i, _| if i < 2 { r() } else { 0.0 });
        let d12 = DMatrix::from_fn(nz, nu, |i, j| if i == j + 2 { 0.5 } else { 0.0 });
        let d11 = DMatrix::from_fn(
            nz,
            nw,
            |i, j| if d11 && i == 0 && j == 0 { 0.1 } else { 0.0 },
        );
        let c2 = DMatrix::from_fn(ny, n, |_, _| r());
        let d21 = DMatrix::from_fn(ny, nw, |i, j| if j == i + 2 { 0.2 } else { 0.0 });
        let p = GeneralizedPlant::new(a, b1, b2, c1, d11, d12).unwrap();
        OutputFeedbackPlant::new(p, c2, d21, DMatrix::zeros(ny, nu)).unwrap()
    }

    /// Both forms characterize the optimal γ of full-order output feedback exactly, so they
    /// must agree (to the solver's accuracy), with and without a decay rate; the elimination
    /// form's controller verifies like the other one.
    #[test]
    fn elimination_and_convexified_forms_give_the_same_gamma() {
        for seed in [1u64, 2, 3] {
            let plant = random_plant(seed, false);
            for decay_rate in [0.0, 0.5] {
                // The convexified LMI may end at Clarabel's `AlmostSolved` (γ to about 1e-5)
                // depending on the CPU's rounding; accepted, the design is verified anyway.
                let solve = |form| {
                    let mut opts = OutputFeedbackOptions {
                        form,
                        decay_rate,
                        ..OutputFeedbackOptions::default()
                    };
                    opts.solver.accept_almost_solved = true;
                    hinf_output_feedback_lmi(&plant, &opts).unwrap()
                };
                let eliminated = solve(OfForm::Elimination);
                let convexified = solve(OfForm::General);
                assert!(eliminated.size.rows < convexified.size.rows);
                assert!(
                    (eliminated.gamma - convexified.gamma).abs() <= 1e-3 * convexified.gamma,
                    "seed {seed}, α = {decay_rate}: {} vs {}",
                    eliminated.gamma,
                    convexified.gamma
                );
                assert!(eliminated.closed_loop_norm <= eliminated.gamma * (1.0 + 1e-4));
                assert!(eliminated.closed_loop_max_real <= -decay_rate + 1e-6);
                assert_eq!(eliminated.dc.amax(), 0.0);
            }
        }
    }

    /// With D₁₁ ≠ 0 the explicit controller does not apply: the default form finds the optimal
    /// level from the eliminated LMIs (valid for any D₁₁) and the controller from the
    /// convexified LMI at the backed-off level; the level is the convexified LMI's own optimum
    /// (to the solver's accuracy), and the controller's problem is the convexified one.
    #[test]
    fn feedthrough_falls_back_to_the_convexified_lmi() {
        let plant = random_plant(2, true);
        let mut accepting = OutputFeedbackOptions::default();
        accepting.solver.accept_almost_solved = true;
        let default = hinf_output_feedback_lmi(&plant, &accepting).unwrap();
        let general = OutputFeedbackOptions {
            form: OfForm::General,
            ..accepting
        };
        let convexified = hinf_output_feedback_lmi(&plant, &general).unwrap();
        assert_eq!(default.size, convexified.size);
        let (a, b) = (default.gamma_reached, convexified.gamma_reached);
        assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
        assert!(default.closed_loop_norm <= default.gamma);
    }
}
