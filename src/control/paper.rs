//! The paper's two designs (Section 3), as printed.
//!
//! # Theorem 1 (state feedback, eq. 37)
//!
//! For ẋ = Ax + Bu + E_d d, z = C_z x and u = Kx: minimize γ over Q ≻ 0, Φ and γ subject to
//!
//! ```text
//! ⎡ AQ + QAᵀ + BΦ + ΦᵀBᵀ   E_d     QC_zᵀ ⎤
//! ⎢ E_dᵀ                   −γ²I    0     ⎥ ≺ 0,        K = ΦQ⁻¹
//! ⎣ C_z Q                  0       −I    ⎦
//! ```
//!
//! (eq. 36/37: the paper writes KQ for Φ in (37)). The variable is γ², as printed. The plant is
//! the generalized plant (A, B₁ = E_d, B₂ = B, C₁ = C_z, D₁₁ = 0, D₁₂ = 0): z has no
//! feedthrough and no control weighting.
//!
//! **This problem is singular.** With D₁₂ = 0 nothing in z penalizes u, and z = C_z x is only
//! the spring-and-damper part of the accelerations (the actuator's own contribution D_zu·u is
//! dropped by z = C_z x). Locking the suspension with ever stiffer feedback drives C_z x, and
//! so γ, towards 0; the infimum is not attained, and ‖K‖ grows without bound as γ → 0. A
//! solver therefore stops where its own tolerances tell it to, and the γ it returns says more
//! about those tolerances and the problem's scaling than about the car. We solve the LMI exactly
//! as printed (scaled as in [`super::state_feedback`], with relative strictness margins on the
//! γ block so that the margin does not set a floor on γ) and report what Clarabel returns
//! when its duality-gap tolerance is met, verified like every design; the trade-off is made
//! visible by the gain bound of [`StateFeedbackOptions::gain_bound`] (γ against ‖K‖₂ ≤ κ; see
//! `ridegen synth --formulation paper --sweep`).
//!
//! # Theorem 2 (dynamic output feedback, eq. 53–54)
//!
//! Controller ẋc = Ac xc + Bc y, u = Cc xc (no feedthrough), y = Cx. The LMIs (53)–(54) are the
//! [`OfForm::PaperTheorem2`] case of [`super::output_feedback`], whose module docs derive them
//! from eq. (48) with the paper's π; the controller comes from the SVD of I − P₁P₋₁
//! (Remark 2) and eq. (50)–(52). One correction to the print: eq. (49) lists
//! φ₂₂ = AP₁ + P₁Aᵀ + λC + Cᵀλᵀ, but the congruence with π gives P₁A + AᵀP₁ + λC + Cᵀλᵀ
//! (P₁ multiplies A from the left, as in the (2,3) block P₁E_d); we use the latter, the one
//! the derivation supports. The same singularity applies (D₁₂ = 0, and D₂₁ = 0: noise-free
//! measurements).
//!
//! # The decay-rate floor of the backed-off controllers
//!
//! Neither theorem constrains the closed loop's decay, and both problems are singular: the
//! outputs (accelerations) hardly see slow motions, so a solution near the optimum may leave
//! a closed-loop mode next to the imaginary axis (on the 8-DOF car, Theorem 2's first back-off
//! level can give Re λ ≈ −6e-7, a time constant of weeks). Whether such a loop counts as stable
//! is then decided by the accuracy of the computed eigenvalues, that is by the BLAS kernel of
//! the machine. A controller of the paper's designs is therefore accepted only if its closed
//! loop decays at least as fast as α_b = [`BACKOFF_DECAY_FRACTION`] times the open loop's
//! slowest decay rate (0.065 1/s for the car, whose slowest mode has Re λ = −0.65), and the
//! back-off solves carry that decay rate in their LMIs (A → A + α_b I), so that they find
//! such a controller instead of stumbling on one. The minimizing solves, and with them γ₀, are
//! without the floor, as printed. An open loop that is not stable gives α_b = 0 (no floor).
//!
//! # The level of Theorem 2's controller
//!
//! Theorem 2's controller is built from a solution of (53)–(54) (with the floor) at a level
//! γ ≤ (1 + δ)γ₀ ([`DEFAULT_BACKOFF`] δ = 1 %, as the realizable designs), or failing that at
//! the levels γ₀·10^{j/2}, j = 1, 2, …, tried in order, the first whose controller verifies
//! kept. γ₀ comes from the minimizing solve of the *elimination form* of (53)–(54)
//! ([`super::output_feedback::elimination`]): with D₁₁ = 0 a controller of order n with
//! Dc = 0 reaches a level γ iff the two projected LMIs in X, Y and the coupling [Y I; I X] ≻ 0
//! hold (Gahinet & Apkarian 1994; the explicit formulas there take Dc = 0 when D₁₁ = 0), so
//! both forms have the same set of levels and the same infimum. The elimination form has
//! about a third of the variables and smaller PSD blocks than the printed one, so that each
//! of its iterations costs less than half as much (README, "Speed", has the 8-DOF car's
//! figures). Where its solve fails, γ₀ comes from the minimizing solve of (53)–(54) as
//! printed (then with tolerances ten times looser).
//!
//! Neither minimizing solve defines γ₀ well on a singular problem (next section): each stops
//! where its tolerances tell it to, on the car the elimination form at γ₀ = 24.6–29.4 and the
//! printed form at 8.2–10.1 (between OpenBLAS kernels), and the printed form's minimizing
//! solution does not give a controller that verifies. What the design guarantees is its
//! verified level: on the car γ = 24.5–29.3 from the solution at (1 + δ)γ₀, verified
//! ‖T_zw‖∞ = 16.0–19.1. The γ of that solution may end below γ₀ itself; `gamma_reached` stays γ₀, the level the
//! design started from.
//!
//! # Solver settings of the singular problems
//!
//! Theorem 2's solves, and Theorem 1's without a gain bound, stop at a relative duality gap
//! and feasibility of [`PAPER_TOLERANCE`] = 1e-3 (or the options' tolerances where they are
//! looser), and Theorem 2's back-off solves run without Clarabel's iterative refinement.
//! These solves are most of the CPU time of `ridegen build` on the 8-DOF car (README,
//! "Speed"). Why that is safe:
//!
//! * a minimizing solve of a singular problem ends where the solver's tolerances stop it,
//!   and nothing in the plant defines that point: the gap is no certificate (the dual bound
//!   moves with the path, and the γ reached with the rounding), so a tighter tolerance buys
//!   iterations, not a better-defined γ. On the car, Theorem 1 at Clarabel's default 1e-8
//!   spends a hundred iterations with γ² wandering between 2.8 and 5.6; at 1e-3 it stops
//!   after about 30, its gain as unrealizable (‖K‖₂ ≈ 3.6e8) and its closed loop verified
//!   the same way. Theorem 2's minimizing solve gives γ₀, the level its controller is built
//!   from, and nothing else: on the car the elimination form ends in `NumericalError` at
//!   1e-8 and `Solved` at 1e-3 (the printed form `AlmostSolved` at a gap of 1.4e-5, and
//!   `Solved` at 1e-3);
//! * Theorem 2's controller solves are feasibility problems at a level with slack (the car's
//!   controller verifies at 16.0–19.1 under the levels 24.8–29.7), and any point of them
//!   will do: its controller is verified exactly (certified stability, the decay floor, the
//!   norm under γ without tolerance). Their path does not approach a singular optimum, so it
//!   needs no refinement (as many iterations without it, each a third cheaper).
//!
//! Iterative refinement stays on for the minimizing solves, which need it near their end
//! (without it, Theorem 2's printed form takes about three times the iterations). With a
//! gain bound Theorem 1 is regular (the bound makes the optimum attained) and keeps the
//! options' tolerances: `--sweep` compares its γ across bounds.

use nalgebra::DMatrix;

use super::design::{DEFAULT_BACKOFF, DesignError, check_paper_decay_floor, tightened_decay_rate};
use super::hinf_norm::max_real_eigenvalue;
use super::lmi::{LmiError, LmiProblem, MatExpr, SolveOptions};
use super::output_feedback::{
    Level, OfForm, OutputFeedbackDesign, OutputFeedbackOptions, attempt, optimal_level,
};
use super::state_feedback::{
    GainBoundWeighting, PlantScaling, StateFeedbackDesign, StateFeedbackOptions, add_gain_bound,
    verified_design,
};
use super::system::{GeneralizedPlant, OutputFeedbackPlant};

/// Theorem 1: minimize γ subject to eq. (37), K = ΦQ⁻¹ (see the module docs). Requires
/// D₁₁ = 0 and D₁₂ = 0 (z = C_z x). [`StateFeedbackOptions::gain_bound`] adds the bound
/// ‖K‖₂ ≤ κ as in [`hinf_state_feedback_lmi`](super::hinf_state_feedback_lmi).
pub fn paper_state_feedback(
    plant: &GeneralizedPlant,
    opts: &StateFeedbackOptions,
) -> Result<StateFeedbackDesign, DesignError> {
    opts.check()?;
    plant.check_attenuation_problem()?;
    if opts.decay_rate != 0.0 {
        return Err(DesignError::InvalidOption(
            "Theorem 1 has no decay-rate constraint; decay_rate must be 0",
        ));
    }
    for (name, m) in [("D11", plant.d11()), ("D12", plant.d12())] {
        if m.iter().any(|&v| v != 0.0) {
            return Err(DesignError::Unsupported(format!(
                "the paper's Theorem 1 assumes z = C_z x, but {name} ≠ 0"
            )));
        }
    }
    let opts = &theorem1_options(opts);
    let floor = backoff_decay_rate(plant.a())?;
    let slowest = |d: &StateFeedbackDesign| d.closed_loop_max_real;
    let (gamma0, first) = theorem1_attempt(plant, opts, None, 0.0)?;
    let first = match with_decay_floor(first, slowest, floor) {
        Ok(d) => return Ok(d),
        Err(e) => e,
    };
    back_off(gamma0, decade_levels(gamma0), Some(first), |level| {
        theorem1_attempt(plant, opts, Some(level), floor).map(|(_, r)| {
            with_decay_floor(r, slowest, floor).map(|mut d| {
                d.gamma_reached = gamma0;
                d
            })
        })
    })
}

/// Theorem 1's options: without a gain bound the problem is singular, and its solve stops at
/// [`PAPER_TOLERANCE`] (module docs, "Solver settings of the singular problems").
fn theorem1_options(opts: &StateFeedbackOptions) -> StateFeedbackOptions {
    let mut opts = opts.clone();
    if opts.gain_bound.is_none() {
        loosen_to(&mut opts.solver, PAPER_TOLERANCE);
    }
    opts
}

/// Levels tried above the γ reached when the minimizing solution does not verify: γ₀·10^{j/2},
/// j = 1..=BACKOFF_STEPS.
pub(crate) const BACKOFF_STEPS: u32 = 12;

/// The decay rate that the paper's controllers must keep, as a fraction of the open loop's
/// slowest decay rate (module docs, "The decay-rate floor of the backed-off controllers").
pub(crate) const BACKOFF_DECAY_FRACTION: f64 = 0.1;

/// α_b of the module docs: `BACKOFF_DECAY_FRACTION` of the slowest decay rate of `a`, or 0
/// when `a` is not stable.
pub fn backoff_decay_rate(a: &DMatrix<f64>) -> Result<f64, DesignError> {
    let slowest = max_real_eigenvalue(a)?;
    Ok(if slowest < 0.0 {
        -BACKOFF_DECAY_FRACTION * slowest
    } else {
        0.0
    })
}

/// A design of the paper's theorems, kept only if its closed loop (slowest mode Re λ =
/// `max_real`) decays as fast as the floor α_b.
fn with_decay_floor<D>(
    design: Result<D, DesignError>,
    max_real: impl Fn(&D) -> f64,
    floor: f64,
) -> Result<D, DesignError> {
    let design = design?;
    check_paper_decay_floor(max_real(&design), floor)?;
    Ok(design)
}

/// The paper's problems are singular: minimizing γ drives the solution to where the solver's
/// tolerances stop it, and that point may not give a controller that verifies (e.g. a loop
/// with an eigenvalue at 0 to machine precision). Then we back off: feasibility problems at
/// the `levels` (increasing), keeping the first whose controller verifies; `first` is why the
/// minimizing solution itself failed, if one was tried.
///
/// The levels are tried one after the other: the paper's two designs already run side by
/// side, and the first level usually verifies, so that solving the next one beside it would
/// take a core for nothing.
fn back_off<D>(
    gamma0: f64,
    levels: impl IntoIterator<Item = f64>,
    first: Option<DesignError>,
    attempt: impl Fn(f64) -> Result<Result<D, DesignError>, DesignError>,
) -> Result<D, DesignError> {
    let mut first = first;
    let mut last = None;
    for level in levels {
        match attempt(level) {
            Ok(Ok(d)) => return Ok(d),
            Ok(Err(e)) | Err(e) => {
                first.get_or_insert_with(|| e.clone());
                last = Some(e);
            }
        }
    }
    let first = first.ok_or(DesignError::InvalidOption("no back-off level to try"))?;
    Err(DesignError::NoVerifiedLevel {
        gamma_reached: gamma0,
        last: Box::new(last.unwrap_or_else(|| first.clone())),
        first: Box::new(first),
    })
}

/// The levels γ₀·10^{j/2}, j = 1..=[`BACKOFF_STEPS`].
fn decade_levels(gamma0: f64) -> impl Iterator<Item = f64> {
    (1..=BACKOFF_STEPS).map(move |j| gamma0 * 10f64.powf(f64::from(j) / 2.0))
}

/// One solve of Theorem 1 (minimizing γ, or feasibility at γ ≤ `level`) and the
/// verification of its gain; `decay_rate` α adds 2αQ to the (1,1) block (the closed loop
/// then decays at least as fast as α), 0 for the LMI as printed.
fn theorem1_attempt(
    plant: &GeneralizedPlant,
    opts: &StateFeedbackOptions,
    level: Option<f64>,
    decay_rate: f64,
) -> Result<(f64, Result<StateFeedbackDesign, DesignError>), DesignError> {
    let scaling = PlantScaling::chosen(plant, opts.scaling);
    let sp = scaling.apply(plant)?;
    let (n, nw, nu, nz) = (
        sp.nstates(),
        sp.ndisturbances(),
        sp.ncontrols(),
        sp.nperformance(),
    );
    let eps = opts.margin;
    let mut lmi = LmiProblem::new();
    lmi.set_strict_margin(eps)?;
    let q = lmi.symmetric(n);
    let phi = lmi.full(nu, n);
    let mu = lmi.scalar(); // γ²
    let (qe, pe) = (q.expr(), phi.expr());
    let m11 = qe
        .left_mul(sp.a())?
        .add(&pe.left_mul(sp.b2())?)?
        .plus_transpose()?
        .add(&qe.scale(2.0 * tightened_decay_rate(decay_rate)))?
        .add_constant(&(DMatrix::identity(n, n) * eps))?;
    // Congruence diag(T, S_w⁻¹, S_z) of the scaled LMI gives eq. (37) in the plant's units.
    let sw2 = DMatrix::from_diagonal(&scaling.disturbance.map(|v| -(1.0 + eps) * v * v));
    let szm2 = DMatrix::from_diagonal(&scaling.performance.map(|v| -(1.0 + eps) / (v * v)));
    let m = MatExpr::sym_block(&[
        vec![
            Some(m11),
            Some(MatExpr::constant(sp.b1().clone())),
            Some(qe.right_mul(&sp.c1().transpose())?),
        ],
        vec![None, Some(mu.expr().scalar_times(&sw2)?), None],
        vec![None, None, Some(MatExpr::constant(szm2))],
    ])?;
    debug_assert_eq!(m.shape(), (n + nw + nz, n + nw + nz));
    lmi.pd(&qe)?;
    lmi.nsd(&m)?;
    if let Some(kappa) = opts.gain_bound {
        add_gain_bound(
            &mut lmi,
            &qe,
            &pe,
            &scaling,
            kappa,
            false,
            GainBoundWeighting::Unweighted,
        )?;
    }
    match level {
        None => lmi.minimize(&mu.expr())?,
        Some(level) => {
            lmi.nonneg(&mu.expr().neg().add_constant(&DMatrix::from_element(
                1,
                1,
                level * level,
            ))?)?;
        }
    }
    let sol = lmi.solve(&opts.solver)?;

    let gamma = sol.scalar(&mu)?.max(0.0).sqrt();
    let verified = (|| {
        let (qs, ps) = (sol.value(&q)?, sol.value(&phi)?);
        verified_design(
            plant,
            scaling,
            &sol,
            (&qs, &ps),
            1.0,
            gamma,
            opts.verify_tol,
        )
    })();
    Ok((gamma, verified))
}

/// Theorem 2: the level γ₀ of eq. (53)–(54), then a controller by Remark 2 and eq. (50)–(52)
/// from a solution of (53)–(54) at (1 + δ)γ₀ or above (module docs, "The level of Theorem
/// 2's controller"). Requires D₁₁ = D₁₂ = D₂₁ = D₂₂ = 0.
pub fn paper_output_feedback(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
) -> Result<OutputFeedbackDesign, DesignError> {
    plant.check_attenuation_problem()?;
    let mut opts = OutputFeedbackOptions {
        form: OfForm::PaperTheorem2,
        ..opts.clone()
    };
    loosen_to(&mut opts.solver, PAPER_TOLERANCE);
    let gamma0 = theorem2_level(plant, &opts)?;
    // With the floor as the options' decay rate, the LMIs carry it and the verification of
    // each controller checks it.
    // Without iterative refinement: module docs, "Solver settings of the singular problems".
    let mut at_level = OutputFeedbackOptions {
        decay_rate: backoff_decay_rate(plant.plant().a())?,
        ..opts.clone()
    };
    at_level.solver.iterative_refinement = false;
    let levels = std::iter::once(gamma0 * (1.0 + DEFAULT_BACKOFF)).chain(decade_levels(gamma0));
    back_off(gamma0, levels, None, |level| {
        attempt(plant, &at_level, Level::AtMost(level)).map(|(_, r)| {
            r.map(|mut d| {
                d.gamma_reached = gamma0;
                d
            })
        })
    })
}

/// γ₀ of Theorem 2 (module docs, "The level of Theorem 2's controller"): the minimizing solve
/// of the elimination form of (53)–(54); where that solve fails, the minimizing solve of
/// (53)–(54) as printed, and once more with tolerances ten times looser (where the
/// interior-point method stops before the ill-conditioned end of its path).
fn theorem2_level(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
) -> Result<f64, DesignError> {
    let elimination = OutputFeedbackOptions {
        form: OfForm::Elimination,
        ..opts.clone()
    };
    if let Ok(gamma0) = optimal_level(plant, &elimination)
        && gamma0.is_finite()
        && gamma0 > 0.0
    {
        return Ok(gamma0);
    }
    match optimal_level(plant, opts) {
        Err(DesignError::Lmi(LmiError::SolverFailed { .. })) => {
            let mut loose = opts.clone();
            loosen_to(&mut loose.solver, 10.0 * PAPER_TOLERANCE);
            optimal_level(plant, &loose)
        }
        other => other,
    }
}

/// The stopping tolerance of the paper's singular solves (module docs, "Solver settings of the
/// singular problems").
pub(crate) const PAPER_TOLERANCE: f64 = 1e-3;

/// Clarabel's gap and feasibility tolerances at least `tolerance`.
fn loosen_to(solver: &mut SolveOptions, tolerance: f64) {
    for tol in [
        &mut solver.tol_gap_abs,
        &mut solver.tol_gap_rel,
        &mut solver.tol_feas,
    ] {
        *tol = tol.max(tolerance);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::Requirement;
    use crate::control::state_feedback::hinf_state_feedback_lmi;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    /// The level index j of γ₀·10^{j/2} for γ₀ = 1.
    fn level_index(level: f64) -> u32 {
        (2.0 * level.log10()).round() as u32
    }

    /// The levels are tried in order: the lowest level that verifies is kept, past levels
    /// whose solve fails outright, and no level above it is solved; when none verifies, the
    /// first and the last reason (the minimizing solution's if given, else the first level's).
    #[test]
    fn back_off_keeps_the_lowest_level_that_verifies() {
        fn fails<T>(why: &'static str) -> Result<T, DesignError> {
            Err(DesignError::InvalidOption(why))
        }
        for (verifying, expected) in [
            (vec![3, 5], 3),
            (vec![2, 3], 2),
            (vec![5, 6], 5),
            (vec![1, 2], 1),
            (vec![1], 1),
            (vec![12], 12),
        ] {
            let tried = std::cell::RefCell::new(Vec::new());
            let found = back_off(1.0, decade_levels(1.0), None, |level| {
                let j = level_index(level);
                tried.borrow_mut().push(j);
                match j {
                    // A solver failure at a level is passed over like a level that does not verify.
                    4 => fails("solver"),
                    _ if verifying.contains(&j) => Ok(Ok(j)),
                    _ => Ok(fails("does not verify")),
                }
            });
            assert_eq!(found.unwrap(), expected);
            assert_eq!(tried.into_inner(), (1..=expected).collect::<Vec<_>>());
        }
        let reason = |level: f64| match level_index(level / 2.0) {
            1 => "first level",
            BACKOFF_STEPS => "last",
            _ => "other",
        };
        for (given, first) in [
            (None, "first level"),
            (Some(DesignError::InvalidOption("minimizing")), "minimizing"),
        ] {
            match back_off(2.0, decade_levels(2.0), given, |level| {
                Ok::<Result<u32, _>, _>(fails(reason(level)))
            }) {
                Err(DesignError::NoVerifiedLevel {
                    gamma_reached,
                    first: f,
                    last,
                }) => {
                    assert_eq!(gamma_reached, 2.0);
                    assert_eq!(*f, DesignError::InvalidOption(first));
                    assert_eq!(*last, DesignError::InvalidOption("last"));
                }
                other => panic!("{other:?}"),
            }
        }
    }

    /// Theorem 2's tolerances are raised to the stopping tolerance, looser ones kept.
    #[test]
    fn loosen_to_raises_only_tighter_tolerances() {
        let mut solver = SolveOptions {
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-2,
            tol_feas: 1e-9,
            ..SolveOptions::default()
        };
        loosen_to(&mut solver, PAPER_TOLERANCE);
        assert_eq!(
            (solver.tol_gap_abs, solver.tol_gap_rel, solver.tol_feas),
            (1e-3, 1e-2, 1e-3)
        );
    }

    /// Theorem 1 stops at the paper's tolerance where it is singular (no gain bound), and keeps
    /// the options' tolerances where a bound makes it regular.
    #[test]
    fn theorem_1_loosens_its_tolerances_only_without_a_gain_bound() {
        let tolerances = |o: &StateFeedbackOptions| {
            (
                o.solver.tol_gap_abs,
                o.solver.tol_gap_rel,
                o.solver.tol_feas,
            )
        };
        let singular = theorem1_options(&StateFeedbackOptions::default());
        assert_eq!(tolerances(&singular), (1e-3, 1e-3, 1e-3));
        let bounded = StateFeedbackOptions {
            gain_bound: Some(1e5),
            ..StateFeedbackOptions::default()
        };
        assert_eq!(theorem1_options(&bounded), bounded);
        assert_eq!(tolerances(&bounded), (1e-8, 1e-8, 1e-8));
    }

    /// α_b is a tenth of the slowest decay rate of a stable open loop, none for an unstable
    /// one; a design slower than a positive floor is refused, naming the floor.
    #[test]
    fn decay_floor_is_a_tenth_of_the_open_loops_slowest_decay() {
        let stable = mat(2, 2, &[-2.0, 1.0, 0.0, -0.5]);
        assert!((backoff_decay_rate(&stable).unwrap() - 0.05).abs() < 1e-12);
        let unstable = mat(2, 2, &[0.1, 0.0, 0.0, -3.0]);
        assert_eq!(backoff_decay_rate(&unstable).unwrap(), 0.0);
        let slowest = |d: &f64| *d;
        assert_eq!(with_decay_floor(Ok(-0.06), slowest, 0.05), Ok(-0.06));
        assert_eq!(with_decay_floor(Ok(-1e-6), slowest, 0.0), Ok(-1e-6));
        match with_decay_floor(Ok(-6e-7), slowest, 0.05) {
            Err(DesignError::RequirementNotMet {
                requirement,
                message,
            }) => {
                assert_eq!(requirement, Requirement::PaperDecayFloor);
                assert!(message.contains("-6.000000e-7"), "{message}");
                assert!(message.contains("floor −5.0000e-2"), "{message}");
            }
            other => panic!("{other:?}"),
        }
    }

    /// With a plant where z does not see what u can cancel, Theorem 1 is regular and equals
    /// the general LMI (γ² vs γ normalization, same optimum).
    #[test]
    fn theorem_1_matches_the_general_lmi_on_a_regular_problem() {
        // ẋ = A x + B u + E w with u acting on x2 only, z = x1: γ is bounded below because
        // w enters x1 directly and u cannot cancel it there.
        let a = mat(2, 2, &[-1.0, 1.0, 0.0, -2.0]);
        let e = mat(2, 1, &[1.0, 0.0]);
        let b = mat(2, 1, &[0.0, 1.0]);
        let c = mat(1, 2, &[1.0, 0.0]);
        let plant = GeneralizedPlant::without_feedthrough(a, e, b, c, mat(1, 1, &[0.0])).unwrap();
        let opts = StateFeedbackOptions {
            gain_bound: Some(10.0),
            ..StateFeedbackOptions::default()
        };
        let t1 = paper_state_feedback(&plant, &opts).unwrap();
        let general = hinf_state_feedback_lmi(&plant, &opts).unwrap();
        assert!(
            (t1.gamma - general.gamma_reached).abs() < 1e-4 * general.gamma_reached,
            "{} vs {}",
            t1.gamma,
            general.gamma
        );
        assert!(t1.closed_loop_norm <= t1.gamma * (1.0 + 1e-4));
        assert!(t1.gain_norm <= 10.0 * (1.0 + 1e-6));
    }

    /// On a Theorem 2 plant whose optimum is attained (z = x₁, which no control reaches: every
    /// stabilizing controller gives ‖T_zw‖∞ = ‖1/(s + 1)‖∞ = 1), the elimination form that
    /// gives γ₀ and the LMI (53)–(54) as printed have the same minimum, 1. The controller's
    /// LMI carries the decay floor α_b = 0.1 (a tenth of the slowest decay, 1), which the
    /// shifted loop's ‖1/(s + 0.9)‖∞ = 1.11 does not fit under (1 + δ)γ₀: the design backs
    /// off to the next level, √10·γ₀, and its verified norm is the true 1.
    #[test]
    fn theorem_2_level_is_the_printed_lmis_minimum_where_it_is_attained() {
        let a = mat(3, 3, &[-1.0, 0.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, -3.0]);
        let b1 = mat(3, 1, &[1.0, 0.0, 0.5]);
        let b2 = mat(3, 1, &[0.0, 0.0, 1.0]);
        let c1 = mat(1, 3, &[1.0, 0.0, 0.0]);
        let p = GeneralizedPlant::without_feedthrough(a, b1, b2, c1, mat(1, 1, &[0.0])).unwrap();
        let y = mat(1, 3, &[0.0, 1.0, 0.0]);
        let plant = OutputFeedbackPlant::new(p, y, mat(1, 1, &[0.0]), mat(1, 1, &[0.0])).unwrap();
        let mut opts = OutputFeedbackOptions {
            form: OfForm::PaperTheorem2,
            ..OutputFeedbackOptions::default()
        };
        loosen_to(&mut opts.solver, PAPER_TOLERANCE);
        let printed = optimal_level(&plant, &opts).unwrap();
        let gamma0 = theorem2_level(&plant, &opts).unwrap();
        for (name, g) in [("elimination", gamma0), ("printed", printed)] {
            assert!((g - 1.0).abs() < 1e-2, "{name}: {g}");
        }
        let design = paper_output_feedback(&plant, &OutputFeedbackOptions::default()).unwrap();
        assert_eq!(design.gamma_reached, gamma0);
        assert!(design.gamma > gamma0 * (1.0 + DEFAULT_BACKOFF));
        assert!(design.gamma <= gamma0 * 10f64.sqrt() * (1.0 + 1e-9));
        assert!((design.closed_loop_norm - 1.0).abs() < 1e-6);
        assert!(design.closed_loop_max_real <= -0.1);
    }

    #[test]
    fn theorem_1_rejects_feedthrough() {
        let plant = GeneralizedPlant::without_feedthrough(
            mat(1, 1, &[-1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[1.0]),
            mat(1, 1, &[0.5]),
        )
        .unwrap();
        assert!(matches!(
            paper_state_feedback(&plant, &StateFeedbackOptions::default()),
            Err(DesignError::Unsupported(_))
        ));
    }
}
