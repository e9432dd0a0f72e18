//! Numerical control layer: H∞ norms, Riccati equations, LMI-based H∞ state and output
//! feedback, the realizable designs and the paper's Theorems.
//!
//! Pure numerics: the modules work on plain matrices (nalgebra `DMatrix<f64>`) and know
//! nothing of specs or derivations; models enter as [`StateSpace`], [`GeneralizedPlant`] or
//! [`OutputFeedbackPlant`]. Building those plants from a derivation and running the whole
//! design (PBH checks, the designs, the controllers in the model's units) is
//! [`crate::synthesis`].
//!
//! # Problem forms
//!
//! * System (continuous time): ẋ = Ax + Bu, y = Cx + Du, G(s) = C(sI − A)⁻¹B + D.
//! * Generalized plant: ẋ = Ax + B₁w + B₂u, z = C₁x + D₁₁w + D₁₂u; state feedback u = Kx
//!   gives T_zw = (A + B₂K, B₁, C₁ + D₁₂K, D₁₁).
//! * H∞ norm ([`hinf_norm()`]): ‖G‖∞ = sup_ω σ_max(G(jω)) for Hurwitz A, by the
//!   Bruinsma–Steinbuch two-step algorithm on the Hamiltonian matrix.
//! * CARE ([`care`]): AᵀX + XA − XGX + Q = 0 with A − GX Hurwitz (G may be indefinite),
//!   by the matrix sign function.
//! * Riccati γ-iteration ([`hinf_state_feedback_optimal`]): the smallest γ for which the H∞
//!   state-feedback CARE has a stabilizing X ⪰ 0 (D₁₁ = 0, D₁₂ of full column rank; the cross
//!   term D₁₂ᵀC₁ is removed by a change of variables), and the gain K = −R⁻¹(B₂ᵀX + D₁₂ᵀC₁).
//! * LMI (the crate-internal `lmi` layer): minimize cᵀx s.t. F₀ + Σ xᵢFᵢ ⪰ 0 (≻, ⪯, ≺ with a
//!   margin), elementwise ≥ 0 and = 0, solved by Clarabel with `PSDTriangleConeT` cones in the
//!   svec convention (`svec.rs`); the designs' Clarabel settings are [`SolveOptions`], their
//!   conic problems' sizes [`ProblemSize`].
//! * LMI synthesis ([`hinf_state_feedback_lmi`]): minimize γ over Q ≻ 0, Y, γ subject to
//!
//!   ```text
//!   ⎡ AQ + QAᵀ + B₂Y + YᵀB₂ᵀ   B₁    QC₁ᵀ + YᵀD₁₂ᵀ ⎤
//!   ⎢ B₁ᵀ                     −γI   D₁₁ᵀ           ⎥ ≺ 0,     K = YQ⁻¹,
//!   ⎣ C₁Q + D₁₂Y              D₁₁   −γI            ⎦
//!   ```
//!
//!   (the paper's eq. (36), Section 3.1), after diagonal prescaling, with the closed loop
//!   verified by the H∞-norm algorithm.
//!
//! * Output feedback ([`hinf_output_feedback_lmi`]): full-order ẋc = Ac xc + Bc y,
//!   u = Cc xc + Dc y, by default in the elimination form (LMIs in X, Y, γ only, the
//!   controller by explicit formulas; `output_feedback/elimination.rs`), else by the Scherer/Gahinet–Apkarian
//!   change of variables; the controller recovered through the SVD of I − XY; see
//!   `output_feedback/`.
//! * The paper's Theorems 1 (eq. 37) and 2 (eq. 53–54), as printed: `paper.rs` ([`paper_state_feedback`], [`paper_output_feedback`]).
//! * Options common to the LMI designs: a bound ‖K‖₂ ≤ κ (Q ⪰ qI, [κ²qI Y; Yᵀ Q] ⪰ 0) and a
//!   decay rate α (A → A + αI with the same Lyapunov matrix).
//! * Stabilizability and detectability ([`unstabilizable_modes_at`],
//!   [`undetectable_modes_at`]): the PBH test on the modes with Re λ ≥ −α (α = 0: plain
//!   stabilizability and detectability).
//! * Robust and constrained state feedback ([`robust_state_feedback`]): one gain for
//!   several plants (parameter-box corners, actuator fault modes) by a common Lyapunov
//!   matrix, with hard limits on outputs for disturbances of bounded energy
//!   (energy-to-peak), each promise verified at every vertex.
//! * Frequency weights by state augmentation ([`weight_output`], [`actuator_bandwidth`]): a
//!   performance output through a filter (W_k), an actuator through ω/(s + ω).
//! * Tustin discretization ([`tustin`]): the bilinear transform of a controller at a sample time.
//!
//! # Example
//!
//! ```
//! use nalgebra::DMatrix;
//! use ridegen::control::{GeneralizedPlant, StateFeedbackOptions, hinf_state_feedback_lmi};
//!
//! // ẋ = −x + w + u, z = [x; 0.5u]: the optimum is γ* = 1/√5 with K = −4.
//! let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
//! let plant = GeneralizedPlant::without_feedthrough(
//!     m(1, 1, &[-1.0]), m(1, 1, &[1.0]), m(1, 1, &[1.0]),
//!     m(2, 1, &[1.0, 0.0]), m(2, 1, &[0.0, 0.5]),
//! )?;
//! let design = hinf_state_feedback_lmi(&plant, &StateFeedbackOptions::default())?;
//! // The optimum γ*, and the guaranteed γ of the controller 1 % above it.
//! assert!((design.gamma_reached - 1.0 / 5f64.sqrt()).abs() < 1e-4);
//! assert!((design.gamma - 1.01 * design.gamma_reached).abs() < 1e-9);
//! assert!(design.closed_loop_norm <= design.gamma);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Linking
//!
//! Clarabel's SDP support needs BLAS/LAPACK: the system OpenBLAS (on Debian the package
//! `libopenblas0`), loaded by `crate::openblas` when the first LMI is solved rather than linked,
//! so that commands which solve none do not pay for loading it. Clarabel is built with `faer-sparse`, so that its "auto" linear
//! solver picks faer's supernodal LDLᵀ for the KKT systems of SDPs: a PSD cone of side m puts
//! a dense block of m(m+1)/2 rows into the KKT matrix, which the simplicial QDLDL factors
//! without dense kernels (several times slower on the 8-DOF output-feedback LMI).

pub(crate) mod controller;
pub(crate) mod design;
pub(crate) mod discretize;
pub(crate) mod hinf_norm;
pub(crate) mod lmi;
pub(crate) mod output_feedback;
pub(crate) mod paper;
pub(crate) mod pbh;
pub(crate) mod realizable;
pub(crate) mod riccati;
pub(crate) mod riccati_output_feedback;
pub(crate) mod robust;
pub(crate) mod state_feedback;
pub(crate) mod svec;
pub(crate) mod system;
pub(crate) mod weighting;

pub use controller::Controller;
pub use controller::ShapeMismatch;
pub use design::{DesignError, Requirement};
pub use discretize::{DiscreteController, DiscretizeError, tustin};
pub use hinf_norm::{
    HinfError, HinfNorm, HinfOptions, hinf_norm, hinf_norm_with, max_real_eigenvalue, sigma_max,
};
pub use lmi::{LmiError, ProblemSize, SolveOptions, SolverStatus};
pub use output_feedback::{
    OfForm, OutputFeedbackDesign, OutputFeedbackOptions, OutputFeedbackScaling,
    hinf_output_feedback_lmi,
};
pub use paper::{backoff_decay_rate, paper_output_feedback, paper_state_feedback};
pub use pbh::{HiddenMode, undetectable_modes_at, unstabilizable_modes_at};
pub use realizable::{
    DesignMethod, MethodChoice, realizable_output_feedback, realizable_state_feedback,
};
pub use riccati::{
    CareSolution, GammaIterationOptions, HinfStateFeedbackOptimum, RiccatiError, RiccatiGain, care,
    hinf_state_feedback_gain, hinf_state_feedback_optimal, lyapunov,
};
pub use riccati_output_feedback::{
    CentralController, HinfOutputFeedbackOptimum, hinf_output_feedback_optimal,
};
pub use robust::{
    LevelPoint, LimitsProof, PeakCheck, PeakLimit, RobustDesign, RobustOptions, Vertex,
    VertexCheck, actuator_fault, fault_modes, robust_state_feedback, worst_case_peak,
};
pub use state_feedback::{
    PlantScaling, StateFeedbackDesign, StateFeedbackOptions, hinf_state_feedback_lmi,
};
pub use system::{GeneralizedPlant, OutputFeedbackPlant, StateSpace, SystemError};
pub use weighting::{actuator_bandwidth, weight_output};

/// `f` applied to every item, each on a thread of its own, the results in the items' order; a
/// panic in one is raised again here, as if the calls had been made in turn. For independent
/// solves: each solver runs on one thread, so the results do not depend on this.
pub(crate) fn side_by_side<T: Send, R: Send>(items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    std::thread::scope(|scope| {
        let f = &f;
        let threads: Vec<_> = items
            .into_iter()
            .map(|item| scope.spawn(move || f(item)))
            .collect();
        threads
            .into_iter()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    })
}

/// Helpers shared by the unit tests of the control modules.
#[cfg(test)]
pub(crate) mod test_support {
    use super::GeneralizedPlant;
    use nalgebra::DMatrix;

    /// `plant` with its force in units of `unit` N (B₂ and D₁₂ divided by `unit`): the same
    /// problem in other units, for the tests that a design does not depend on them.
    pub(crate) fn with_force_in(plant: &GeneralizedPlant, unit: f64) -> GeneralizedPlant {
        GeneralizedPlant::new(
            plant.a().clone(),
            plant.b1().clone(),
            plant.b2() / unit,
            plant.c1().clone(),
            plant.d11().clone(),
            plant.d12() / unit,
        )
        .unwrap()
    }

    /// Quarter car with sprung mass `ms` (unsprung 40 kg, k_s = 20 kN/m, c_s = 1 kN·s/m,
    /// k_t = 190 kN/m): x = [z_s − z_u, ż_s, z_u − z_r, ż_u], w = ż_r, u = the actuator force
    /// between the masses, z = [z̈_s; ρu].
    pub(crate) fn quarter_car(ms: f64, rho: f64) -> GeneralizedPlant {
        let (mu, ks, cs, kt) = (40.0, 20000.0, 1000.0, 190000.0);
        let m = DMatrix::from_row_slice;
        GeneralizedPlant::without_feedthrough(
            m(
                4,
                4,
                &[
                    0.0,
                    1.0,
                    0.0,
                    -1.0, //
                    -ks / ms,
                    -cs / ms,
                    0.0,
                    cs / ms, //
                    0.0,
                    0.0,
                    0.0,
                    1.0, //
                    ks / mu,
                    cs / mu,
                    -kt / mu,
                    -cs / mu,
                ],
            ),
            m(4, 1, &[0.0, 0.0, -1.0, 0.0]),
            m(4, 1, &[0.0, 1.0 / ms, 0.0, -1.0 / mu]),
            m(
                2,
                4,
                &[-ks / ms, -cs / ms, 0.0, cs / ms, 0.0, 0.0, 0.0, 0.0],
            ),
            m(2, 1, &[1.0 / ms, rho]),
        )
        .unwrap()
    }

    /// The tests' deterministic random numbers.
    pub(crate) use crate::linalg::test_support::lcg;
}
