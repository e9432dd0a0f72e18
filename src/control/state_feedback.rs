//! H∞ state-feedback synthesis by LMI (bounded-real lemma after the change of variables
//! Y = KQ), with prescaling and an a-posteriori check of the closed loop.
//!
//! # The LMI
//!
//! For the plant ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₁w + D₁₂u and u = Kx, the closed loop
//! (A + B₂K, B₁, C₁ + D₁₂K, D₁₁) is stable with ‖T_zw‖∞ < γ iff there is Q ≻ 0 with
//! (bounded-real lemma, congruence with diag(Q, I, I), Y = KQ)
//!
//! ```text
//! ⎡ AQ + QAᵀ + B₂Y + YᵀB₂ᵀ    B₁     QC₁ᵀ + YᵀD₁₂ᵀ ⎤
//! ⎢ B₁ᵀ                      −γI    D₁₁ᵀ           ⎥ ≺ 0 ,      Q ≻ 0 .
//! ⎣ C₁Q + D₁₂Y               D₁₁    −γI            ⎦
//! ```
//!
//! This is linear in (Q, Y, γ); we minimize γ and recover K = YQ⁻¹. It is the paper's LMI
//! (36) (there with γ² in the (2,2) block and −I in the (3,3) block, an equivalent
//! normalization; the paper's (37) writes KQ for the new variable Y) extended by D₁₁ and D₁₂.
//!
//! # Without D₁₁
//!
//! When D₁₁ = 0 (as in the realizable formulation of a car: no disturbance reaches a
//! performance output directly) the Schur complement of the disturbance block and the change
//! of variables Q → γQ give the equivalent two-block LMI, linear in (Q, Y, γ²):
//!
//! ```text
//! ⎡ AQ + QAᵀ + B₂Y + YᵀB₂ᵀ + B₁B₁ᵀ    QC₁ᵀ + YᵀD₁₂ᵀ ⎤
//! ⎣ C₁Q + D₁₂Y                       −γ² I          ⎦ ≺ 0 ,      Q ≻ 0 ,
//! ```
//!
//! (the Riccati inequality A_cl Q + QA_clᵀ + B₁B₁ᵀ + QC_clᵀC_clQ/γ² ≺ 0). Its side is n + n_z
//! instead of n + n_w + n_z, and disturbance channels with zero columns of B₁ (sensor noise,
//! which a state feedback does not see) drop out of B₁B₁ᵀ by themselves: on the 8-DOF car the
//! PSD block shrinks from 41 to 29 rows, and an interior-point iteration, dominated by a dense
//! factorization of the cone's block, costs about a third. We minimize γ² and recover
//! K = YQ⁻¹ as before (K does not depend on the normalization of Q).
//!
//! # Objective unit
//!
//! The solver's variable is γ/γ_ref (or γ²/γ_ref²) with γ_ref the open-loop norm ‖T_zw‖∞
//! (u = 0) when the plant is stable, else 1. The LMIs are the same; Clarabel's iterates are
//! not: with γ itself (≈ 124 on the 8-DOF car) they take about 60 iterations, with a variable of
//! order one about 18.
//!
//! # Scaling
//!
//! Before solving, x = T x̂, u = S_u û, w = S_w ŵ, z = S_z ẑ with positive diagonal T, S_u,
//! S_w, S_z (powers of two, see [`PlantScaling::compute`]). With Q = T Q̂ T, Y = S_u Ŷ T the
//! LMI is, exactly, the congruence diag(T, S_w⁻¹, S_z) · M̂ · diag(T, S_w⁻¹, S_z) of
//!
//! ```text
//!      ⎡ ÂQ̂ + Q̂Âᵀ + B̂₂Ŷ + ŶᵀB̂₂ᵀ    B̂₁        Q̂Ĉ₁ᵀ + ŶᵀD̂₁₂ᵀ ⎤
//! M̂ =  ⎢ B̂₁ᵀ                      −γ S_w²    D̂₁₁ᵀ           ⎥
//!      ⎣ Ĉ₁Q̂ + D̂₁₂Ŷ               D̂₁₁        −γ S_z⁻²        ⎦
//! ```
//!
//! with Â = T⁻¹AT, B̂₁ = T⁻¹B₁S_w, B̂₂ = T⁻¹B₂S_u, Ĉ₁ = S_z⁻¹C₁T, D̂₁₁ = S_z⁻¹D₁₁S_w,
//! D̂₁₂ = S_z⁻¹D₁₂S_u; γ keeps its meaning. After solving, Q = T Q̂ T, Y = S_u Ŷ T and
//! K = S_u (Ŷ Q̂⁻¹) T⁻¹.
//!
//! In the form without D₁₁ the variables are Q = σ T Q̂ T and Y = σ S_u Ŷ T with σ = s_w⁻²
//! (s_w the largest disturbance scale), so that the constant B̂₁ S_w⁻² B̂₁ᵀ/σ is of order
//! one, and the (2,2) block is −γ² S_z⁻²/σ.
//!
//! Strictness: Q̂ ⪰ εI, and M̂ ≺ 0 is imposed as M̂ + diag(εI, εγS_w², εγS_z⁻²) ⪯ 0, i.e. an
//! absolute margin on the (scaled, O(1)) state block and the relative factor (1 + ε) on the
//! γ blocks, so that the margin changes γ by the factor 1 + ε whatever the units of w and z.
//!
//! # The optimal level
//!
//! Without a gain bound, γ* is found with Y eliminated (projection lemma): with W = [W₁; W₂] an
//! orthonormal basis of ker [B̂₂ᵀ D̂₁₂ᵀ] (needs [B̂₂; D̂₁₂] of full column rank, else the joint
//! LMI is solved),
//!
//! ```text
//! ⎡ Wᵀ ⎡ÂQ̂ + Q̂Âᵀ   Q̂Ĉ₁ᵀ    ⎤ W    Wᵀ ⎡B̂₁ ⎤ ⎤
//! ⎢    ⎣Ĉ₁Q̂        −γS_z⁻² ⎦         ⎣D̂₁₁⎦ ⎥ ⪯ 0,    ⎡ −γS_w²  D̂₁₁ᵀ  ⎤ ⪯ 0,    Q̂ ⪰ 0,
//! ⎣ ∗                              −γS_w²   ⎦          ⎣ D̂₁₁     −γS_z⁻² ⎦
//! ```
//!
//! linear in (Q̂, γ), without margins: the minimum of these closed LMIs is the infimum of the
//! strict joint ones. That infimum is often approached only as the gain grows without bound
//! (Q singular, Y unbounded); the joint LMI's minimum then stops where Clarabel's feasibility
//! test, relative to ‖x‖, accepts a point 1–10 % above γ* (corpus chains, a quarter car). Here
//! the variables stay bounded. The controller is then the joint LMI's at the backed-off level.
//!
//! # Optional gain bound
//!
//! With [`StateFeedbackOptions::gain_bound`] = κ two LMIs in a new scalar variable q are added (in
//! the original coordinates):
//!
//! ```text
//! Q ⪰ qI      and      ⎡ q I     Y/κ ⎤ ⪰ 0   ⇔   Y Q⁻¹ Yᵀ = K Q Kᵀ ⪯ κ²q I ,
//!                      ⎣ Yᵀ/κ    Q   ⎦
//! ```
//!
//! linear in (Q, Y, q) for fixed κ. Together they give q K Kᵀ ⪯ K Q Kᵀ ⪯ κ²q I, i.e. the
//! spectral norm ‖K‖₂ ≤ κ (q > 0; q = 0 forces Y = 0, K = 0). The bound is sufficient, not
//! necessary (it is tight when Q is close to a multiple of I), so γ may rise more than the
//! bound alone requires; it is in the plant's own units, which should be chosen accordingly.
//! (A fixed q = 1, Q ⪰ I, would tie the bound to the units of the states: Q scales like x²,
//! and for a car on a road input in metres Q ⪰ I m² excludes nearly all good designs.)
//!
//! In the scaled variables the two LMIs are Q̂ ⪰ qT⁻² and [q S_u⁻², Ŷ/κ; Ŷᵀ/κ, Q̂] ⪰ 0
//! ([`add_gain_bound`]), where q's coefficients in the second are max S_u⁻²/max T⁻² times
//! those in the first (6e-8 on the 8-DOF car). Its content can then lie at Clarabel's
//! residuals: a point that meets both cones to the solver's tolerance with q of the wrong
//! sign (which holds Ŷ near 0 instead of bounding it: the quarter car with its force in mN)
//! or whose Q̂, Ŷ certify a larger bound than κ (the 8-DOF car at κ = 1e4: ‖K‖₂ = 1.57e4 at
//! the minimizing point, below the bounded optimum, so that the back-off level's solve
//! failed). The minimizing solve is therefore checked: where its point does not resolve the
//! bound (q ≤ 0, or √(λ_max(YQ⁻¹Yᵀ)/λ_min(Q)) > κ), it is solved again with the second LMI
//! weighted by the congruence diag(aI, I), a² ≈ max T⁻²/max S_u⁻² (the robust design's
//! weighting), whose back-off keeps that weighting. An unresolved point is not a failed
//! design, though: its own back-off level often verifies, and on corpus plants at a lower γ
//! than the weighted design's (by up to 0.6 %). So there both designs are completed, each to
//! its first verified level, and the one with the lower γ is taken, the unweighted one where
//! the two are within a relative 10⁻⁶ ([`GAMMA_TIE`]); where only one verifies (the other a
//! solver failure, or no level that verifies), that one. The unweighted form stays the first
//! try, and the only one where it resolves the bound: there its minimum was as low or lower
//! on the random plants of `tests/it/synth_corpus.rs` (the weighted one landed up to 5.8 %
//! higher there, reporting `Solved`); README, "H∞ synthesis", has the figures.
//!
//! # Decay rate
//!
//! With [`StateFeedbackOptions::decay_rate`] = α > 0 the (1,1) block gets + 2αQ (A → A + αI): the
//! same Q then also proves Re λ(A + B₂K) ≤ −α, and γ bounds the norm of the shifted loop,
//! sup_ω σ_max(T_zw(jω − α)) ≥ ‖T_zw‖∞ (maximum modulus), so γ stays a valid, more
//! conservative bound.
//!
//! # Verification
//!
//! The result is checked independently of the LMI solver: A + B₂K must be Hurwitz and the
//! closed-loop H∞ norm (Bruinsma–Steinbuch, [`super::hinf_norm()`]) must not exceed
//! γ·(1 + [`StateFeedbackOptions::verify_tol`]); otherwise an error is returned.

use nalgebra::{DMatrix, DVector, stack};

use super::design::{
    DEFAULT_BACKOFF, DesignError, REQUIREMENT_MARGIN, Requirement, certified_max_real,
    check_backoff, check_common_options, check_decay_rate, first_verified_level,
    tightened_decay_rate,
};
use super::hinf_norm::{HinfError, hinf_norm};
use super::lmi::{
    LmiError, LmiProblem, LmiSolution, MatExpr, ProblemSize, SolveOptions, SolverStatus, Var,
};
use super::output_feedback::elimination::projected;
use super::system::{GeneralizedPlant, SystemError};
use crate::linalg::{self, kernel_basis};

/// Options of [`hinf_state_feedback_lmi`].
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedbackOptions {
    /// Bound κ on ‖K‖₂, imposed as described in the module docs.
    pub gain_bound: Option<f64>,
    /// Prescale the plant (recommended).
    pub scaling: bool,
    /// Strictness margin ε (see the module docs: absolute on Q̂ and the scaled state block,
    /// relative on γ).
    pub margin: f64,
    /// Guaranteed decay rate α ≥ 0 of the closed loop (module docs, "Decay rate").
    pub decay_rate: f64,
    /// Relative tolerance of the check ‖T_zw‖∞ ≤ γ(1 + verify_tol) of a design at the optimum
    /// itself (`backoff` = 0); a backed-off design must verify with ‖T_zw‖∞ ≤ γ exactly.
    pub verify_tol: f64,
    /// Back-off δ ≥ 0 (`control/design.rs`, "Back-off"): the controller is built at
    /// γ = (1 + δ)γ*, not one at the optimum γ* itself. 0 returns the solver's point at the
    /// optimum (not unique where the optimal face is flat, and ill-conditioned).
    pub backoff: f64,
    /// Clarabel settings.
    pub solver: SolveOptions,
}

impl Default for StateFeedbackOptions {
    fn default() -> Self {
        StateFeedbackOptions {
            gain_bound: None,
            scaling: true,
            margin: 1e-6,
            decay_rate: 0.0,
            verify_tol: 1e-4,
            backoff: DEFAULT_BACKOFF,
            solver: SolveOptions::default(),
        }
    }
}

impl StateFeedbackOptions {
    /// Checks the options (margin, verification tolerance, decay rate, gain bound).
    pub(crate) fn check(&self) -> Result<(), DesignError> {
        check_common_options(self.margin, self.verify_tol, self.decay_rate)?;
        check_backoff(self.backoff)?;
        if let Some(kappa) = self.gain_bound
            && !(kappa.is_finite() && kappa > 0.0)
        {
            return Err(DesignError::InvalidOption(
                "gain_bound must be positive and finite",
            ));
        }
        Ok(())
    }
}

/// Diagonal scalings x = T x̂, u = S_u û, w = S_w ŵ, z = S_z ẑ (diagonals stored).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantScaling {
    /// Diagonal of T.
    pub state: DVector<f64>,
    /// Diagonal of S_u.
    pub control: DVector<f64>,
    /// Diagonal of S_w.
    pub disturbance: DVector<f64>,
    /// Diagonal of S_z.
    pub performance: DVector<f64>,
}

impl PlantScaling {
    /// [`PlantScaling::compute`] when `scale`, else [`PlantScaling::identity`].
    pub fn chosen(plant: &GeneralizedPlant, scale: bool) -> PlantScaling {
        if scale {
            PlantScaling::compute(plant)
        } else {
            PlantScaling::identity(plant)
        }
    }

    /// All scalings equal to one.
    pub fn identity(plant: &GeneralizedPlant) -> PlantScaling {
        PlantScaling {
            state: DVector::from_element(plant.nstates(), 1.0),
            control: DVector::from_element(plant.ncontrols(), 1.0),
            disturbance: DVector::from_element(plant.ndisturbances(), 1.0),
            performance: DVector::from_element(plant.nperformance(), 1.0),
        }
    }

    /// The default scaling (all factors rounded to powers of two): T balances A
    /// (Parlett–Reinsch); S_u makes each column of T⁻¹B₂ of max-norm one; S_w = s_w·I makes
    /// T⁻¹B₁S_w of max-norm one; S_z = s_z·I makes [C₁T, D₁₁S_w, D₁₂S_u] of max-norm one.
    ///
    /// Disturbances and performance outputs get one common factor each: a per-channel factor
    /// would weight γ differently per channel in the (2,2)/(3,3) blocks of M̂ and blow up
    /// nearly unweighted channels (a tiny ρ·u row would get a γ coefficient of order ρ⁻²).
    pub fn compute(plant: &GeneralizedPlant) -> PlantScaling {
        let (t, su) = Self::state_and_control(plant);
        Self::with_state_and_control(plant, t, su)
    }

    /// [`PlantScaling::compute`] with each *actuator state* fitted to its force: a state
    /// driven by one control only, through B₂ alone (its row of A zero off the diagonal, of
    /// B₁ zero), as the force f of a first-order actuator ḟ = ω(u − f). Parlett–Reinsch
    /// cannot scale such a state (its row has nothing to balance its column against), so it
    /// would keep T = 1 and its command S_u = T/ω. Here its T makes its column of T⁻¹AT (the
    /// force in the other states' scaled units) of max-norm one, and its command gets the
    /// same scale as the force, S_u = T (a command and the force it asks for are one
    /// physical quantity). Plants without such states get [`PlantScaling::compute`]'s
    /// scaling unchanged.
    pub(crate) fn compute_with_actuator_states(plant: &GeneralizedPlant) -> PlantScaling {
        let (mut t, mut su) = Self::state_and_control(plant);
        for (control, state) in actuator_states(plant) {
            let column = (0..plant.nstates())
                .filter(|&k| k != state)
                .fold(0.0f64, |m, k| m.max((plant.a()[(k, state)] / t[k]).abs()));
            if column > 0.0 && column.is_finite() {
                t[state] = pow2(1.0 / column);
                su[control] = t[state];
            }
        }
        Self::with_state_and_control(plant, t, su)
    }

    /// T balancing A (Parlett–Reinsch) and S_u making each column of T⁻¹B₂ of max-norm one,
    /// powers of two.
    fn state_and_control(plant: &GeneralizedPlant) -> (DVector<f64>, DVector<f64>) {
        let (_, t) = linalg::balance(plant.a());
        let t = t.map(pow2);
        let tinv = t.map(|v| 1.0 / v);
        let su = DVector::from_iterator(
            plant.ncontrols(),
            plant.b2().column_iter().map(|c| {
                let m = c
                    .iter()
                    .zip(tinv.iter())
                    .fold(0.0f64, |a, (x, s)| a.max((x * s).abs()));
                pow2(1.0 / m)
            }),
        );
        (t, su)
    }

    /// The scaling with the given T and S_u, and S_w, S_z of [`PlantScaling::compute`].
    fn with_state_and_control(
        plant: &GeneralizedPlant,
        t: DVector<f64>,
        su: DVector<f64>,
    ) -> PlantScaling {
        let tinv = t.map(|v| 1.0 / v);
        let b1max = plant
            .b1()
            .row_iter()
            .zip(tinv.iter())
            .fold(0.0f64, |a, (r, s)| a.max(r.amax() * s));
        let sw = pow2(1.0 / b1max);
        let mut zmax = 0.0f64;
        for i in 0..plant.nperformance() {
            for j in 0..plant.nstates() {
                zmax = zmax.max((plant.c1()[(i, j)] * t[j]).abs());
            }
            for j in 0..plant.ndisturbances() {
                zmax = zmax.max((plant.d11()[(i, j)] * sw).abs());
            }
            for j in 0..plant.ncontrols() {
                zmax = zmax.max((plant.d12()[(i, j)] * su[j]).abs());
            }
        }
        let sw = DVector::from_element(plant.ndisturbances(), sw);
        let sz = DVector::from_element(plant.nperformance(), pow2(zmax));
        PlantScaling {
            state: t,
            control: su,
            disturbance: sw,
            performance: sz,
        }
    }

    /// The scaled plant (Â, B̂₁, B̂₂, Ĉ₁, D̂₁₁, D̂₁₂).
    pub fn apply(&self, plant: &GeneralizedPlant) -> Result<GeneralizedPlant, SystemError> {
        for (name, v, len) in [
            ("state", &self.state, plant.nstates()),
            ("control", &self.control, plant.ncontrols()),
            ("disturbance", &self.disturbance, plant.ndisturbances()),
            ("performance", &self.performance, plant.nperformance()),
        ] {
            if v.len() != len {
                return Err(SystemError::DimensionMismatch {
                    name,
                    got: (v.len(), 1),
                    expected: (len, 1),
                });
            }
            if v.iter().any(|&s| !(s.is_finite() && s > 0.0)) {
                return Err(SystemError::InvalidScaling(name));
            }
        }
        let t = DMatrix::from_diagonal(&self.state);
        let ti = DMatrix::from_diagonal(&self.state.map(|v| 1.0 / v));
        let su = DMatrix::from_diagonal(&self.control);
        let sw = DMatrix::from_diagonal(&self.disturbance);
        let szi = DMatrix::from_diagonal(&self.performance.map(|v| 1.0 / v));
        GeneralizedPlant::new(
            &ti * plant.a() * &t,
            &ti * plant.b1() * &sw,
            &ti * plant.b2() * &su,
            &szi * plant.c1() * &t,
            &szi * plant.d11() * &sw,
            &szi * plant.d12() * &su,
        )
    }
}

/// v rounded to the nearest power of two (1 for a value that is not positive and finite):
/// the factors of every scaling, so that scaling is exact in floating point.
pub(crate) fn pow2(v: f64) -> f64 {
    if v > 0.0 && v.is_finite() {
        2f64.powi(v.log2().round() as i32)
    } else {
        1.0
    }
}

/// The (control, state) pairs of the plant's actuator states
/// ([`PlantScaling::compute_with_actuator_states`]): state i driven by control j alone, B₂'s
/// column j non-zero in row i only and row i non-zero in column j only, row i of A zero off
/// the diagonal and of B₁ zero.
fn actuator_states(plant: &GeneralizedPlant) -> Vec<(usize, usize)> {
    let (a, b1, b2) = (plant.a(), plant.b1(), plant.b2());
    (0..plant.ncontrols())
        .filter_map(|j| {
            let mut rows = (0..plant.nstates()).filter(|&i| b2[(i, j)] != 0.0);
            let i = rows.next()?;
            let alone = rows.next().is_none()
                && (0..plant.ncontrols()).all(|c| c == j || b2[(i, c)] == 0.0)
                && (0..plant.nstates()).all(|k| k == i || a[(i, k)] == 0.0)
                && b1.row(i).iter().all(|&v| v == 0.0);
            alone.then_some((j, i))
        })
        .collect()
}

/// How [`add_gain_bound`] weighs its second LMI, [q S_u⁻², Ŷ/κ; Ŷᵀ/κ, Q̂] ⪰ 0, against its
/// first, Q̂ ⪰ q T⁻².
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GainBoundWeighting {
    /// As it stands: the nominal designs' first try (module docs, "Optional gain bound"), and
    /// the paper's Theorem 1.
    Unweighted,
    /// By the congruence diag(a I, I), a a power of two near √(max T⁻² / max S_u⁻²): q then
    /// has coefficients of the same largest size in both LMIs (the robust design, its module
    /// docs, "Conditioning"; the nominal designs where the unweighted bound is not resolved).
    Balanced,
}

/// Adds ‖K‖₂ ≤ κ for K = YQ⁻¹ (module docs, "Optional gain bound") in the scaled variables
/// Q̂ = T⁻¹QT⁻¹, Ŷ = S_u⁻¹YT⁻¹: Q ⪰ qI ⇔ Q̂ ⪰ q T⁻², and [[κ²q I, Y], [Yᵀ, Q]] ⪰ 0 ⇔
/// [[κ²q S_u⁻², Ŷ], [Ŷᵀ, Q̂]] ⪰ 0 (congruence with diag(S_u⁻¹, T⁻¹)).
///
/// With `strict`, Q ⪰ qI is imposed as Q̂ − q T⁻² ≻ 0 (with the problem's margin): it then
/// also proves Q̂ ≻ 0 (q ≥ 0 by the second LMI), and the caller can leave that cone out.
/// `weighting` scales the second LMI by a congruence: the same constraint in exact
/// arithmetic, resolved differently by the solver. Returns the scalar variable, q in a
/// positive unit (its sign is q's).
pub(crate) fn add_gain_bound(
    lmi: &mut LmiProblem,
    qhat: &MatExpr,
    yhat: &MatExpr,
    scaling: &PlantScaling,
    kappa: f64,
    strict: bool,
    weighting: GainBoundWeighting,
) -> Result<Var, DesignError> {
    // In the congruent form [q S_u⁻², Ŷ/κ; Ŷᵀ/κ, Q̂] ⪰ 0 (congruence with diag(κ⁻¹, 1)) q has
    // coefficients of the plant's scaling in both LMIs and Ŷ the coefficient 1/κ, matched to
    // its size when the bound is active. (With κ²q in the first block the two LMIs give q
    // coefficients κ² apart: 10¹¹ for a loose bound, which the solver's equilibration cannot
    // absorb — Clarabel's `NumericalError` on a full car with κ = 4.8e5.) The variable is
    // r = q/ρ₀, ρ₀ making the larger coefficient 1.
    let max_su2 = scaling
        .control
        .iter()
        .map(|v| 1.0 / (v * v))
        .fold(0.0, f64::max);
    let max_t2 = scaling
        .state
        .iter()
        .map(|v| 1.0 / (v * v))
        .fold(0.0, f64::max);
    let largest = max_su2.max(max_t2);
    let rho0 = if largest > 0.0 && largest.is_finite() {
        1.0 / largest
    } else {
        1.0
    };
    let r = lmi.scalar();
    let tm2 = DMatrix::from_diagonal(&scaling.state.map(|v| rho0 / (v * v)));
    let lower = qhat.sub(&r.expr().scalar_times(&tm2)?)?;
    if strict {
        lmi.pd(&lower)?;
    } else {
        lmi.psd(&lower)?;
    }
    // Unweighted, q's coefficients in the second LMI are max S_u⁻²/max T⁻² times those in the
    // first: 6e-8 on the 8-DOF car (states scaled down to 2⁻⁷, commands up to 2⁶), where its
    // (1,1) block q S_u⁻² (about 1e-12) and ŶQ̂⁻¹Ŷᵀ/κ² were below Clarabel's residuals
    // (1e-10 on blocks of 1e-2): the solver's point met the LMI and its gain did not meet
    // the bound. Balanced, a² q S_u⁻² and a²ŶQ̂⁻¹Ŷᵀ/κ² are of Q̂'s size where the bound binds.
    let a = match weighting {
        GainBoundWeighting::Unweighted => 1.0,
        GainBoundWeighting::Balanced if max_su2 > 0.0 && max_t2 > 0.0 => {
            pow2((max_t2 / max_su2).sqrt())
        }
        GainBoundWeighting::Balanced => 1.0,
    };
    let su2 = DMatrix::from_diagonal(&scaling.control.map(|v| a * a * rho0 / (v * v)));
    let bound = MatExpr::sym_block(&[
        vec![
            Some(r.expr().scalar_times(&su2)?),
            Some(yhat.scale(a / kappa)),
        ],
        vec![None, Some(qhat.clone())],
    ])?;
    lmi.psd(&bound)?;
    Ok(r)
}

/// Whether a solver's point resolves the gain bound κ of [`add_gain_bound`], as its meaning
/// and not only its cones' residuals: q > 0 (q ≤ 0 met to the residuals forces Ŷ towards 0
/// instead of bounding it), and its Q̂, Ŷ certify ‖K‖₂ ≤ √(λ_max(YQ⁻¹Yᵀ)/λ_min(Q)) ≤ κ
/// (Q = TQ̂T, Y = S_uŶT; a common factor σ cancels). The LMIs impose κ(1 − 10⁻⁴)
/// ([`REQUIREMENT_MARGIN`]), which leaves the certificate that much room for the solver's
/// tolerances.
fn gain_bound_resolved(
    scaling: &PlantScaling,
    qhat: &DMatrix<f64>,
    yhat: &DMatrix<f64>,
    q: f64,
    kappa: f64,
) -> bool {
    let t = DMatrix::from_diagonal(&scaling.state);
    let su = DMatrix::from_diagonal(&scaling.control);
    let q_full = linalg::symmetrized(&t * qhat * &t);
    let y_full = &su * yhat * &t;
    let Some((q_min, _)) = linalg::sym_eig_range(&q_full) else {
        return false;
    };
    let Some(qinv_yt) = linalg::solve(&q_full, &y_full.transpose()) else {
        return false;
    };
    let Some((_, effort)) = linalg::sym_eig_range(&linalg::symmetrized(&y_full * qinv_yt)) else {
        return false;
    };
    // Negated, so that a NaN counts as unresolved.
    q > 0.0 && q_min > 0.0 && !((effort / q_min).sqrt() > kappa)
}

/// Which bounded-real LMI [`hinf_state_feedback_lmi`] solves (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SfForm {
    /// The three-block LMI, linear in γ: any D₁₁.
    General,
    /// D₁₁ = 0: the two-block LMI in γ², without the disturbance block.
    WithoutFeedthrough,
}

/// The unit of γ handed to the solver: the open-loop norm ‖T_zw‖∞ (u = 0) when the plant is
/// stable, else 1. Interior-point iterations depend on the size of the objective variable:
/// on the 8-DOF car (γ ≈ 124) the objective γ itself takes 60 iterations, γ/‖T_zw‖∞
/// about 18.
pub(crate) fn reference_gamma(plant: &GeneralizedPlant) -> f64 {
    match hinf_norm(&plant.open_loop()) {
        Ok(norm) if norm.value.is_finite() && norm.value > 0.0 => norm.value,
        _ => 1.0,
    }
}

/// Result of [`hinf_state_feedback_lmi`].
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedbackDesign {
    /// Gain K of u = Kx.
    pub k: DMatrix<f64>,
    /// The level γ the design guarantees: ‖T_zw‖∞ ≤ γ. The backed-off level (1 + δ)γ*
    /// (`control/design.rs`, "Back-off"), or the optimum itself with δ = 0.
    pub gamma: f64,
    /// The optimal level γ* the solver reached (≤ `gamma`): the best any state feedback of
    /// these LMIs achieves.
    pub gamma_reached: f64,
    /// ‖T_zw‖∞ of the closed loop (Bruinsma–Steinbuch), ≤ γ.
    pub closed_loop_norm: f64,
    /// Largest real part of the eigenvalues of A + B₂K (< 0).
    pub closed_loop_max_real: f64,
    /// ‖K‖₂.
    pub gain_norm: f64,
    /// Q = T Q̂ T in the original coordinates.
    pub q: DMatrix<f64>,
    /// Y = S_u Ŷ T in the original coordinates.
    pub y: DMatrix<f64>,
    /// The scaling used.
    pub scaling: PlantScaling,
    /// Clarabel's status (`Solved`, or `AlmostSolved` if the options accept it).
    pub status: SolverStatus,
    /// Clarabel iterations.
    pub iterations: u32,
    /// Clarabel solve time in seconds.
    pub solve_time: f64,
    /// Size of the conic problem.
    pub size: ProblemSize,
}

/// H∞ state-feedback synthesis by LMI: the optimal level γ* of the LMIs of the module docs,
/// then a strictly interior solution at the backed-off level γ = (1 + δ)γ*
/// (`control/design.rs`, "Back-off"), verified.
pub fn hinf_state_feedback_lmi(
    plant: &GeneralizedPlant,
    opts: &StateFeedbackOptions,
) -> Result<StateFeedbackDesign, DesignError> {
    opts.check()?;
    plant.check_attenuation_problem()?;
    let route = SfRoute::new(plant, opts)?;

    // Stage 1: the optimal level, in the eliminated form where it applies (module docs,
    // "The optimal level").
    if opts.backoff > 0.0
        && opts.gain_bound.is_none()
        && let Some(gamma_opt) =
            eliminated_optimum(plant, &route.scaling, opts, route.setup.gamma_ref)?
    {
        return backed_off_design(
            plant,
            &route.sp,
            route.scaling.clone(),
            (&route.setup, GainBoundWeighting::Unweighted),
            opts,
            gamma_opt,
        );
    }
    let unweighted = route.minimum(GainBoundWeighting::Unweighted)?;
    if gain_bound_resolved_at(&unweighted, &route.scaling, opts)? {
        return route.design(GainBoundWeighting::Unweighted, unweighted);
    }
    // The unweighted point does not resolve the gain bound: both designs, each to its
    // verified level, and the better one (module docs, "Optional gain bound").
    let weighted = route
        .minimum(GainBoundWeighting::Balanced)
        .and_then(|weighted| route.design(GainBoundWeighting::Balanced, weighted));
    let unweighted = route.design(GainBoundWeighting::Unweighted, unweighted);
    match (unweighted, weighted) {
        (Ok(unweighted), Ok(weighted)) => Ok(better_gain_bounded(unweighted, weighted)),
        (Ok(design), Err(_)) | (Err(_), Ok(design)) => Ok(design),
        (Err(e), Err(_)) => Err(e),
    }
}

/// The joint LMIs of [`hinf_state_feedback_lmi`] on one plant with one set of options: the
/// minimizing solve and the design from its optimum, for either weighting of the gain bound.
struct SfRoute<'a> {
    plant: &'a GeneralizedPlant,
    opts: &'a StateFeedbackOptions,
    scaling: PlantScaling,
    /// The plant in the scaled coordinates.
    sp: GeneralizedPlant,
    setup: SfSetup,
}

impl<'a> SfRoute<'a> {
    fn new(
        plant: &'a GeneralizedPlant,
        opts: &'a StateFeedbackOptions,
    ) -> Result<SfRoute<'a>, DesignError> {
        let scaling = PlantScaling::chosen(plant, opts.scaling);
        let sp = scaling.apply(plant)?;
        let setup = SfSetup::new(plant, &sp, &scaling);
        Ok(SfRoute {
            plant,
            opts,
            scaling,
            sp,
            setup,
        })
    }

    /// The minimizing solve of the joint LMIs, the gain bound weighted as given.
    fn minimum(&self, weighting: GainBoundWeighting) -> Result<(LmiSolution, SfLmi), DesignError> {
        let mut stage1 = self
            .setup
            .build(&self.sp, &self.scaling, self.opts, weighting)?;
        stage1.problem.minimize(&stage1.gamma.expr())?;
        let sol = stage1.problem.solve(&self.opts.solver)?;
        Ok((sol, stage1))
    }

    /// The design from the minimizing solve `minimum`: backed off from its optimum with the
    /// same weighting ([`backed_off_design`]), or its own point without a back-off; verified.
    fn design(
        &self,
        weighting: GainBoundWeighting,
        (sol, stage1): (LmiSolution, SfLmi),
    ) -> Result<StateFeedbackDesign, DesignError> {
        let (plant, opts, setup) = (self.plant, self.opts, &self.setup);
        let gamma_opt = setup.gamma_of(sol.scalar(&stage1.gamma)?);
        if opts.backoff == 0.0 {
            let (q1, y1) = (sol.value(&stage1.q)?, sol.value(&stage1.y)?);
            return verified_design(
                plant,
                self.scaling.clone(),
                &sol,
                (&q1, &y1),
                setup.sigma,
                gamma_opt,
                opts.verify_tol,
            )
            .and_then(|d| check_requirements(d, opts));
        }
        backed_off_design(
            plant,
            &self.sp,
            self.scaling.clone(),
            (setup, weighting),
            opts,
            gamma_opt,
        )
    }
}

/// Relative difference of two verified levels γ below which [`better_gain_bounded`] counts
/// them as equal. Each design's level is γ*(1 + δ 2^k) of its own optimum
/// ([`first_verified_level`]: δ = 1 %, k = 0, 1, 2), so two levels differ by a back-off step
/// (1 % and more) or, at the same k, by the difference of the two γ*: the solver's accuracy
/// on equivalent LMIs (relative gap tolerance 10⁻⁸ at `Solved`) or a real difference of
/// the two weightings' points (10⁻⁶ … 0.6 % on the corpus). 10⁻⁶ is two decades above the
/// first, so that rounding does not decide; a processor's kernels can still move a real
/// difference across it, and then swap two designs whose γ agree to 10⁻⁶.
const GAMMA_TIE: f64 = 1e-6;

/// Of the unweighted and the weighted design of one gain bound, both verified: the one with
/// the lower γ; within [`GAMMA_TIE`] the unweighted, so that the choice is deterministic.
fn better_gain_bounded(
    unweighted: StateFeedbackDesign,
    weighted: StateFeedbackDesign,
) -> StateFeedbackDesign {
    if weighted.gamma < unweighted.gamma * (1.0 - GAMMA_TIE) {
        weighted
    } else {
        unweighted
    }
}

/// Whether the minimizing point of the joint LMIs resolves their gain bound
/// ([`gain_bound_resolved`]); true without a bound.
fn gain_bound_resolved_at(
    (sol, stage1): &(LmiSolution, SfLmi),
    scaling: &PlantScaling,
    opts: &StateFeedbackOptions,
) -> Result<bool, DesignError> {
    let (Some(kappa), Some(gain_scalar)) = (opts.gain_bound, stage1.gain_scalar) else {
        return Ok(true);
    };
    let (qhat, yhat) = (sol.value(&stage1.q)?, sol.value(&stage1.y)?);
    Ok(gain_bound_resolved(
        scaling,
        &qhat,
        &yhat,
        sol.scalar(&gain_scalar)?,
        kappa,
    ))
}

/// Stage 2 of [`hinf_state_feedback_lmi`]: a point strictly inside the joint LMIs (the gain
/// bound weighted as given) at a fixed level above the optimum γ* ([`super::design`] docs,
/// "Back-off"), the first level that verifies.
fn backed_off_design(
    plant: &GeneralizedPlant,
    sp: &GeneralizedPlant,
    scaling: PlantScaling,
    (setup, weighting): (&SfSetup, GainBoundWeighting),
    opts: &StateFeedbackOptions,
    gamma_opt: f64,
) -> Result<StateFeedbackDesign, DesignError> {
    let design = first_verified_level(gamma_opt, opts.backoff, |level| {
        let mut stage2 = setup.build(sp, &scaling, opts, weighting)?;
        let fixed = setup.variable_at(level);
        stage2.problem.zero(
            &stage2
                .gamma
                .expr()
                .add_constant(&DMatrix::from_element(1, 1, -fixed))?,
        )?;
        let sol = stage2.problem.solve(&opts.solver)?;
        let (q2, y2) = (sol.value(&stage2.q)?, sol.value(&stage2.y)?);
        match verified_design(
            plant,
            scaling.clone(),
            &sol,
            (&q2, &y2),
            setup.sigma,
            level,
            0.0,
        ) {
            Ok(design) => Ok(Ok(design)),
            Err(e @ DesignError::VerificationFailed { .. }) => Ok(Err(e)),
            Err(e) => Err(e),
        }
    })?;
    check_requirements(
        StateFeedbackDesign {
            gamma_reached: gamma_opt,
            ..design
        },
        opts,
    )
}

/// The optimal level γ* by the LMI with Y eliminated ([`eliminated_lmi`]), or `None` where
/// that form does not apply: on the plant as it is, and where Clarabel fails on it, on the
/// plant with its states and controls prescaled. The order is that of the failures: on corpus
/// plants the prescaled LMI's minimum lands up to 1.7 % above γ* reporting `Solved` (the 8-DOF
/// car 0.04 %, `full_car(seed = 5)` 1.7 %; the common factors of the disturbances and outputs
/// cost more still), while the unscaled one is accurate or ends in a solver error
/// (`InsufficientProgress`, `NumericalError` on two chains), which the prescaled one then
/// solves.
fn eliminated_optimum(
    plant: &GeneralizedPlant,
    scaling: &PlantScaling,
    opts: &StateFeedbackOptions,
    gamma_ref: f64,
) -> Result<Option<f64>, DesignError> {
    let unscaled = PlantScaling::identity(plant);
    match eliminated_optimum_of(plant, &unscaled, opts, gamma_ref) {
        Err(DesignError::Lmi(LmiError::SolverFailed { .. })) if opts.scaling => {
            // The disturbances and performance outputs unscaled: their common factors only
            // move γ's weight between the two γ blocks, and apart (S_w² against S_z⁻²) they
            // cost accuracy.
            let states_and_controls = PlantScaling {
                disturbance: unscaled.disturbance,
                performance: unscaled.performance,
                ..scaling.clone()
            };
            eliminated_optimum_of(plant, &states_and_controls, opts, gamma_ref)
        }
        other => other,
    }
}

/// [`eliminated_optimum`] with one scaling. The level's unit u (the solver's variable is γ/u)
/// is first the open-loop norm γ_ref; Clarabel's minimum is accurate when u is at most of the
/// order of γ*, and lands above it when u is far larger (on corpus chains 3 % above for
/// u = 60γ*, within 1e-5 for u between γ*/100 and γ*). A level far below the unit is
/// therefore solved again with the unit γ/8 (at most twice).
fn eliminated_optimum_of(
    plant: &GeneralizedPlant,
    scaling: &PlantScaling,
    opts: &StateFeedbackOptions,
    gamma_ref: f64,
) -> Result<Option<f64>, DesignError> {
    let sp = &scaling.apply(plant)?;
    let mut unit = gamma_ref;
    let mut gamma = f64::NAN;
    for _ in 0..3 {
        let Some(mut eliminated) = eliminated_lmi(sp, scaling, opts, unit)? else {
            return Ok(None);
        };
        eliminated.problem.minimize(&eliminated.gamma.expr())?;
        let sol = eliminated.problem.solve(&opts.solver)?;
        gamma = unit * sol.scalar(&eliminated.gamma)?;
        if !(gamma > 0.0) || unit <= 2.0 * gamma {
            break;
        }
        unit = gamma / 8.0;
    }
    Ok(Some(gamma))
}

/// The LMI of the optimal level with Y eliminated (module docs, "The optimal level"), in the
/// scaled variables Q̂ and g = γ/unit; `None` where [B̂₂; D̂₁₂] has no full column rank (the
/// joint LMI is solved then).
fn eliminated_lmi(
    sp: &GeneralizedPlant,
    scaling: &PlantScaling,
    opts: &StateFeedbackOptions,
    unit: f64,
) -> Result<Option<EliminatedLmi>, DesignError> {
    let (n, nw, nz) = (sp.nstates(), sp.ndisturbances(), sp.nperformance());
    let (b1, c1, d11) = (sp.b1(), sp.c1(), sp.d11());
    let Some(basis) = kernel_basis(&stack![sp.b2().transpose(), sp.d12().transpose()]) else {
        return Ok(None);
    };
    // Non-strict: the minimum of the closed LMIs is the infimum of the strict ones, which
    // the optimum often approaches only with Q singular (a margin on Q would cut it off).
    let eps = 0.0;
    let mut lmi = LmiProblem::new();
    lmi.set_strict_margin(eps)?;
    let q = lmi.symmetric(n);
    let gamma = lmi.scalar();
    let (qe, ge) = (q.expr(), gamma.expr());
    // The γ blocks −γ S_w², −γ S_z⁻² of the joint LMI, with γ = unit·g.
    let gamma_w = scaling.disturbance.map(|v| -unit * v * v);
    let gamma_z = scaling.performance.map(|v| -unit / (v * v));
    let gamma_block = |weights: &DVector<f64>| ge.scalar_times(&DMatrix::from_diagonal(weights));
    let a = sp.a() + DMatrix::<f64>::identity(n, n) * tightened_decay_rate(opts.decay_rate);
    // The (x, z) part of the joint LMI without its Y terms, projected onto ker [B̂₂ᵀ D̂₁₂ᵀ] and
    // bordered by the disturbances; those with zero columns of B̂₁ and D̂₁₁ (sensor noise)
    // only add −γ to its diagonal and are left out.
    let xz = MatExpr::sym_block(&[
        vec![
            Some(qe.left_mul(&a)?.plus_transpose()?),
            Some(qe.right_mul(&c1.transpose())?),
        ],
        vec![None, Some(gamma_block(&gamma_z)?)],
    ])?;
    let ws: Vec<usize> = (0..nw)
        .filter(|&j| {
            b1.column(j)
                .iter()
                .chain(d11.column(j).iter())
                .any(|v| *v != 0.0)
        })
        .collect();
    let coupling = stack![b1.select_columns(&ws); d11.select_columns(&ws)];
    lmi.nsd(&projected(
        &xz,
        &basis,
        &coupling,
        &gamma_block(&gamma_w.select_rows(&ws))?,
        eps,
    )?)?;
    // The projection onto the disturbance and performance channels: γ above σ_max(D₁₁).
    if d11.iter().any(|v| *v != 0.0) {
        lmi.nsd(&MatExpr::sym_block(&[
            vec![
                Some(gamma_block(&gamma_w)?),
                Some(MatExpr::constant(d11.transpose())),
            ],
            vec![None, Some(gamma_block(&gamma_z)?)],
        ])?)?;
    }
    lmi.pd(&qe)?;
    debug_assert_eq!(xz.nrows(), n + nz);
    Ok(Some(EliminatedLmi {
        problem: lmi,
        gamma,
    }))
}

/// The LMI of [`eliminated_lmi`] and its level variable g = γ/unit.
struct EliminatedLmi {
    problem: LmiProblem,
    gamma: Var,
}

/// The final controller against what the user asked for: the gain bound and the decay rate
/// (imposed with a small margin in the LMIs, checked here without one).
pub(crate) fn check_requirements(
    design: StateFeedbackDesign,
    opts: &StateFeedbackOptions,
) -> Result<StateFeedbackDesign, DesignError> {
    if let Some(kappa) = opts.gain_bound
        && design.gain_norm > kappa
    {
        return Err(DesignError::RequirementNotMet {
            requirement: Requirement::GainBound,
            message: format!(
                "‖K‖₂ = {:.6e} exceeds gain_bound = {kappa:.6e}",
                design.gain_norm
            ),
        });
    }
    check_decay_rate(design.closed_loop_max_real, opts.decay_rate)?;
    Ok(design)
}

/// What the two solves of [`hinf_state_feedback_lmi`] share: the form, the objective unit
/// and the factor σ of the scaled variables.
struct SfSetup {
    form: SfForm,
    gamma_ref: f64,
    sigma: f64,
}

/// The LMIs of a state-feedback solve and their variables.
struct SfLmi {
    problem: LmiProblem,
    q: Var,
    y: Var,
    /// γ/γ_ref, or γ²/γ_ref² in the form without D₁₁.
    gamma: Var,
    /// The gain bound's scalar ([`add_gain_bound`]), if there is a bound.
    gain_scalar: Option<Var>,
}

impl SfSetup {
    fn new(plant: &GeneralizedPlant, sp: &GeneralizedPlant, scaling: &PlantScaling) -> SfSetup {
        let form = if sp.d11().iter().all(|v| *v == 0.0) {
            SfForm::WithoutFeedthrough
        } else {
            SfForm::General
        };
        // The unit of the objective: γ_ref (or γ_ref²), so that the solver sees a variable of
        // order one (module docs, "Objective unit").
        let gamma_ref = reference_gamma(plant);
        // The factor σ of Q = σ T Q̂ T, Y = σ S_u Ŷ T: s_w⁻² in the form without D₁₁ (module
        // docs, "Scaling"), so that its constant B̂₁ S_w⁻² B̂₁ᵀ/σ is of order one.
        let sigma = match form {
            SfForm::General => 1.0,
            SfForm::WithoutFeedthrough => sigma_without_feedthrough(scaling),
        };
        SfSetup {
            form,
            gamma_ref,
            sigma,
        }
    }

    /// γ from the value of the solver's variable.
    fn gamma_of(&self, v: f64) -> f64 {
        match self.form {
            SfForm::General => self.gamma_ref * v,
            SfForm::WithoutFeedthrough => self.gamma_ref * v.max(0.0).sqrt(),
        }
    }

    /// The solver's variable at level γ.
    fn variable_at(&self, gamma: f64) -> f64 {
        let v = gamma / self.gamma_ref;
        match self.form {
            SfForm::General => v,
            SfForm::WithoutFeedthrough => v * v,
        }
    }

    /// The LMIs of the module docs, without an objective, the gain bound weighted as given.
    fn build(
        &self,
        sp: &GeneralizedPlant,
        scaling: &PlantScaling,
        opts: &StateFeedbackOptions,
        weighting: GainBoundWeighting,
    ) -> Result<SfLmi, DesignError> {
        let (n, nw, nu, nz) = (
            sp.nstates(),
            sp.ndisturbances(),
            sp.ncontrols(),
            sp.nperformance(),
        );
        let mut lmi = LmiProblem::new();
        lmi.set_strict_margin(opts.margin)?;
        let q = lmi.symmetric(n);
        let y = lmi.full(nu, n);
        let g = lmi.scalar();
        let qe = q.expr();
        let ye = y.expr();
        // He(ÂQ̂ + B̂₂Ŷ) + 2αQ̂: A → A + αI for the decay rate α (tightened a little, so
        // that the controller meets α itself).
        let alpha = tightened_decay_rate(opts.decay_rate);
        let eps = opts.margin;
        let m11 = state_block(sp, &qe, &ye, alpha, eps)?;
        let m13 = cross_block(sp, &qe, &ye)?;
        let (gamma_ref, sigma) = (self.gamma_ref, self.sigma);
        let m = match self.form {
            SfForm::General => {
                // Margins: a relative margin (1 + ε) on the γ blocks, so that the margin
                // perturbs γ by the factor 1 + ε whatever the units of w and z.
                let sw2 = DMatrix::from_diagonal(
                    &scaling
                        .disturbance
                        .map(|v| -(1.0 + eps) * gamma_ref * v * v),
                );
                let szm2 = DMatrix::from_diagonal(
                    &scaling
                        .performance
                        .map(|v| -(1.0 + eps) * gamma_ref / (v * v)),
                );
                MatExpr::sym_block(&[
                    vec![
                        Some(m11),
                        Some(MatExpr::constant(sp.b1().clone())),
                        Some(m13),
                    ],
                    vec![
                        None,
                        Some(g.expr().scalar_times(&sw2)?),
                        Some(MatExpr::constant(sp.d11().transpose())),
                    ],
                    vec![None, None, Some(g.expr().scalar_times(&szm2)?)],
                ])?
            }
            SfForm::WithoutFeedthrough => {
                // [He(ÂQ̂ + B̂₂Ŷ) + B̂₁ S_w⁻² B̂₁ᵀ/σ, Q̂Ĉ₁ᵀ + ŶᵀD̂₁₂ᵀ; ∗, −γ² S_z⁻²/σ] (module
                // docs, "Without D₁₁").
                let b1w = disturbance_term(sp, scaling, sigma);
                let szm2 = level_block_without_feedthrough(scaling, eps, gamma_ref, sigma);
                MatExpr::sym_block(&[
                    vec![Some(m11.add_constant(&b1w)?), Some(m13)],
                    vec![None, Some(g.expr().scalar_times(&szm2)?)],
                ])?
            }
        };
        debug_assert_eq!(
            m.shape().0,
            n + nz + if self.form == SfForm::General { nw } else { 0 }
        );
        lmi.nsd(&m)?;
        let gain_scalar = match opts.gain_bound {
            // Q̂ − q T⁻² ≻ 0 there proves Q̂ ≻ 0: one PSD cone fewer.
            Some(kappa) => Some(add_gain_bound(
                &mut lmi,
                &qe,
                &ye,
                scaling,
                kappa * (1.0 - REQUIREMENT_MARGIN),
                true,
                weighting,
            )?),
            None => {
                lmi.pd(&qe)?;
                None
            }
        };
        Ok(SfLmi {
            problem: lmi,
            q,
            y,
            gamma: g,
            gain_scalar,
        })
    }
}

/// The factor σ = s_w⁻² (s_w the largest disturbance scale) of Q = σ T Q̂ T, Y = σ S_u Ŷ T in
/// the form without D₁₁ (module docs, "Scaling").
pub(crate) fn sigma_without_feedthrough(scaling: &PlantScaling) -> f64 {
    let sw_max = scaling.disturbance.iter().copied().fold(0.0, f64::max);
    1.0 / (sw_max * sw_max)
}

/// He(ÂQ̂ + B̂₂Ŷ) + 2αQ̂ + εI, the state block of the scaled LMIs (α the decay rate, already
/// tightened; ε the strictness margin).
pub(crate) fn state_block(
    sp: &GeneralizedPlant,
    qe: &MatExpr,
    ye: &MatExpr,
    alpha: f64,
    eps: f64,
) -> Result<MatExpr, LmiError> {
    let n = sp.nstates();
    qe.left_mul(sp.a())?
        .add(&ye.left_mul(sp.b2())?)?
        .plus_transpose()?
        .add(&qe.scale(2.0 * alpha))?
        .add_constant(&(DMatrix::identity(n, n) * eps))
}

/// Q̂Ĉ₁ᵀ + ŶᵀD̂₁₂ᵀ, the block between states and performance outputs.
pub(crate) fn cross_block(
    sp: &GeneralizedPlant,
    qe: &MatExpr,
    ye: &MatExpr,
) -> Result<MatExpr, LmiError> {
    qe.right_mul(&sp.c1().transpose())?
        .add(&ye.transpose().right_mul(&sp.d12().transpose())?)
}

/// B̂₁ S_w⁻² B̂₁ᵀ/σ, the disturbance's constant in the state block of the form without D₁₁.
pub(crate) fn disturbance_term(
    sp: &GeneralizedPlant,
    scaling: &PlantScaling,
    sigma: f64,
) -> DMatrix<f64> {
    sp.b1()
        * DMatrix::from_diagonal(&scaling.disturbance.map(|v| 1.0 / (v * v * sigma)))
        * sp.b1().transpose()
}

/// −(1 + ε) γ_ref² S_z⁻²/σ: the level's block of the form without D₁₁, per unit of the
/// solver's variable γ²/γ_ref² (the relative margin ε on it, module docs, "Scaling").
pub(crate) fn level_block_without_feedthrough(
    scaling: &PlantScaling,
    eps: f64,
    gamma_ref: f64,
    sigma: f64,
) -> DMatrix<f64> {
    DMatrix::from_diagonal(
        &scaling
            .performance
            .map(|v| -(1.0 + eps) * gamma_ref * gamma_ref / (v * v * sigma)),
    )
}

/// K = S_u (Ŷ Q̂⁻¹) T⁻¹ from a scaled LMI solution (σ cancels).
pub(crate) fn gain_of_solution(
    scaling: &PlantScaling,
    qhat: &DMatrix<f64>,
    yhat: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DesignError> {
    // K̂ = Ŷ Q̂⁻¹ (solve Q̂ K̂ᵀ = Ŷᵀ, Q̂ symmetric).
    let khat_t = linalg::solve(qhat, &yhat.transpose()).ok_or(DesignError::SingularQ)?;
    let ti = DMatrix::from_diagonal(&scaling.state.map(|v| 1.0 / v));
    let su = DMatrix::from_diagonal(&scaling.control);
    Ok(su * khat_t.transpose() * ti)
}

/// The gain K = S_u (Ŷ Q̂⁻¹) T⁻¹ of a scaled LMI solution (Q = σ T Q̂ T, Y = σ S_u Ŷ T; σ
/// cancels in K), checked independently of the solver (module docs, "Verification"): the
/// design, or why it does not verify.
pub(crate) fn verified_design(
    plant: &GeneralizedPlant,
    scaling: PlantScaling,
    sol: &LmiSolution,
    (qhat, yhat): (&DMatrix<f64>, &DMatrix<f64>),
    sigma: f64,
    gamma: f64,
    verify_tol: f64,
) -> Result<StateFeedbackDesign, DesignError> {
    let k = gain_of_solution(&scaling, qhat, yhat)?;
    let t = DMatrix::from_diagonal(&scaling.state);
    let su = DMatrix::from_diagonal(&scaling.control);

    let cl = plant.closed_loop(&k)?;
    let max_real = certified_max_real(cl.a())?;
    let norm = hinf_norm(&cl)?.value;
    if norm > gamma * (1.0 + verify_tol) {
        return Err(DesignError::VerificationFailed {
            gamma,
            closed_loop: norm,
        });
    }
    let gain_norm = linalg::sigma_max(&k).ok_or(HinfError::Numerical("SVD of K"))?;
    Ok(StateFeedbackDesign {
        k,
        gamma,
        gamma_reached: gamma,
        closed_loop_norm: norm,
        closed_loop_max_real: max_real,
        gain_norm,
        q: &t * qhat * &t * sigma,
        y: &su * yhat * &t * sigma,
        scaling,
        status: sol.status,
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        size: sol.size,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::lmi::LmiError;
    use crate::control::riccati::{GammaIterationOptions, hinf_state_feedback_optimal};
    use crate::control::test_support::lcg;

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    /// The quarter car of the tests (300 kg sprung mass), z = [z̈_s; ρu].
    fn quarter_car(rho: f64) -> GeneralizedPlant {
        crate::control::test_support::quarter_car(300.0, rho)
    }

    fn random_plant(seed: u64, d11: bool) -> GeneralizedPlant {
        let mut r = lcg(seed);
        let (n, nw, nu, nz) = (5, 2, 2, 4);
        let a = DMatrix::from_fn(n, n, |_, _| r());
        let b1 = DMatrix::from_fn(n, nw, |_, _| r());
        let b2 = DMatrix::from_fn(n, nu, |_, _| r());
        let c1 = DMatrix::from_fn(nz, n, |_, _| r());
        // Full column rank D12 with D12ᵀC1 ≠ 0.
        let mut d12 = DMatrix::from_fn(nz, nu, |_, _| 0.3 * r());
        d12[(2, 0)] += 1.0;
        d12[(3, 1)] += 1.0;
        let d11 = if d11 {
            DMatrix::from_fn(nz, nw, |_, _| 0.2 * r())
        } else {
            DMatrix::zeros(nz, nw)
        };
        GeneralizedPlant::new(a, b1, b2, c1, d11, d12).unwrap()
    }

    fn check_design(d: &StateFeedbackDesign) {
        assert!(d.closed_loop_max_real < 0.0);
        assert!(d.closed_loop_norm <= d.gamma * (1.0 + 1e-4), "{d:?}");
        // K = Y Q⁻¹ in the original coordinates too.
        let k2 = &d.y * linalg::inverse(&d.q).unwrap();
        assert!((&k2 - &d.k).amax() <= 1e-6 * d.k.amax().max(1.0));
    }

    #[test]
    fn quarter_car_lmi_matches_riccati() {
        let plant = quarter_car(1e-3);
        let lmi = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
        check_design(&lmi);
        let ric = hinf_state_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
        let rel = (lmi.gamma - ric.gamma).abs() / ric.gamma;
        assert!(
            rel < 1e-2,
            "LMI γ = {} vs Riccati γ = {}",
            lmi.gamma,
            ric.gamma
        );
        // The LMI optimum cannot beat the true optimum (up to solver accuracy).
        assert!(lmi.closed_loop_norm >= ric.gamma_lower * (1.0 - 1e-6));
    }

    #[test]
    fn random_plant_lmi_matches_riccati() {
        for seed in [3u64, 8] {
            let plant = random_plant(seed, false);
            let lmi = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
            check_design(&lmi);
            let ric =
                hinf_state_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
            let rel = (lmi.gamma - ric.gamma).abs() / ric.gamma;
            assert!(
                rel < 1e-2,
                "seed {seed}: LMI γ = {} vs Riccati γ = {}",
                lmi.gamma,
                ric.gamma
            );
        }
    }

    /// The two-block LMI in γ² (D₁₁ = 0) and the three-block LMI in γ have the same optimum:
    /// the same plant with a D₁₁ of 10⁻¹² in one entry goes through the general form. Also with
    /// a gain bound and a decay rate, and with a disturbance channel that only a sensor would
    /// see (zero column of B₁), which the two-block form drops. (Not every plant: on
    /// `random_plant(8, _)` the three-block form stalls at a relative gap of 3e-7, Clarabel's
    /// `AlmostSolved`, where the two-block form solves it.)
    #[test]
    fn both_forms_of_the_lmi_give_the_same_gamma() {
        for seed in [5, 11] {
            both_forms_agree(seed);
        }
    }

    fn both_forms_agree(seed: u64) {
        let base = random_plant(seed, false);
        let (n, nz) = (base.nstates(), base.nperformance());
        let mut b1 = DMatrix::zeros(n, base.ndisturbances() + 1);
        b1.columns_mut(0, base.ndisturbances()).copy_from(base.b1());
        let without = GeneralizedPlant::new(
            base.a().clone(),
            b1.clone(),
            base.b2().clone(),
            base.c1().clone(),
            DMatrix::zeros(nz, b1.ncols()),
            base.d12().clone(),
        )
        .unwrap();
        let mut d11 = DMatrix::zeros(nz, b1.ncols());
        d11[(0, 0)] = 1e-12;
        let general = GeneralizedPlant::new(
            base.a().clone(),
            b1,
            base.b2().clone(),
            base.c1().clone(),
            d11,
            base.d12().clone(),
        )
        .unwrap();
        let free = hinf_state_feedback_lmi(&without, &StateFeedbackOptions::default()).unwrap();
        // The three-block form is the delicate one here: on some CPUs' rounding it ends at
        // Clarabel's `AlmostSolved`, accepted (the design is verified independently either
        // way), which holds γ to about 1e-5.
        let mut accepting = StateFeedbackOptions::default();
        accepting.solver.accept_almost_solved = true;
        for opts in [
            accepting.clone(),
            StateFeedbackOptions {
                gain_bound: Some(0.5 * free.gain_norm),
                decay_rate: 0.1,
                ..accepting.clone()
            },
        ] {
            let a = hinf_state_feedback_lmi(&without, &opts).unwrap();
            let b = hinf_state_feedback_lmi(&general, &opts).unwrap();
            check_design(&a);
            check_design(&b);
            assert!(a.size.rows < b.size.rows, "{:?} vs {:?}", a.size, b.size);
            assert!(
                (a.gamma - b.gamma).abs() < 1e-3 * a.gamma,
                "{} vs {}",
                a.gamma,
                b.gamma
            );
        }
    }

    #[test]
    fn scaling_is_exact() {
        // Same optimum with and without prescaling on a mildly scaled plant.
        let plant = random_plant(5, true);
        let a = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
        let opts = StateFeedbackOptions {
            scaling: false,
            ..StateFeedbackOptions::default()
        };
        let b = hinf_state_feedback_lmi(&plant, &opts).unwrap();
        check_design(&a);
        check_design(&b);
        assert!(
            (a.gamma - b.gamma).abs() < 1e-4 * a.gamma,
            "{} vs {}",
            a.gamma,
            b.gamma
        );
        // With D11 ≠ 0, γ ≥ σ_max(D11).
        assert!(a.gamma >= linalg::sigma_max(plant.d11()).unwrap());
    }

    #[test]
    fn gain_bound_is_respected() {
        let plant = quarter_car(1e-3);
        let free = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
        let kappa = 0.2 * free.gain_norm;
        let opts = StateFeedbackOptions {
            gain_bound: Some(kappa),
            ..StateFeedbackOptions::default()
        };
        let bounded = hinf_state_feedback_lmi(&plant, &opts).unwrap();
        assert!(
            bounded.gain_norm <= kappa * (1.0 + 1e-6),
            "{} > {kappa}",
            bounded.gain_norm
        );
        assert!(bounded.gamma >= free.gamma * (1.0 - 1e-6));
        check_design(&bounded);
    }

    /// A binding gain bound gives one design whatever the unit of the force: the quarter car
    /// with its force in N and in mN (B₂ and D₁₂ divided by 1000, the bound times 1000) is
    /// the same problem, and both designs meet their bound with γ* the same to the solver's
    /// accuracy. With the bound unweighted only, the mN problem's points met its cones to the
    /// solver's residuals and not the bound: the gain had ‖K‖₂ = 3.3e7 against κ = 7.2e6.
    /// Where the unweighted minimizing point does not resolve the gain bound yet its design
    /// verifies at a lower γ than the weighted one, that design is the result: two corpus
    /// plants (`tests/fixtures/gain_bound/`) where the unweighted point is unresolved on
    /// each of OpenBLAS's Zen, Haswell, Sandybridge and Prescott kernels and the weighted
    /// design is 0.08 % and 0.20 % higher.
    #[test]
    fn an_unresolved_gain_bound_takes_the_better_verified_design() {
        for (name, text) in [
            (
                "half_car",
                include_str!("../../tests/fixtures/gain_bound/half_car.toml"),
            ),
            (
                "half_car_seat",
                include_str!("../../tests/fixtures/gain_bound/half_car_seat.toml"),
            ),
        ] {
            let spec = crate::spec::from_str(std::path::Path::new(name), text).unwrap();
            let d = crate::mechanics::Derivation::from_spec(&spec).unwrap();
            let named = crate::synthesis::generalized_plant(
                &d,
                crate::synthesis::Formulation::Realizable,
                &d.synthesis,
            )
            .unwrap();
            let plant = named.plant.plant();
            // The options the realizable synthesis gives the LMI route.
            let opts = StateFeedbackOptions {
                gain_bound: d.synthesis.gain_bound,
                decay_rate: d.synthesis.decay_rate,
                solver: SolveOptions {
                    accept_almost_solved: true,
                    ..SolveOptions::default()
                },
                ..StateFeedbackOptions::default()
            };
            let kappa = opts.gain_bound.unwrap();
            let route = SfRoute::new(plant, &opts).unwrap();
            let minimum = route.minimum(GainBoundWeighting::Unweighted).unwrap();
            assert!(
                !gain_bound_resolved_at(&minimum, &route.scaling, &opts).unwrap(),
                "{name}: the unweighted point resolves the bound: not the case of the rule"
            );
            let unweighted = route
                .design(GainBoundWeighting::Unweighted, minimum)
                .unwrap();
            let weighted = route
                .minimum(GainBoundWeighting::Balanced)
                .and_then(|m| route.design(GainBoundWeighting::Balanced, m))
                .unwrap();
            // Not a tie: the unweighted design is lower by far more than GAMMA_TIE (7e-4 and
            // 2e-3 of γ on each of those kernels).
            assert!(
                unweighted.gamma < weighted.gamma * (1.0 - 100.0 * GAMMA_TIE),
                "{name}: unweighted γ {} against weighted {}",
                unweighted.gamma,
                weighted.gamma
            );
            let design = hinf_state_feedback_lmi(plant, &opts).unwrap();
            check_design(&design);
            assert!(design.gain_norm <= kappa, "{name}: {design:?}");
            assert_eq!(design.gamma, unweighted.gamma, "{name}");
            assert_eq!(design.k, unweighted.k, "{name}");
        }
    }

    #[test]
    fn a_binding_gain_bound_holds_whatever_the_unit_of_the_force() {
        let in_unit =
            |unit: f64| crate::control::test_support::with_force_in(&quarter_car(1e-3), unit);
        let free =
            hinf_state_feedback_lmi(&in_unit(1.0), &StateFeedbackOptions::default()).unwrap();
        let kappa = 0.5 * free.gain_norm;
        let designs: Vec<_> = [1.0, 1e3]
            .into_iter()
            .map(|unit| {
                let opts = StateFeedbackOptions {
                    gain_bound: Some(unit * kappa),
                    ..StateFeedbackOptions::default()
                };
                let d = hinf_state_feedback_lmi(&in_unit(unit), &opts).unwrap();
                check_design(&d);
                assert!(d.gain_norm <= unit * kappa, "force in {unit} N: {d:?}");
                d
            })
            .collect();
        let (n, mn) = (designs[0].gamma_reached, designs[1].gamma_reached);
        assert!((n - mn).abs() <= 1e-4 * n, "γ* {n} (N) against {mn} (mN)");
    }

    /// The optimal level by the LMI with Y eliminated (the default) and by the joint LMI (at
    /// the optimum itself, `backoff` = 0) agree, with D₁₁ ≠ 0 and a decay rate too.
    #[test]
    fn eliminated_and_joint_lmis_give_the_same_optimum() {
        for (seed, decay_rate) in [(3u64, 0.0), (5, 0.2)] {
            let plant = random_plant(seed, true);
            let opts = StateFeedbackOptions {
                decay_rate,
                ..StateFeedbackOptions::default()
            };
            let eliminated = hinf_state_feedback_lmi(&plant, &opts).unwrap();
            let joint = hinf_state_feedback_lmi(
                &plant,
                &StateFeedbackOptions {
                    backoff: 0.0,
                    ..opts.clone()
                },
            )
            .unwrap();
            check_design(&eliminated);
            let (a, b) = (eliminated.gamma_reached, joint.gamma_reached);
            assert!((a - b).abs() < 1e-3 * b, "seed {seed}: {a} vs {b}");
        }
    }

    /// A bound far above any gain the design needs (κ = 10⁶‖K‖ of the free design) solves and
    /// leaves γ at the free optimum's order: the two gain-bound LMIs share a variable, whose
    /// coefficients must not be κ² apart (that ends in `NumericalError` on a full car).
    #[test]
    fn a_loose_gain_bound_solves() {
        let plant = quarter_car(1e-3);
        let free = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
        let opts = StateFeedbackOptions {
            gain_bound: Some(1e6 * free.gain_norm),
            ..StateFeedbackOptions::default()
        };
        let bounded = hinf_state_feedback_lmi(&plant, &opts).unwrap();
        check_design(&bounded);
        assert!(bounded.gamma_reached >= free.gamma_reached * (1.0 - 1e-3));
    }

    #[test]
    fn bad_options_are_errors() {
        let plant = quarter_car(1e-3);
        let opts = StateFeedbackOptions {
            gain_bound: Some(-1.0),
            ..StateFeedbackOptions::default()
        };
        assert!(matches!(
            hinf_state_feedback_lmi(&plant, &opts),
            Err(DesignError::InvalidOption(_))
        ));
    }

    #[test]
    fn unstabilizable_plant_is_infeasible() {
        // An unstable mode that u cannot reach.
        let plant = GeneralizedPlant::without_feedthrough(
            mat(2, 2, &[1.0, 0.0, 0.0, -1.0]),
            mat(2, 1, &[1.0, 1.0]),
            mat(2, 1, &[0.0, 1.0]),
            mat(2, 2, &[1.0, 0.0, 0.0, 0.0]),
            mat(2, 1, &[0.0, 1.0]),
        )
        .unwrap();
        let e = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap_err();
        assert!(
            matches!(e, DesignError::Lmi(LmiError::Infeasible { .. })),
            "{e}"
        );
    }

    #[test]
    fn scaled_quarter_car_is_order_one() {
        let plant = quarter_car(1e-3);
        let sp = PlantScaling::compute(&plant).apply(&plant).unwrap();
        assert!(plant.a().amax() > 4000.0);
        assert!(sp.a().amax() < 100.0, "{}", sp.a());
        let cd = sp.c1().amax().max(sp.d12().amax());
        assert!((0.7..=1.5).contains(&cd), "{cd}");
        for m in [sp.b1(), sp.b2()] {
            assert!(m.amax() <= 1.5 && m.amax() >= 0.7, "{m}");
        }
    }

    #[test]
    fn tiny_control_weight() {
        // A nearly unweighted control channel (ρ = 10⁻⁶) still solves and verifies.
        let plant = quarter_car(1e-6);
        let d = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default()).unwrap();
        check_design(&d);
        let ric = hinf_state_feedback_optimal(&plant, &GammaIterationOptions::default()).unwrap();
        assert!((d.gamma - ric.gamma).abs() < 1e-2 * ric.gamma);
    }

    #[test]
    fn wrong_scaling_is_an_error() {
        let plant = quarter_car(1e-3);
        let mut sc = PlantScaling::identity(&plant);
        sc.state = DVector::from_element(3, 1.0);
        assert!(matches!(
            sc.apply(&plant),
            Err(SystemError::DimensionMismatch { .. })
        ));
        let mut sc = PlantScaling::identity(&plant);
        sc.control[0] = 0.0;
        assert_eq!(
            sc.apply(&plant),
            Err(SystemError::InvalidScaling("control"))
        );
    }

    /// Degenerate shapes give results or clear errors, never panics: without states or
    /// without controls there is still a norm to minimize; without a disturbance, a
    /// performance output or a path between them there is none, and every design says so.
    #[test]
    fn degenerate_plants_give_results_or_clear_errors() {
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        let e = |r, c| DMatrix::<f64>::from_element(r, c, 1.0);
        let nothing = |r: Result<_, DesignError>| {
            matches!(
                r,
                Err(DesignError::System(SystemError::NothingToAttenuate(_)))
            )
        };
        let nothing_riccati = |r: Result<_, crate::control::riccati::RiccatiError>| {
            matches!(
                r,
                Err(crate::control::riccati::RiccatiError::System(
                    SystemError::NothingToAttenuate(_)
                ))
            )
        };
        let lmi =
            |p: &GeneralizedPlant| hinf_state_feedback_lmi(p, &StateFeedbackOptions::default());
        let riccati = |p: &GeneralizedPlant| {
            hinf_state_feedback_optimal(p, &GammaIterationOptions::default())
        };

        // No states: T_zw = D₁₁, norm 0.5 at the optimum; the design is backed off above it.
        let p = GeneralizedPlant::new(z(0, 0), z(0, 1), z(0, 1), z(1, 0), e(1, 1) * 0.5, e(1, 1))
            .unwrap();
        let d = lmi(&p).unwrap();
        assert!((d.gamma_reached - 0.5).abs() < 1e-6, "{d:?}");
        assert!((riccati(&p).unwrap().gamma_optimal - 0.5).abs() < 1e-9);
        assert!((hinf_norm(&p.open_loop()).unwrap().value - 0.5).abs() < 1e-12);

        // No control input: the open loop 1/(s + 1) is the only loop, norm 1.
        let p =
            GeneralizedPlant::new(-e(1, 1), e(1, 1), z(1, 0), e(1, 1), z(1, 1), z(1, 0)).unwrap();
        let d = lmi(&p).unwrap();
        assert!((d.gamma_reached - 1.0).abs() < 1e-6, "{d:?}");
        assert_eq!(d.k.shape(), (0, 1));
        assert!((riccati(&p).unwrap().gamma_optimal - 1.0).abs() < 1e-9);
        // At γ = the optimum itself there is no stabilizing Riccati solution.
        assert!(crate::control::riccati::hinf_state_feedback_gain(&p, 1.0).is_err());

        // No disturbance, no performance output, or a disturbance that enters nowhere.
        let empty = [
            GeneralizedPlant::new(-e(1, 1), z(1, 0), e(1, 1), e(1, 1), z(1, 0), e(1, 1)),
            GeneralizedPlant::new(-e(1, 1), e(1, 1), e(1, 1), z(0, 1), z(0, 1), z(0, 1)),
            GeneralizedPlant::new(-e(1, 1), z(1, 1), e(1, 1), e(1, 1), z(1, 1), e(1, 1)),
        ];
        for p in empty {
            let p = p.unwrap();
            assert_eq!(hinf_norm(&p.open_loop()).unwrap().value, 0.0);
            assert!(nothing(lmi(&p).map(|_| ())), "{:?}", lmi(&p));
            assert!(
                nothing_riccati(riccati(&p).map(|_| ())),
                "{:?}",
                riccati(&p)
            );
            assert!(nothing(
                crate::control::paper::paper_state_feedback(&p, &StateFeedbackOptions::default())
                    .map(|_| ())
            ));
        }
    }
}
