//! H∞ dynamic output feedback of full order by LMI (Scherer, Gahinet & Chilali 1997;
//! Gahinet & Apkarian 1994), with prescaling, reconstruction of the controller and an
//! a-posteriori check of the closed loop.
//!
//! In the regular case (D₁₁ = 0, D₁₂ of full column rank, D₂₁ of full row rank) the default
//! [`OfForm::Elimination`] solves the equivalent, much smaller LMIs of [`elimination`]
//! instead and computes this module's variables K̂, L̂, M̂, N̂ from their solution; the
//! reconstruction, scaling and verification below are shared.
//!
//! # The LMIs
//!
//! Plant ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₁w + D₁₂u, y = C₂x + D₂₁w (D₂₂ = 0 first, see
//! below); controller ẋc = Ac xc + Bc y, u = Cc xc + Dc y with n_c = n. The closed loop is
//! stable with ‖T_zw‖∞ < γ iff there is P ≻ 0 satisfying the bounded-real inequality. Write
//! P = [X U; Uᵀ ∗], P⁻¹ = [Y V; Vᵀ ∗] (so XY + UVᵀ = I), Π₁ = [Y I; Vᵀ 0], and apply the
//! congruence diag(Π₁, I, I) (the paper's eq. 48 → 49, π there). With the new variables
//!
//! ```text
//! K̂ = X(A + B₂DcC₂)Y + U Bc C₂ Y + X B₂ Cc Vᵀ + U Ac Vᵀ,   L̂ = X B₂ Dc + U Bc,
//! M̂ = Dc C₂ Y + Cc Vᵀ,                                    N̂ = Dc
//! ```
//!
//! the conditions are linear in (X, Y, K̂, L̂, M̂, N̂, γ):
//!
//! ```text
//! ⎡ Y  I ⎤
//! ⎣ I  X ⎦ ≻ 0,      (cf. the paper's eq. 53)
//!
//! ⎡ AY + YAᵀ + B₂M̂ + M̂ᵀB₂ᵀ        ∗                          ∗      ∗   ⎤
//! ⎢ K̂ + (A + B₂N̂C₂)ᵀ             XA + AᵀX + L̂C₂ + C₂ᵀL̂ᵀ      ∗      ∗   ⎥
//! ⎢ (B₁ + B₂N̂D₂₁)ᵀ               (XB₁ + L̂D₂₁)ᵀ               −γI    ∗   ⎥ ≺ 0.
//! ⎣ C₁Y + D₁₂M̂                   C₁ + D₁₂N̂C₂                 D₁₁ + D₁₂N̂D₂₁   −γI ⎦
//! ```
//!
//! The paper's Theorem 2 (eq. 53–54) is the special case Dc = N̂ = 0, D₁₁ = D₁₂ = D₂₁ = 0, in
//! the normalization (−γ²I, −I) of its last two blocks ([`OfForm::PaperTheorem2`]; its variables
//! P₁ = X, P₋₁ = Y, P₂ = U, P₋₂ = V, λ = L̂, ϕ = M̂ and its "X" = K̂).
//!
//! # Reconstruction (the paper's Remark 2 and eq. 50–52)
//!
//! I − XY = W Σ Zᵀ (SVD) gives U = WΣ^{1/2}, V = ZΣ^{1/2} with UVᵀ = I − XY; then
//!
//! ```text
//! Dc = N̂,   Cc = (M̂ − Dc C₂ Y) V⁻ᵀ,   Bc = U⁻¹(L̂ − X B₂ Dc),
//! Ac = U⁻¹ (K̂ − X(A + B₂DcC₂)Y − U Bc C₂ Y − X B₂ Cc Vᵀ) V⁻ᵀ,
//! ```
//!
//! which for Dc = 0 are the paper's eq. (50)–(52). σ_min(I − XY) > 0 by the strict coupling
//! LMI; its condition number is reported ([`OutputFeedbackDesign::coupling_condition`]).
//!
//! # D₂₂ ≠ 0
//!
//! The LMI is solved for ỹ = y − D₂₂u (D₂₂ = 0); a controller K̃ = (Ac, Bc, Cc, Dc) for ỹ is
//! the controller u = R(Cc xc + Dc y), ẋc = (Ac − Bc D₂₂ R Cc) xc + Bc(I − D₂₂ R Dc) y,
//! R = (I + Dc D₂₂)⁻¹, for the measured y.
//!
//! # Decay rate
//!
//! With [`OutputFeedbackOptions::decay_rate`] = α > 0 the same P must also certify
//! He(P(A_cl + αI)) ≺ 0: the closed-loop eigenvalues have Re λ ≤ −α. After the congruence this
//! adds Π₁ᵀ(2αP)Π₁ = 2α·[Y I; I X] to the 2n×2n state block (the variables and the
//! reconstruction stay those of the unshifted A). The bounded-real inequality then holds for the shifted loop, whose H∞ norm is the
//! supremum of σ_max(T_zw(s)) on Re s = −α, ≥ ‖T_zw‖∞ (maximum modulus): γ stays a valid
//! bound, made conservative by the shared P. It keeps the optimizer from leaving slow modes
//! that the H∞ norm does not see (e.g. a barely observable drift of the body's position).
//!
//! # Scaling
//!
//! As for state feedback ([`super::state_feedback`]): x = T x̂, u = S_u û, w = S_w ŵ,
//! z = S_z ẑ, and here also y = S_y ŷ (each row of [C₂T, D₂₁S_w, D₂₂S_u] of max-norm one).
//! The −γI blocks become −γS_w² and −γS_z⁻², the exact congruence that keeps γ's meaning;
//! the controller of the scaled plant maps back as (Âc, B̂c S_y⁻¹, S_u Ĉc, S_u D̂c S_y⁻¹).
//! Strictness: ε·I on the coupling LMI and the 2n×2n state block, the factor (1 + ε) on the
//! γ blocks.
//!
//! # Verification
//!
//! The controller is closed around the *unscaled* plant (including D₂₂), the closed loop must
//! be Hurwitz and its H∞ norm ([`super::hinf_norm()`]) at most γ(1 + verify_tol).

// The elimination form is a form of this design: it takes its options, scaling and level,
// and this module dispatches to it (a parent and its part, not two siblings in a cycle).
pub(crate) mod elimination;

use nalgebra::{DMatrix, DVector};

use super::design::{
    DEFAULT_BACKOFF, DesignError, certified_max_real, check_backoff, check_common_options,
    check_decay_rate, check_paper_decay_floor, first_verified_level, tightened_decay_rate,
};
use super::hinf_norm::{HinfError, hinf_norm, max_real_eigenvalue};
use super::lmi::{LmiProblem, MatExpr, ProblemSize, SolveOptions, SolverStatus, Var};
use super::state_feedback::{PlantScaling, pow2};
use super::system::{GeneralizedPlant, OutputFeedbackPlant, SystemError};
use crate::linalg;

/// Which LMI to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OfForm {
    /// The elimination form (`elimination.rs`): LMIs in X, Y and γ only, the controller
    /// from an explicit formula. The same γ as `General`, much less work for the solver; it
    /// needs [C₂ D₂₁] of full row rank and [B₂; D₁₂] of full column rank, and falls back to
    /// `General` when they are not.
    Elimination,
    /// The general LMI of the module docs (Dc free, all feedthrough terms).
    General,
    /// The paper's Theorem 2: Dc = 0, the γ² normalization; requires D₁₁ = D₁₂ = D₂₁ = D₂₂ = 0.
    /// Its decay rate is the paper's floor α_b (`control/paper.rs`), and a controller slower
    /// than that fails as [`Requirement::PaperDecayFloor`](super::design::Requirement).
    PaperTheorem2,
    /// Not an LMI: the Riccati (DGKF) central controller of `control/realizable.rs`. Only a
    /// design's record of how it was made; [`hinf_output_feedback_lmi`] rejects it.
    Riccati,
}

/// Options of [`hinf_output_feedback_lmi`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFeedbackOptions {
    /// Which LMI.
    pub form: OfForm,
    /// Prescale the plant (recommended).
    pub scaling: bool,
    /// Strictness margin ε.
    pub margin: f64,
    /// Guaranteed decay rate α ≥ 0 of the closed loop (module docs, "Decay rate").
    pub decay_rate: f64,
    /// Relative tolerance of the check ‖T_zw‖∞ ≤ γ(1 + verify_tol) of a design at the optimum
    /// itself (`backoff` = 0, and the paper's Theorem 2); a backed-off design must verify
    /// with ‖T_zw‖∞ ≤ γ exactly.
    pub verify_tol: f64,
    /// Back-off δ ≥ 0 (`control/design.rs`, "Back-off"): the controller is built at
    /// γ = (1 + δ)γ*. Not used by the paper's Theorem 2, which has a back-off of its own.
    pub backoff: f64,
    /// Clarabel settings.
    pub solver: SolveOptions,
}

impl Default for OutputFeedbackOptions {
    fn default() -> Self {
        OutputFeedbackOptions {
            form: OfForm::Elimination,
            scaling: true,
            margin: 1e-6,
            decay_rate: 0.0,
            verify_tol: 1e-4,
            backoff: DEFAULT_BACKOFF,
            solver: SolveOptions::default(),
        }
    }
}

/// The decay rate the LMIs impose: the user's, tightened by [`REQUIREMENT_MARGIN`] so that the
/// controller meets it exactly despite the solver's tolerances.
pub(crate) fn lmi_decay_rate(opts: &OutputFeedbackOptions) -> f64 {
    tightened_decay_rate(opts.decay_rate)
}

/// What one solve of the output-feedback LMIs asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Level {
    /// The optimal level γ*: minimize γ.
    Minimize,
    /// Any solution with γ ≤ the level, no objective (the paper's back-off).
    AtMost(f64),
    /// Any solution with γ = the level, no objective: the back-off of the realizable design
    /// ([`super::design`] docs, "Back-off").
    Fixed(f64),
}

/// The constraint on the γ variable of a solve: γ ≤ level (`AtMost`) or γ = level
/// (`Fixed`), with `value` the variable's value at the level; nothing for `Minimize`.
pub(crate) fn constrain_level(
    lmi: &mut LmiProblem,
    gamma: &Var,
    level: Level,
    value: impl Fn(f64) -> f64,
) -> Result<(), DesignError> {
    let minus = |v: f64| {
        gamma
            .expr()
            .neg()
            .add_constant(&DMatrix::from_element(1, 1, v))
    };
    match level {
        Level::Minimize => {}
        Level::AtMost(l) => {
            lmi.nonneg(&minus(value(l))?)?;
        }
        Level::Fixed(l) => {
            lmi.zero(&minus(value(l))?)?;
        }
    }
    Ok(())
}

/// Diagonal scalings of an output-feedback plant: those of [`PlantScaling`] and y = S_y ŷ.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFeedbackScaling {
    /// T, S_u, S_w, S_z.
    pub base: PlantScaling,
    /// Diagonal of S_y.
    pub measured: DVector<f64>,
}

impl OutputFeedbackScaling {
    /// All factors one.
    pub fn identity(plant: &OutputFeedbackPlant) -> OutputFeedbackScaling {
        OutputFeedbackScaling {
            base: PlantScaling::identity(plant.plant()),
            measured: DVector::from_element(plant.nmeasured(), 1.0),
        }
    }

    /// [`PlantScaling::compute`], and S_y making each row of [C₂T, D₂₁S_w, D₂₂S_u] of max-norm
    /// one (powers of two).
    pub fn compute(plant: &OutputFeedbackPlant) -> OutputFeedbackScaling {
        let base = PlantScaling::compute(plant.plant());
        let measured = DVector::from_fn(plant.nmeasured(), |i, _| {
            let mut m = 0.0f64;
            for (j, t) in base.state.iter().enumerate() {
                m = m.max((plant.c2()[(i, j)] * t).abs());
            }
            for (j, s) in base.disturbance.iter().enumerate() {
                m = m.max((plant.d21()[(i, j)] * s).abs());
            }
            for (j, s) in base.control.iter().enumerate() {
                m = m.max((plant.d22()[(i, j)] * s).abs());
            }
            pow2(m)
        });
        OutputFeedbackScaling { base, measured }
    }

    /// The scaled plant.
    pub fn apply(&self, plant: &OutputFeedbackPlant) -> Result<OutputFeedbackPlant, SystemError> {
        let p = self.base.apply(plant.plant())?;
        if self.measured.len() != plant.nmeasured() {
            return Err(SystemError::DimensionMismatch {
                name: "measured",
                got: (self.measured.len(), 1),
                expected: (plant.nmeasured(), 1),
            });
        }
        if self.measured.iter().any(|&s| !(s.is_finite() && s > 0.0)) {
            return Err(SystemError::InvalidScaling("measured"));
        }
        let syi = DMatrix::from_diagonal(&self.measured.map(|v| 1.0 / v));
        let t = DMatrix::from_diagonal(&self.base.state);
        let sw = DMatrix::from_diagonal(&self.base.disturbance);
        let su = DMatrix::from_diagonal(&self.base.control);
        OutputFeedbackPlant::new(
            p,
            &syi * plant.c2() * &t,
            &syi * plant.d21() * &sw,
            &syi * plant.d22() * &su,
        )
    }
}

/// Result of [`hinf_output_feedback_lmi`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFeedbackDesign {
    /// The LMI actually solved: [`OfForm::Elimination`] falls back to [`OfForm::General`]
    /// outside the regular case.
    pub form: OfForm,
    /// Controller state matrix.
    pub ac: DMatrix<f64>,
    /// Controller input matrix (from y).
    pub bc: DMatrix<f64>,
    /// Controller output matrix (to u).
    pub cc: DMatrix<f64>,
    /// Controller feedthrough.
    pub dc: DMatrix<f64>,
    /// γ of the LMI (an upper bound on the closed-loop norm).
    pub gamma: f64,
    /// The γ the minimizing solve stopped at (the optimum γ* of a regular problem); `gamma` is
    /// above it when the design was built at a back-off level. For the paper's singular
    /// Theorem 2 it is γ₀, where its minimizing solve stopped, and the design's solution may
    /// end below it (`control/paper.rs`, "The level of Theorem 2's controller").
    pub gamma_reached: f64,
    /// ‖T_zw‖∞ of the closed loop (Bruinsma–Steinbuch), ≤ γ(1 + verify_tol).
    pub closed_loop_norm: f64,
    /// Largest real part of the closed-loop eigenvalues (< 0).
    pub closed_loop_max_real: f64,
    /// Largest real part of the controller's eigenvalues (the controller itself may be
    /// unstable).
    pub controller_max_real: f64,
    /// Condition number σ_max/σ_min of I − XY (scaled coordinates); for [`OfForm::Riccati`]
    /// 1/(1 − ρ(X∞Y∞)/γ²), the size of (I − γ⁻²Y∞X∞)⁻¹ in the central controller.
    pub coupling_condition: f64,
    /// The scaling used.
    pub scaling: OutputFeedbackScaling,
    /// Clarabel's status (`Solved`, or `AlmostSolved` if the options accept it).
    pub status: SolverStatus,
    /// Clarabel iterations.
    pub iterations: u32,
    /// Clarabel solve time in seconds.
    pub solve_time: f64,
    /// Size of the conic problem.
    pub size: ProblemSize,
}

/// H∞ output-feedback synthesis by LMI: minimize γ subject to the LMIs of the module docs.
pub fn hinf_output_feedback_lmi(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
) -> Result<OutputFeedbackDesign, DesignError> {
    check_common_options(opts.margin, opts.verify_tol, opts.decay_rate)?;
    plant.check_attenuation_problem()?;
    if opts.form == OfForm::Riccati {
        return Err(DesignError::InvalidOption(
            "OfForm::Riccati is not an LMI; see control::realizable_output_feedback",
        ));
    }
    if opts.form == OfForm::PaperTheorem2 {
        if opts.decay_rate != 0.0 {
            return Err(DesignError::InvalidOption(
                "Theorem 2 has no decay-rate constraint; decay_rate must be 0",
            ));
        }
        let p = plant.plant();
        for (name, m) in [
            ("D11", p.d11()),
            ("D12", p.d12()),
            ("D21", plant.d21()),
            ("D22", plant.d22()),
        ] {
            if m.iter().any(|&v| v != 0.0) {
                return Err(DesignError::Unsupported(format!(
                    "the paper's Theorem 2 assumes z = C1 x and y = C2 x, but {name} ≠ 0"
                )));
            }
        }
    }
    check_backoff(opts.backoff)?;
    if opts.backoff == 0.0 || opts.form == OfForm::PaperTheorem2 {
        return attempt(plant, opts, Level::Minimize)?.1;
    }
    let gamma_opt = optimal_level(plant, opts)?;
    let design = first_verified_level(gamma_opt, opts.backoff, |level| {
        let (_, solved) = solve(plant, opts, Level::Fixed(level), true)?;
        match solved.design(plant, opts, 0.0) {
            Ok(design) => Ok(Ok(design)),
            Err(e @ DesignError::VerificationFailed { .. }) => Ok(Err(e)),
            Err(e) => Err(e),
        }
    })?;
    Ok(OutputFeedbackDesign {
        gamma_reached: gamma_opt,
        ..design
    })
}

/// One solve of the LMIs at a [`Level`], and the reconstruction and verification of its
/// controller (with `opts.verify_tol`): the γ of the LMI solution, and the verified design or
/// why it failed. An error of the outer `Result` means the LMI was not solved.
pub(crate) fn attempt(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
    level: Level,
) -> Result<(f64, Result<OutputFeedbackDesign, DesignError>), DesignError> {
    let (gamma, solved) = solve(plant, opts, level, true)?;
    Ok((gamma, solved.design(plant, opts, opts.verify_tol)))
}

/// The optimal level γ* of the LMIs alone, without a controller: the minimizing solve of
/// `opts.form`. For [`OfForm::Elimination`] the projected LMIs in X, Y and γ whatever the ranks
/// of D₁₂ and D₂₁ (they characterize the levels a controller of the plant's order reaches for
/// any plant; only the explicit controller needs the regular case, [`elimination`]).
pub(crate) fn optimal_level(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
) -> Result<f64, DesignError> {
    Ok(solve(plant, opts, Level::Minimize, false)?.0)
}

/// One solve of the LMIs at a [`Level`]: γ (the level itself for `Central`) and the solution.
/// Without `controller` (only γ is wanted) the elimination form is solved whatever the ranks
/// of D₁₂ and D₂₁, which its explicit controller needs ([`elimination::build`]).
fn solve(
    plant: &OutputFeedbackPlant,
    opts: &OutputFeedbackOptions,
    level: Level,
    controller: bool,
) -> Result<(f64, Solved), DesignError> {
    // Solve for ỹ = y − D₂₂u.
    let p0 = OutputFeedbackPlant::new(
        plant.plant().clone(),
        plant.c2().clone(),
        plant.d21().clone(),
        DMatrix::zeros(plant.nmeasured(), plant.plant().ncontrols()),
    )?;
    let scaling = if opts.scaling {
        OutputFeedbackScaling::compute(&p0)
    } else {
        OutputFeedbackScaling::identity(&p0)
    };
    let sp = scaling.apply(&p0)?;
    let eliminated = match opts.form {
        OfForm::Elimination => elimination::build(&sp, &scaling, opts, level, controller)?,
        _ => None,
    };
    let lmi = match eliminated {
        Some(lmi) => Formulated::Eliminated(lmi),
        None => Formulated::Convexified(build(&sp, &scaling, opts, level)?),
    };
    let (problem, gamma_var) = match &lmi {
        Formulated::Eliminated(l) => (&l.problem, &l.gamma),
        Formulated::Convexified(l) => (&l.problem, &l.gamma),
    };
    let sol = problem.solve(&opts.solver)?;
    let gamma = match (level, opts.form) {
        (Level::Fixed(l), _) => l,
        (_, OfForm::General | OfForm::Elimination | OfForm::Riccati) => sol.scalar(gamma_var)?,
        (_, OfForm::PaperTheorem2) => sol.scalar(gamma_var)?.max(0.0).sqrt(),
    };
    Ok((
        gamma,
        Solved {
            scaling,
            sp,
            lmi,
            sol,
            gamma,
        },
    ))
}

/// A solved LMI problem with what its controller needs.
struct Solved {
    scaling: OutputFeedbackScaling,
    /// The scaled plant with D₂₂ = 0.
    sp: OutputFeedbackPlant,
    lmi: Formulated,
    sol: super::lmi::LmiSolution,
    gamma: f64,
}

impl Solved {
    /// The controller of the solution, for the measured y of `plant`, verified: stable, and
    /// ‖T_zw‖∞ ≤ γ(1 + verify_tol).
    fn design(
        &self,
        plant: &OutputFeedbackPlant,
        opts: &OutputFeedbackOptions,
        verify_tol: f64,
    ) -> Result<OutputFeedbackDesign, DesignError> {
        let Solved {
            scaling,
            sp,
            lmi,
            sol,
            gamma,
        } = self;
        let gamma = *gamma;
        let rec = match lmi {
            Formulated::Eliminated(l) => {
                let (xs, ys) = (sol.value(&l.x)?, sol.value(&l.y)?);
                let v = elimination::controller_variables(sp, scaling, opts, &xs, &ys, gamma)?;
                reconstruct(sp, &xs, &ys, &v.k, &v.l, &v.m, &v.n)?
            }
            Formulated::Convexified(l) => {
                let xs = sol.value(&l.x)?;
                let ys = sol.value(&l.y)?;
                let kh = sol.value(&l.k)?;
                let lh = sol.value(&l.l)?;
                let mh = sol.value(&l.m)?;
                let nh = match &l.n {
                    Some(n) => sol.value(n)?,
                    None => DMatrix::zeros(sp.plant().ncontrols(), sp.nmeasured()),
                };
                reconstruct(sp, &xs, &ys, &kh, &lh, &mh, &nh)?
            }
        };

        // Back to the plant's units, then the measured y (D₂₂).
        let syi = DMatrix::from_diagonal(&scaling.measured.map(|v| 1.0 / v));
        let su = DMatrix::from_diagonal(&scaling.base.control);
        let (ac, bc, cc, dc) = (rec.ac, &rec.bc * &syi, &su * &rec.cc, &su * &rec.dc * &syi);
        let (ac, bc, cc, dc) = with_d22(plant.d22(), ac, bc, cc, dc)?;

        let cl = plant.closed_loop(&ac, &bc, &cc, &dc)?;
        let max_real = certified_max_real(cl.a())?;
        let norm = hinf_norm(&cl)?.value;
        if norm > gamma * (1.0 + verify_tol) {
            return Err(DesignError::VerificationFailed {
                gamma,
                closed_loop: norm,
            });
        }
        if opts.form == OfForm::PaperTheorem2 {
            check_paper_decay_floor(max_real, opts.decay_rate)?;
        } else {
            check_decay_rate(max_real, opts.decay_rate)?;
        }
        let controller_max_real = max_real_eigenvalue(&ac)?;
        Ok(OutputFeedbackDesign {
            form: match lmi {
                Formulated::Eliminated(_) => OfForm::Elimination,
                Formulated::Convexified(_) if opts.form == OfForm::PaperTheorem2 => {
                    OfForm::PaperTheorem2
                }
                Formulated::Convexified(_) => OfForm::General,
            },
            ac,
            bc,
            cc,
            dc,
            gamma,
            gamma_reached: gamma,
            closed_loop_norm: norm,
            closed_loop_max_real: max_real,
            controller_max_real,
            coupling_condition: rec.coupling_condition,
            scaling: scaling.clone(),
            status: sol.status,
            iterations: sol.iterations,
            solve_time: sol.solve_time,
            size: sol.size,
        })
    }
}

/// The LMIs actually solved: the elimination form or the convexified one.
enum Formulated {
    Eliminated(elimination::EliminationLmi),
    Convexified(OfLmi),
}

/// The LMI problem and its variables.
struct OfLmi {
    problem: LmiProblem,
    x: super::lmi::Var,
    y: super::lmi::Var,
    k: super::lmi::Var,
    l: super::lmi::Var,
    m: super::lmi::Var,
    n: Option<super::lmi::Var>,
    gamma: super::lmi::Var,
}

/// The LMIs of the module docs for the scaled plant `sp` (D₂₂ = 0).
fn build(
    sp: &OutputFeedbackPlant,
    scaling: &OutputFeedbackScaling,
    opts: &OutputFeedbackOptions,
    level: Level,
) -> Result<OfLmi, DesignError> {
    let p = sp.plant();
    let (n, nw, nu, nz, ny) = sp.dimensions();
    let eps = opts.margin;
    let mut lmi = LmiProblem::new();
    lmi.set_strict_margin(eps)?;
    let x = lmi.symmetric(n);
    let y = lmi.symmetric(n);
    let k = lmi.full(n, n);
    let l = lmi.full(n, ny);
    let m = lmi.full(nu, n);
    let nvar = (opts.form != OfForm::PaperTheorem2).then(|| lmi.full(nu, ny));
    let gamma = lmi.scalar();
    let (xe, ye, ke, le, me) = (x.expr(), y.expr(), k.expr(), l.expr(), m.expr());
    let ne = nvar.map_or_else(|| MatExpr::zeros(nu, ny), |v| v.expr());
    let (a, b1, b2, c1, d11, d12) = (p.a(), p.b1(), p.b2(), p.c1(), p.d11(), p.d12());
    let (c2, d21) = (sp.c2(), sp.d21());

    let eye = |k| DMatrix::<f64>::identity(k, k);
    let alpha = lmi_decay_rate(opts);
    let m11 = ye
        .scale(2.0 * alpha)
        .add(&ye.left_mul(a)?.add(&me.left_mul(b2)?)?.plus_transpose()?)?
        .add_constant(&(eye(n) * eps))?;
    // Upper blocks: (1,2) = K̂ᵀ + A + B₂N̂C₂, (1,3) = B₁ + B₂N̂D₂₁, (1,4) = (C₁Y + D₁₂M̂)ᵀ,
    // (2,3) = XB₁ + L̂D₂₁, (2,4) = (C₁ + D₁₂N̂C₂)ᵀ, (3,4) = (D₁₁ + D₁₂N̂D₂₁)ᵀ.
    let m12 = ke
        .transpose()
        .add(&ne.left_mul(b2)?.right_mul(c2)?)?
        .add_constant(&(a + eye(n) * (2.0 * alpha)))?;
    let m22 = xe
        .scale(2.0 * alpha)
        .add(
            &xe.left_mul(&a.transpose())?
                .add(&le.right_mul(c2)?)?
                .plus_transpose()?,
        )?
        .add_constant(&(eye(n) * eps))?;
    let m13 = ne.left_mul(b2)?.right_mul(d21)?.add_constant(b1)?;
    let m14 = ye.left_mul(c1)?.add(&me.left_mul(d12)?)?.transpose();
    let m23 = xe.right_mul(b1)?.add(&le.right_mul(d21)?)?;
    let m24 = ne
        .left_mul(d12)?
        .right_mul(c2)?
        .add_constant(c1)?
        .transpose();
    let m34 = ne
        .left_mul(d12)?
        .right_mul(d21)?
        .add_constant(d11)?
        .transpose();
    let sw2 = DMatrix::from_diagonal(&scaling.base.disturbance.map(|v| -(1.0 + eps) * v * v));
    let szm2 = DMatrix::from_diagonal(&scaling.base.performance.map(|v| -(1.0 + eps) / (v * v)));
    let (m33, m44) = match opts.form {
        // −γ S_w², −γ S_z⁻² (`Riccati` is rejected before any LMI is built)
        OfForm::General | OfForm::Elimination | OfForm::Riccati => (
            gamma.expr().scalar_times(&sw2)?,
            gamma.expr().scalar_times(&szm2)?,
        ),
        // −γ² S_w², −S_z⁻² (γ² is the variable)
        OfForm::PaperTheorem2 => (gamma.expr().scalar_times(&sw2)?, MatExpr::constant(szm2)),
    };
    let big = MatExpr::sym_block(&[
        vec![Some(m11), Some(m12), Some(m13), Some(m14)],
        vec![None, Some(m22), Some(m23), Some(m24)],
        vec![None, None, Some(m33), Some(m34)],
        vec![None, None, None, Some(m44)],
    ])?;
    debug_assert_eq!(big.shape(), (2 * n + nw + nz, 2 * n + nw + nz));
    let coupling = MatExpr::sym_block(&[
        vec![Some(ye.clone()), Some(MatExpr::identity(n))],
        vec![None, Some(xe.clone())],
    ])?;
    lmi.pd(&coupling)?;
    lmi.nsd(&big)?;
    // γ itself, or γ² in the paper's normalization.
    let value = |l: f64| match opts.form {
        OfForm::General | OfForm::Elimination | OfForm::Riccati => l,
        OfForm::PaperTheorem2 => l * l,
    };
    constrain_level(&mut lmi, &gamma, level, value)?;
    if level == Level::Minimize {
        lmi.minimize(&gamma.expr())?;
    }
    Ok(OfLmi {
        problem: lmi,
        x,
        y,
        k,
        l,
        m,
        n: nvar,
        gamma,
    })
}

/// A reconstructed controller of the scaled plant.
struct Reconstruction {
    ac: DMatrix<f64>,
    bc: DMatrix<f64>,
    cc: DMatrix<f64>,
    dc: DMatrix<f64>,
    /// σ_max/σ_min of I − XY.
    coupling_condition: f64,
}

/// The controller from the LMI variables (module docs, "Reconstruction").
fn reconstruct(
    sp: &OutputFeedbackPlant,
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    kh: &DMatrix<f64>,
    lh: &DMatrix<f64>,
    mh: &DMatrix<f64>,
    nh: &DMatrix<f64>,
) -> Result<Reconstruction, DesignError> {
    let p: &GeneralizedPlant = sp.plant();
    let n = p.nstates();
    let (a, b2, c2) = (p.a(), p.b2(), sp.c2());
    let coupling = DMatrix::identity(n, n) - x * y;
    let svd = crate::linalg::svd(&coupling).ok_or(HinfError::Numerical("SVD of I − XY"))?;
    let s = &svd.singular_values;
    let (smax, smin) = (s.max(), s.min());
    if n > 0 && !(smin > 1e-14 * smax) {
        return Err(DesignError::Reconstruction(format!(
            "I − XY is singular (σ_min/σ_max = {:.3e}): the controller cannot be recovered",
            smin / smax
        )));
    }
    let w = svd.u;
    let zt = svd.v.transpose();
    let sqrt = s.map(f64::sqrt);
    let isqrt = s.map(|v| 1.0 / v.sqrt());
    // U = W Σ^{1/2}, V = Z Σ^{1/2}; U⁻¹ = Σ^{-1/2} Wᵀ, V⁻ᵀ = Z Σ^{-1/2}, Vᵀ = Σ^{1/2} Zᵀ.
    let u = &w * DMatrix::from_diagonal(&sqrt);
    let uinv = DMatrix::from_diagonal(&isqrt) * w.transpose();
    let vt = DMatrix::from_diagonal(&sqrt) * &zt;
    let vinv_t = zt.transpose() * DMatrix::from_diagonal(&isqrt);
    let dc = nh.clone();
    let cc = (mh - &dc * c2 * y) * &vinv_t;
    let bc = &uinv * (lh - x * b2 * &dc);
    let ac = &uinv
        * (kh - x * (a + b2 * &dc * c2) * y - &u * &bc * c2 * y - x * b2 * &cc * &vt)
        * &vinv_t;
    if [&ac, &bc, &cc, &dc]
        .iter()
        .any(|m| m.iter().any(|v| !v.is_finite()))
    {
        return Err(DesignError::Reconstruction(
            "the reconstructed controller has non-finite entries".into(),
        ));
    }
    Ok(Reconstruction {
        ac,
        bc,
        cc,
        dc,
        coupling_condition: if n > 0 { smax / smin } else { 1.0 },
    })
}

/// Controller matrices (Ac, Bc, Cc, Dc).
type ControllerMatrices = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// The controller for the measured y = ỹ + D₂₂u of a controller designed for ỹ.
fn with_d22(
    d22: &DMatrix<f64>,
    ac: DMatrix<f64>,
    bc: DMatrix<f64>,
    cc: DMatrix<f64>,
    dc: DMatrix<f64>,
) -> Result<ControllerMatrices, DesignError> {
    if d22.iter().all(|&v| v == 0.0) {
        return Ok((ac, bc, cc, dc));
    }
    let nu = dc.nrows();
    let r = linalg::inverse(&(DMatrix::identity(nu, nu) + &dc * d22))
        .ok_or(SystemError::IllPosedLoop)?;
    let ny = d22.nrows();
    let ac2 = &ac - &bc * d22 * &r * &cc;
    let bc2 = &bc * (DMatrix::identity(ny, ny) - d22 * &r * &dc);
    Ok((ac2, bc2, &r * &cc, &r * &dc))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::state_feedback::{StateFeedbackOptions, hinf_state_feedback_lmi};

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    /// ẋ = −x + w + u, z = [x; u/2]: the state-feedback optimum is γ* = 1/√5 (K = −4). With the
    /// state measured (y = x + σv) the output feedback approaches it as σ → 0.
    fn first_order(sigma: f64) -> OutputFeedbackPlant {
        let p = GeneralizedPlant::without_feedthrough(
            mat(1, 1, &[-1.0]),
            mat(1, 2, &[1.0, 0.0]),
            mat(1, 1, &[1.0]),
            mat(2, 1, &[1.0, 0.0]),
            mat(2, 1, &[0.0, 0.5]),
        )
        .unwrap();
        OutputFeedbackPlant::new(
            p,
            mat(1, 1, &[1.0]),
            mat(1, 2, &[0.0, sigma]),
            mat(1, 1, &[0.0]),
        )
        .unwrap()
    }

    #[test]
    fn measured_state_gives_the_state_feedback_optimum() {
        let opt = 1.0 / 5f64.sqrt();
        let mut last = f64::INFINITY;
        for sigma in [0.3, 0.03, 0.003] {
            let d =
                hinf_output_feedback_lmi(&first_order(sigma), &OutputFeedbackOptions::default())
                    .unwrap();
            assert!(d.closed_loop_norm <= d.gamma * (1.0 + 1e-4));
            // The optimum γ* (the design itself is backed off 1 % above it).
            assert!(
                d.gamma_reached >= opt * (1.0 - 1e-4),
                "σ = {sigma}: {} < γ*",
                d.gamma_reached
            );
            assert!(
                d.gamma_reached <= last * (1.0 + 1e-6),
                "γ must not grow as the noise shrinks"
            );
            last = d.gamma_reached;
        }
        assert!(last < opt * 1.01, "{last} vs {opt}");
        // The state-feedback LMI agrees on the optimum.
        let sf =
            hinf_state_feedback_lmi(first_order(0.0).plant(), &StateFeedbackOptions::default())
                .unwrap();
        assert!((sf.gamma_reached - opt).abs() < 1e-4);
    }

    #[test]
    fn decay_rate_is_guaranteed() {
        let opts = OutputFeedbackOptions {
            decay_rate: 3.0,
            ..OutputFeedbackOptions::default()
        };
        let d = hinf_output_feedback_lmi(&first_order(0.1), &opts).unwrap();
        assert!(
            d.closed_loop_max_real <= -3.0 + 1e-6,
            "{}",
            d.closed_loop_max_real
        );
        let free =
            hinf_output_feedback_lmi(&first_order(0.1), &OutputFeedbackOptions::default()).unwrap();
        assert!(d.gamma >= free.gamma * (1.0 - 1e-6));
    }

    #[test]
    fn paper_form_rejects_feedthrough_and_bad_options_are_errors() {
        let opts = OutputFeedbackOptions {
            form: OfForm::PaperTheorem2,
            ..OutputFeedbackOptions::default()
        };
        // D12 ≠ 0 (z contains u/2).
        assert!(matches!(
            hinf_output_feedback_lmi(&first_order(0.1), &opts),
            Err(DesignError::Unsupported(_))
        ));
        let bad = OutputFeedbackOptions {
            decay_rate: -1.0,
            ..OutputFeedbackOptions::default()
        };
        assert!(matches!(
            hinf_output_feedback_lmi(&first_order(0.1), &bad),
            Err(DesignError::InvalidOption(_))
        ));
    }

    #[test]
    fn scaling_round_trip() {
        let p = first_order(0.1);
        let s = OutputFeedbackScaling::compute(&p);
        let sp = s.apply(&p).unwrap();
        assert!(sp.c2().amax() <= 1.0 + 1e-12);
        let mut bad = OutputFeedbackScaling::identity(&p);
        bad.measured[0] = -1.0;
        assert_eq!(bad.apply(&p), Err(SystemError::InvalidScaling("measured")));
    }
}
