//! Robust and constrained H∞ state feedback by LMIs: one gain u = Kx for several plants at
//! once, with hard limits on outputs, each promise verified independently of the solver.
//!
//! The plants are the *vertices* of a design: the corners of a box of uncertain parameters
//! (empty and loaded car, soft and hard tyres), re-derived at each corner, and the fault
//! modes of the actuators (B₂ with a column scaled by the effectiveness left to that
//! actuator). Because the closed loop is affine in the vertex data for a fixed K, a gain that
//! keeps one Lyapunov matrix for every vertex holds on the whole convex hull of their
//! (A, B₁, B₂, C₁, D₁₂), which is the polytopic argument of Gao, Lam and Wang (2006) and of
//! the reliable designs; between vertices of a parameter box the data are in that hull only
//! where they depend affinely on the parameters, so the verification also samples inside.
//!
//! # The LMIs (D₁₁ = 0 at every vertex)
//!
//! For each vertex i, with the common Q ≻ 0 and Y (K = YQ⁻¹) and μ = γ²:
//!
//! ```text
//! ⎡ He(AᵢQ + B₂ᵢY) + 2αQ + B₁ᵢB₁ᵢᵀ    QC₁ᵢᵀ + YᵀD₁₂ᵢᵀ ⎤
//! ⎣ C₁ᵢQ + D₁₂ᵢY                      −μ I            ⎦ ≺ 0
//! ```
//!
//! (the bounded-real lemma in the form without D₁₁ of [`super::state_feedback`], decay rate
//! α as there). With P = Q⁻¹ it says d/dt (xᵀPx) < wᵀw − zᵀz/γ² along every trajectory of
//! vertex i, so: ‖T_zw‖∞ < γ, and from x(0) = 0, xᵀPx < ∫wᵀw ≤ E for every disturbance of
//! energy at most E.
//!
//! # Hard limits (energy-to-peak)
//!
//! An output z_j = c_j x + d_j u (a suspension travel, a dynamic tyre load, an actuator force)
//! with the limit |z_j(t)| ≤ L_j for all disturbances with ∫wᵀw ≤ E: by Cauchy–Schwarz,
//! |z_j|² ≤ (c_j + d_jK) Q (c_j + d_jK)ᵀ · xᵀPx, so it holds if
//!
//! ```text
//! ⎡ L_j²/E              c_jQ + d_jY ⎤
//! ⎣ (c_jQ + d_jY)ᵀ      Q           ⎦ ⪰ 0
//! ```
//!
//! (Chen and Guo, "Constrained H∞ control of active suspensions: an LMI approach", IEEE
//! Trans. Control Syst. Technol. 13, 2005; the generalized-H₂ bound). The limit is tightened
//! by a relative 1e-4 in the LMI so that the controller meets L_j itself.
//!
//! # Verification
//!
//! At every vertex, independently of Clarabel: A + B₂K certified Hurwitz (and as fast as α),
//! ‖T_zw‖∞ ≤ γ by Bruinsma–Steinbuch, and the exact worst-case peak of each limited output,
//! sup |z_j(t)| over ∫wᵀw ≤ E, which for one output is √(E · c̄ W c̄ᵀ) with c̄ = c_j + d_jK and
//! W the controllability Gramian of (A + B₂K, B₁) (A_cl W + W A_clᵀ + B₁B₁ᵀ = 0), at most L_j.
//! A promise not kept is an error naming it.
//!
//! # Conditioning
//!
//! Each limit row enters normalized, |c_j x/L_j| ≤ 1 in the scaled coordinates below (the
//! factor √(σE)/L_j), so a 0.1 m travel beside a 3 kN force gives entries of the same order.
//! Two things make limits fail on a plant like the 8-DOF car, and both are dealt with at the
//! root here:
//!
//! * **An unbounded feasible set.** The limits' LMIs bound Q, not Y: near a binding limit
//!   the solver's point drifts towards ever larger gains (‖K‖₂ ≈ 6e7 for one travel limit on
//!   the 8-DOF car) and its KKT systems lose rank (`NumericalError`,
//!   `InsufficientProgress`). The gain bound of the nominal designs
//!   ([`RobustOptions::gain_bound`], the spec's `gain_bound`) is imposed here too, which
//!   bounds Y by Q and decides such cases: a clear infeasible verdict instead.
//! * **Repeated cones.** A limit's LMI involves only the common Q and Y, so a limit that is
//!   the same at several vertices (a travel's geometry, a force) is imposed once: eight
//!   limits at 20 vertices would otherwise be 160 cones, more than 4 GB of solver memory.
//! * **A gain bound the solver resolves.** ‖K‖₂ ≤ κ goes through a scalar q under Q's
//!   smallest eigenvalue (`add_gain_bound`: Q̂ ⪰ qT⁻² and [q S_u⁻², Ŷ/κ; Ŷᵀ/κ, Q̂] ⪰ 0).
//!   Unweighted, q's coefficients in the second LMI are
//!   max S_u⁻² / max T⁻² times those in the first, 6e-8 on the 8-DOF car: its (1,1) block
//!   and ŶQ̂⁻¹Ŷᵀ/κ² were about 1e-12 and 1e-10 there, at Clarabel's residuals on blocks of
//!   1e-2, and on the load box × {none, f_RL failed} the least-effort point met every LMI to
//!   the solver's tolerances with q of the wrong sign and ‖K‖₂ = 1.54e5 against κ = 1e5. The
//!   robust design weighs that LMI by the congruence diag(aI, I), a² about
//!   max T⁻² / max S_u⁻² (a power of two), so that q has coefficients of the same size in
//!   both: the same constraint in exact arithmetic, resolved by the solver (that design's
//!   least-effort point then has ‖K‖₂ = 4.09e4, and its Q̂, Ŷ certify ‖K‖₂ ≤ 0.9992 κ).
//!   Where the bound binds it then costs what it should: γ* rose from 234.25 to 240.02 on
//!   that design, which the unresolved bound had not constrained. The unit test
//!   `the_gain_bound_holds_whatever_the_unit_of_the_force` has the same failure on the
//!   quarter car with its force in mN. (The nominal state feedback tries the unweighted form
//!   first and weighs it where that point does not resolve the bound,
//!   [`super::state_feedback`], "Optional gain bound"; the robust design weighs it always.)
//!
//! # Scaling
//!
//! The LMIs are solved in the coordinates of [`PlantScaling`] computed on the *envelope* of
//! the vertices, the plant whose every entry is the largest magnitude of that entry over
//! them: one change of coordinates for all (one Q serves every vertex) fitted to the largest
//! data of each entry. Fitted to the first vertex alone, a box of tyre stiffness 1.9e5 …
//! 1.9e11 N/m left the stiff corner's scaled A with entries of 7e7 and its B₁ of 1e6; on
//! the envelope they are 7e4 (the stiff corner's own fastest mode) and 1.1. μ is in units of the largest open-loop norm of
//! the vertices (the least γ is at least the hardest vertex's own optimum), as in
//! [`super::state_feedback`].
//!
//! A first-order actuator's force state f (ḟ = ω(u − f), `actuator_bandwidth`) is driven by
//! its command alone: its row of A is zero off the diagonal, so Parlett–Reinsch has nothing
//! to balance its column against and leaves it in newtons (T = 1), and the command gets
//! S_u = T/ω. On the quarter car with a 300 rad/s actuator that put Q̂'s force entry at
//! 1.2e3 beside 2e-2 … 1e-5 for the car's states and the least effort t at 4e7 (scaled):
//! Clarabel's iterates drifted (κ/τ ≫ 1, the objective creeping up) to `MaxIterations` at
//! every level up to 2γ*, with μ ≤ level² instead of the equality, and with a trace term
//! in the objective alike. The design's scaling
//! ([`PlantScaling::compute_with_actuator_states`]) gives such a state the T that makes its
//! column of Â (the force in the car's scaled rows) of max-norm one and its command the
//! same scale, S_u = T (the command and the force it asks for are one physical quantity):
//! Q̂'s force entry is then 1.2 and t 1.2, solved in about 25 iterations. Plants without
//! actuator states get [`PlantScaling::compute`]'s scaling.
//!
//! # Well-posedness (checked before any solve)
//!
//! * **Every vertex stabilizable to the decay rate.** A mode of a vertex with Re λ ≥ −α that
//!   no actuator reaches (PBH test in the common coordinates, rank tolerance
//!   [`PBH_RANK_TOL`] of the vertex's data, so that an actuator left with 1e-12 of its force
//!   reaches nothing) is a [`Requirement::Stabilizable`] error naming the vertex and the mode:
//!   no gain moves it, and the LMIs would be infeasible, which Clarabel reported as
//!   `NumericalError`, `DualInfeasible` or `AlmostPrimalInfeasible` on the corpus.
//! * **Time scales within [`MAX_TIME_SCALE_RATIO`].** One Lyapunov matrix for modes 10⁵
//!   apart (a 0.3 g sprung mass on the quarter car's spring, an actuator of 10⁹ rad/s) needs
//!   entries of that ratio squared, beyond what an interior-point method resolves in double
//!   precision: corpus boxes whose modes are 5e4 and 8e4 apart end at Clarabel's first
//!   iteration whatever the regularization. The designs of the specs and tests (W_k filters up
//!   to 100 Hz, actuators of 300 rad/s, the velocity road's 0.3 rad/s) are within it. A
//!   wider spread is an error naming the two vertices and their modes.
//!
//! # Infeasible limits
//!
//! **Phase 1.** Before the γ* solve, the limits are decided together: min t with every
//! limit's row over its L bounded by t, [t, v; vᵀ, Q̂] ⪰ 0, and the dissipation inequality
//! without the H∞ level (what any level's LMI implies: its Schur complement in the level's
//! block), so √t* is the factor by which the limits must be raised together for any level
//! to meet them. Above 1 beyond the solver's accuracy (`Solved`, √t* > `DECIDED_FACTOR`, 1 + 1e-3)
//! no level exists, and the design ends there. Why first: the γ* solve of such a problem
//! does not end in a certificate. On the 8-DOF car's load box × any one wheel actuator
//! failed (20 vertices, the road height, travel 0.35 m, 3 kN, ‖K‖₂ ≤ 1e5) it climbed μ for
//! minutes towards one, was accepted at `AlmostSolved` at a regularization of 1e-4
//! (γ* ≈ 6.3e3), and both problems at the back-off level above it were then certified
//! infeasible; phase 1 says in 23 iterations that those limits hold together only raised by
//! 1.0096 (the same on OpenBLAS's Zen, Haswell, Sandybridge and Prescott kernels). Its
//! problem is smaller than the γ* solve's (no H∞ blocks).
//!
//! A limit far below what any gain reaches (a travel of 1e-9 m) gives the solver
//! coefficients of the ratio and no answer. Where phase 1 decides the limits infeasible,
//! or where the design's first solve fails, each limit is decided alone: the least
//! worst-case peak any gain reaches with the energy bound (min t over [t, v̂; v̂ᵀ, Q̂] ⪰ 0,
//! v̂ the limit's row in units of its own size, so that the problem is well scaled whatever
//! L) is compared with L, and the first limit above its reach is an error saying the least
//! peak; otherwise phase 1's factor is the error (where the first solve fails, any factor
//! above 1). The common Lyapunov matrix makes both sufficient conditions: with several
//! vertices a gain may exist that they cannot find, which the errors say.
//!
//! With unmeasured states (below) phase 1 runs first on the problem without the gain's
//! structure, a relaxation of the structured one: what it refuses no structured gain keeps,
//! so such limits are refused before the coupling's solve (the unstructured γ* problem,
//! which near infeasible limits is the slow one), and the error says the relaxation's
//! verdict ("even for a gain that used the unmeasured states"). Otherwise the structured
//! phase 1 follows the coupling, as without unmeasured states.
//!
//! # Limits per vertex
//!
//! The common Lyapunov matrix proves each limit on the whole convex hull of the vertices'
//! data, which is more than the verification asks: at each vertex the exact worst-case peak
//! of its own closed loop. Where phase 1 refuses the limits together,
//! [`LimitsProof::PerVertex`] designs with the limits raised by its factor and
//! [`RAISE_MARGIN`] instead, and verifies the declared limits on each vertex's closed loop
//! (and the synthesis layer on the grid inside the box): a weaker promise, since between
//! vertices and grid points only the raised limits are proved (for data affine in the
//! parameters), and [`RobustDesign::limits_raised`] says it. It helps where the common
//! matrix is what is conservative: on the 8-DOF car's load box × any one wheel actuator
//! failed, with the travels at 0.35 m and 3 kN, phase 1 refuses the limits by a factor
//! 1.0096 while the gain designed at 0.36 m keeps 0.291 m and 1.56 kN at every vertex. On
//! one vertex it cannot help: phase 1 is then exact (for a fixed gain the least Q is the
//! Gramian, which serves every limit at once), and the error names the limit missed.
//! Where phase 1 accepts the limits the common proof is kept.
//!
//! # Back-off and conditioning
//!
//! γ* is the minimum of μ. The controller is built at the fixed level (1 + δ)γ*
//! ([`super::design`] docs, "Back-off"; δ = [`RobustOptions::backoff`]) as the point of
//! least control effort there: min t subject to ŶQ̂⁻¹Ŷᵀ ⪯ tI ([tI, Ŷ; Ŷᵀ, Q̂] ⪰ 0), i.e.
//! K Q Kᵀ ⪯ σt S_u², and since Q bounds the closed loop's controllability Gramian from w,
//! √(E·t) bounds every actuator's worst-case command (in S_u units) over disturbances of
//! energy E. The feasibility point alone (the solver's central point) is not bounded in the
//! gain where the level's feasible set is not: without a gain bound the quarter car on
//! `road = "velocity"` gets ‖K‖₂ = 1.8e8; the least-effort point bounds it by the effort
//! that the level needs, and being the minimizer of a convex problem it is one gain,
//! whatever the BLAS kernel (to the solver's accuracy). Only where Clarabel cannot solve
//! the least-effort problem, or its point does not verify at every vertex, is the
//! feasibility point at the level taken instead, as a last resort
//! ([`RobustDesign::point`] says which): valid (verified like any) but not unique, so it
//! may differ between machines. The quarter car with a 300 rad/s actuator, alone and with
//! W_k besides, ends the least-effort problem in `MaxIterations` and `NumericalError` when
//! its actuator state is left as balancing leaves it; with the state fitted ("Scaling") it
//! takes the least-effort point, as `specs/quarter_car.toml`'s and
//! `specs/quarter_car_robust.toml`'s designs do, on each of OpenBLAS's Zen, Haswell,
//! Sandybridge and Prescott kernels. Clarabel's `AlmostSolved` is
//! accepted (the design is verified anyway).
//!
//! At the fixed level the H∞ block is a constant (`HinfLevel::Fixed`), not μ held by an
//! equality: an equality's row has only the static regularization on the diagonal of
//! Clarabel's KKT system, and on parts of the 8-DOF car's load box × faults (8 and 10
//! vertices) every solve at the level failed there at its first iteration. Each solve starts
//! at Clarabel's default static regularization and raises it where it must (`solve`).
//!
//! # Unmeasured states
//!
//! [`RobustOptions::unmeasured_states`] are states no sensor measures (the road filter's of
//! `road = "velocity"`: the road heights under the wheels); the gain must not use them,
//! K = [K_m, 0]. That is not convex in (Q, Y) in general; the standard restriction is a
//! block-diagonal Lyapunov matrix with Y zero in the unmeasured columns. Here the structure
//! is one step wider: in the order (measured m, unmeasured r),
//!
//! ```text
//! Q̂ = ⎡ Q_m       Q_m N         ⎤      Ŷ = [ Y_m   Y_m N ]   ⇒   K = ŶQ̂⁻¹ = [ Y_mQ_m⁻¹   0 ]
//!     ⎣ NᵀQ_m     Q_r + NᵀQ_mN  ⎦
//! ```
//!
//! linear in (Q_m, Q_r, Y_m) for a fixed N; N = 0 is the block-diagonal P = diag(P_m, P_r).
//! It is the Lyapunov function V = xᵀP_m x + (z_r − Nᵀx)ᵀP_r(z_r − Nᵀx): block-diagonal in
//! the measured states and the road height *relative to* Nᵀx. N is the coupling
//! Q̂_mm⁻¹Q̂_mr of the optimum of the LMIs without the structure (one more solve), so that
//! the structured problem holds that very Lyapunov matrix and loses only the gain's road
//! columns; where that solve fails, the static response N = S(SᵀS)⁻¹, S = −Â_mm⁻¹Â_mr (the
//! car's heights following the road). Conservative, and measured: on the quarter car with
//! `road = "velocity"` the block-diagonal form guarantees no travel below 19.9 m for the
//! bump's energy (the tyre's coupling k_t/m_u between road and wheel must be dominated by
//! the Lyapunov matrix alone), the static N 0.43 m, the optimum's N meets 0.25 m at a γ 4 %
//! above the unstructured design's; a tyre-load ratio the unstructured design keeps below
//! 4 is guaranteed only from about 6. What it guarantees is what every robust design does,
//! for the controller that runs from the model's states: at every vertex and fault mode of
//! the plant with the road filter, stability with the decay rate, ‖T_zw‖∞ ≤ γ and each
//! limit's worst-case peak, verified on K itself.

use nalgebra::DMatrix;

use super::design::{
    DEFAULT_BACKOFF, DesignError, REQUIREMENT_MARGIN, Requirement, certified_max_real,
    check_backoff, check_common_options, check_decay_rate, first_verified_level,
    tightened_decay_rate,
};
use super::hinf_norm::hinf_norm;
use super::lmi::{LmiError, LmiProblem, LmiSolution, MatExpr, SolveOptions, SolverStatus, Var};
use super::pbh::{PBH_RANK_TOL, unstabilizable_modes_in_units};
use super::riccati::lyapunov;
use super::state_feedback::{
    GainBoundWeighting, PlantScaling, add_gain_bound, cross_block, disturbance_term,
    gain_of_solution, level_block_without_feedthrough, reference_gamma, sigma_without_feedthrough,
    state_block,
};
use super::system::{GeneralizedPlant, SystemError};
use crate::linalg;

/// An output with a hard limit: z = c x + d u, |z(t)| ≤ `limit` for every disturbance of
/// energy at most [`RobustOptions::disturbance_energy`].
#[derive(Debug, Clone, PartialEq)]
pub struct PeakLimit {
    /// Its name, for reports and errors.
    pub name: String,
    /// c (1 × n).
    pub c: DMatrix<f64>,
    /// d (1 × n_u).
    pub d: DMatrix<f64>,
    /// The limit L > 0, in the output's units.
    pub limit: f64,
}

/// One plant the gain must serve: a corner of the parameter box, a fault mode, or both.
#[derive(Debug, Clone, PartialEq)]
pub struct Vertex {
    /// Its name, for reports and errors (e.g. `m_s = 1.25·nominal, FL failed`).
    pub name: String,
    /// The generalized plant (D₁₁ = 0).
    pub plant: GeneralizedPlant,
    /// The limited outputs at this vertex (their c and d may differ between vertices).
    pub peaks: Vec<PeakLimit>,
}

/// Options of [`robust_state_feedback`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustOptions {
    /// The bound E on the disturbance energy ∫wᵀw dt that the hard limits hold for (in the
    /// units of w squared times seconds). Needed when a vertex has a [`PeakLimit`].
    pub disturbance_energy: Option<f64>,
    /// Guaranteed decay rate α ≥ 0 at every vertex.
    pub decay_rate: f64,
    /// ‖K‖₂ ≤ κ (in the plant's own units), as [`super::StateFeedbackOptions::gain_bound`];
    /// `None`: no bound. Besides the user's requirement it bounds the feasible set: without
    /// it the limits' LMIs leave Y unbounded and the solver's point drifts to huge gains
    /// (module docs, "Conditioning").
    pub gain_bound: Option<f64>,
    /// The states the gain may not use (indices; their columns of K are zero): states no
    /// sensor measures, as the road filter's of a velocity road (module docs, "Unmeasured
    /// states").
    pub unmeasured_states: Vec<usize>,
    /// What proves the hard limits (module docs, "Limits per vertex").
    pub limits_proof: LimitsProof,
    /// Strictness margin ε of the LMIs (scaled units).
    pub margin: f64,
    /// Back-off δ (`control/design.rs`, "Back-off"): the controller is the one of least
    /// control effort at (1 + δ)γ* (module docs, "Back-off and conditioning").
    pub backoff: f64,
    /// Clarabel settings.
    pub solver: SolveOptions,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            disturbance_energy: None,
            decay_rate: 0.0,
            gain_bound: None,
            unmeasured_states: Vec::new(),
            limits_proof: LimitsProof::CommonLyapunov,
            margin: 1e-6,
            backoff: DEFAULT_BACKOFF,
            solver: SolveOptions::default(),
        }
    }
}

/// What proves a design's hard limits (module docs, "Limits per vertex").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LimitsProof {
    /// The common Lyapunov matrix of the LMIs proves every limit on the convex hull of the
    /// vertices' data; limits it cannot prove together are an error.
    #[default]
    CommonLyapunov,
    /// Where the common matrix cannot prove the limits together, the LMIs take them raised by
    /// phase 1's least factor and 2 % (module docs, "Limits per vertex"), and the declared
    /// limits are verified on
    /// each vertex's own closed loop (the exact worst-case peak) instead of on the hull.
    PerVertex,
}

/// What the final gain does at one vertex, computed independently of the LMI solver.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexCheck {
    /// The vertex's name.
    pub name: String,
    /// ‖T_zw‖∞ of its closed loop (≤ γ).
    pub closed_loop_norm: f64,
    /// Largest Re λ(A + B₂K) (< −α).
    pub max_real: f64,
    /// The worst-case peak of each limited output, in the order of [`Vertex::peaks`].
    pub peaks: Vec<PeakCheck>,
}

/// The exact worst-case peak of a limited output at one vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakCheck {
    /// The output's name.
    pub name: String,
    /// The limit asked for.
    pub limit: f64,
    /// sup |z(t)| over every disturbance of energy at most E (≤ `limit`).
    pub worst_peak: f64,
}

/// Result of [`robust_state_feedback`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustDesign {
    /// The gain of u = Kx, common to every vertex.
    pub k: DMatrix<f64>,
    /// The level γ guaranteed at every vertex: the back-off above `gamma_reached`.
    pub gamma: f64,
    /// The optimum γ* of the LMIs (the best one common Lyapunov matrix allows).
    pub gamma_reached: f64,
    /// ‖K‖₂.
    pub gain_norm: f64,
    /// Every vertex, verified.
    pub vertices: Vec<VertexCheck>,
    /// Interior-point iterations of the final solve.
    pub iterations: u32,
    /// Which point of the level's feasible set the controller is (module docs, "Back-off
    /// and conditioning").
    pub point: LevelPoint,
    /// Phase 1's least common factor √t* of the limits (module docs, "Infeasible limits"):
    /// the factor by which the declared limits could be scaled together and still be met by
    /// the common Lyapunov matrix at some level (below 1: they have that much room). `None`
    /// without limits, or where phase 1 did not solve.
    pub limits_factor: Option<f64>,
    /// The factor the LMIs raised the limits by ([`LimitsProof::PerVertex`]): the common
    /// matrix then proves only the limits times this factor, and the declared ones are
    /// verified at each vertex. `None`: the LMIs hold the declared limits.
    pub limits_raised: Option<f64>,
}

/// The point of the feasible set at the fixed level (1 + δ)γ* that a robust design takes
/// as its controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelPoint {
    /// The point of least control effort, min t with ŶQ̂⁻¹Ŷᵀ ⪯ tI: the design's selection.
    LeastEffort,
    /// The solver's central point of the level's feasible set, the last resort where the
    /// least-effort problem is not solved or its point does not verify; not unique where
    /// the feasible set is unbounded in the gain, so it may differ between machines.
    Feasibility,
}

/// Whether a solve has the H∞ level's LMI block.
#[derive(Debug, Clone, Copy, PartialEq)]
enum HinfLevel {
    /// The bounded-real LMIs with γ² = μ a variable.
    Any,
    /// The bounded-real LMIs at the fixed μ = γ²/γ_ref² given: a constant block, not a
    /// variable held by an equality (module docs, "Back-off and conditioning").
    Fixed(f64),
    /// Only their (1,1) blocks: the energy bound xᵀQ⁻¹x ≤ ∫wᵀw, for γ → ∞.
    Unbounded,
}

/// The LMIs of one solve and their variables.
struct RobustLmi {
    problem: LmiProblem,
    /// Q̂ (block-diagonal when some states are unmeasured).
    q: MatExpr,
    /// Ŷ (zero in the unmeasured states' columns).
    y: MatExpr,
    /// γ²/γ_ref² with [`HinfLevel::Any`] (none at a fixed level).
    mu: Option<Var>,
}

impl RobustLmi {
    /// The level variable μ of a problem built with [`HinfLevel::Any`].
    fn mu(&self) -> &Var {
        self.mu
            .as_ref()
            .expect("a problem with the level as a variable")
    }
}

/// How a solve bounds the limited outputs' peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LimitLevel {
    /// Each at its limit: |c_j x / L_j| ≤ 1.
    AtLimits,
    /// Every limit scaled by one variable t: |c_j x / L_j|² ≤ t (t minimized: by how much
    /// the limits must be raised together).
    Common,
    /// Only limit `j`, in units of its own row's size: the least peak any gain reaches.
    Alone(usize),
}

/// Phase 1's answer: the factor √t* by which the limits must be raised together for any
/// H∞ level to meet them (≤ 1: they can be met), and Clarabel's status of that solve.
#[derive(Debug, Clone, Copy)]
struct LimitsTogether {
    factor: f64,
    status: SolverStatus,
}

impl LimitsTogether {
    /// Whether the factor says, beyond the solver's accuracy, that no level meets the
    /// limits: `Solved` to Clarabel's full accuracy and above 1 by [`DECIDED_FACTOR`]'s margin.
    fn decided_infeasible(&self) -> bool {
        self.status == SolverStatus::Solved && self.factor > DECIDED_FACTOR
    }
}

/// The factor above which phase 1 decides the limits infeasible before any design solve.
/// t* is Clarabel's objective at a relative gap of 1e-8; on the 8-DOF car's load box ×
/// faults it agrees to 7 digits between OpenBLAS's kernels, so 1e-3 above 1 is far beyond the
/// solver's accuracy, while a factor within it is left to the design's own solves (which
/// apply the factor > 1 verdict only when they fail).
const DECIDED_FACTOR: f64 = 1.0 + 1e-3;

/// What every solve of one design shares: the scaled vertices and the units.
struct Setup {
    scaling: PlantScaling,
    scaled: Vec<GeneralizedPlant>,
    /// The factor σ of Q = σ T Q̂ T, Y = σ S_u Ŷ T (s_w⁻²), as in the state feedback.
    sigma: f64,
    /// The unit of γ (the largest open-loop norm of the vertices, or 1).
    gamma_ref: f64,
    /// The structure of the gain when some states are unmeasured.
    unmeasured: Option<Unmeasured>,
}

/// One gain u = Kx that keeps every vertex stable (decay rate α), with ‖T_zw‖∞ ≤ γ and every
/// hard limit met at every vertex, for the least such γ (backed off by δ, at the least
/// control effort there); see the module docs. Errors: a vertex no gain can stabilize to the
/// decay rate, or whose dynamics are too far apart for one Lyapunov matrix to be computed,
/// is said to be one before any solve (module docs, "Well-posedness"); limits that no level
/// can meet are `RequirementNotMet` with [`Requirement::OutputPeak`], with the least peak a
/// gain can reach; a promise the final gain does not keep is `RequirementNotMet` (limits,
/// decay rate) or `VerificationFailed` (norm); the LMIs' own failures are `Lmi`.
pub fn robust_state_feedback(
    vertices: &[Vertex],
    opts: &RobustOptions,
) -> Result<RobustDesign, DesignError> {
    check_common_options(opts.margin, 0.0, opts.decay_rate)?;
    check_backoff(opts.backoff)?;
    if let Some(kappa) = opts.gain_bound
        && !(kappa.is_finite() && kappa > 0.0)
    {
        return Err(DesignError::InvalidOption(
            "gain_bound must be positive and finite",
        ));
    }
    for vertex in vertices {
        vertex.plant.check_attenuation_problem()?;
    }
    let mut setup = Setup::new(vertices, opts)?;
    setup.check_well_posed(vertices, opts)?;
    // Clarabel's `AlmostSolved` (its tolerances met to a factor of a few, seen at 1.3e-8
    // against 1e-8 with three vertices) is accepted: γ* is then known to about that
    // accuracy, and the controller is verified at every vertex whatever the solver says.
    let solver = SolveOptions {
        accept_almost_solved: true,
        ..opts.solver.clone()
    };
    let limited = vertices.iter().any(|v| !v.peaks.is_empty());
    let per_vertex = opts.limits_proof == LimitsProof::PerVertex;
    // With unmeasured states, phase 1 without the gain's structure first: a relaxation of the
    // structured problem, so limits it refuses are refused before the coupling's solve
    // (module docs, "Infeasible limits"); with limits per vertex, the coupling is taken at the
    // limits it raises.
    let mut coupling_vertices = None;
    if limited && setup.unmeasured.is_some() {
        let free = setup.without_structure(|s| s.limits_together(vertices, opts, &solver))?;
        if let Some(phase1) = free
            && phase1.decided_infeasible()
        {
            if per_vertex {
                coupling_vertices = Some(raise_limits(vertices, phase1.factor * RAISE_MARGIN));
            } else {
                return Err(setup.without_structure(|s| {
                    s.limits_refused(phase1.factor, vertices, opts, &solver)
                }));
            }
        }
    }
    setup.couple_as_the_free_optimum(
        coupling_vertices.as_deref().unwrap_or(vertices),
        opts,
        &solver,
    )?;
    // Phase 1: whether any level meets the limits (module docs, "Infeasible limits").
    let together = if limited {
        setup.limits_together(vertices, opts, &solver)?
    } else {
        None
    };
    let limits_raised = match together {
        Some(phase1) if phase1.decided_infeasible() => {
            if !per_vertex {
                return Err(setup.limits_refused(phase1.factor, vertices, opts, &solver));
            }
            Some(phase1.factor * RAISE_MARGIN)
        }
        _ => None,
    };
    // The limits the LMIs hold: the declared ones, or with limits per vertex raised to what
    // the common matrix proves; the gain is verified against the declared ones either way.
    let raised_vertices = limits_raised.map(|factor| raise_limits(vertices, factor));
    let lmi_vertices = raised_vertices.as_deref().unwrap_or(vertices);
    let mut stage1 = setup.build(lmi_vertices, opts, HinfLevel::Any)?;
    stage1.problem.minimize(&stage1.mu().expr())?;
    let sol = match solve(&stage1.problem, &solver) {
        Ok(sol) => sol,
        // Near infeasible limits the least γ grows without bound, and limits far below what
        // any gain reaches give the solver coefficients of the ratio: which limits, and how
        // far, is decided by problems of their own (module docs, "Infeasible limits").
        Err(e) => {
            if limited && limits_raised.is_none() {
                setup.check_each_limit_reachable(vertices, opts, &solver)?;
                if let Some(phase1) = together
                    && phase1.factor > 1.0
                {
                    return Err(setup.limits_not_together(phase1.factor, vertices, opts));
                }
            }
            return Err(setup.explain(e, lmi_vertices));
        }
    };
    let gamma_opt = setup.gamma_ref * sol.scalar(stage1.mu())?.max(0.0).sqrt();
    let gamma_opt_status = sol.status;
    let design = first_verified_level(gamma_opt, opts.backoff, |level| {
        let at_level = |least_effort: bool| -> Result<_, DesignError> {
            let fixed = (level / setup.gamma_ref).powi(2);
            // The level as a constant, not μ held by an equality: Clarabel's KKT system
            // carries an equality's row with only the static regularization on its diagonal,
            // and on parts of the 8-DOF car's load box × faults every solve at the level ended
            // there (`NumericalError` after one iteration) at the default regularization.
            let mut stage2 = setup.build(lmi_vertices, opts, HinfLevel::Fixed(fixed))?;
            if least_effort {
                // ŶQ̂⁻¹Ŷᵀ ⪯ tI, t minimized (module docs, "Back-off and conditioning").
                let effort = stage2.problem.scalar();
                let nu = stage2.y.nrows();
                stage2.problem.psd(&MatExpr::sym_block(&[
                    vec![
                        Some(effort.expr().scalar_times(&DMatrix::identity(nu, nu))?),
                        Some(stage2.y.clone()),
                    ],
                    vec![None, Some(stage2.q.clone())],
                ])?)?;
                stage2.problem.minimize(&effort.expr())?;
            }
            let sol = solve(&stage2.problem, &solver);
            Ok((stage2, sol))
        };
        // Where the least-effort point cannot be computed to the solver's accuracy, or does
        // not verify, the feasibility point at the level (its central point) is the
        // controller; a point that does not verify either tries the next level.
        let verify = |stage2: &RobustLmi, sol: &LmiSolution, point: LevelPoint| match setup
            .verified(vertices, opts, stage2, sol, level, point)
        {
            Ok(design) => Ok(Ok(design)),
            Err(e) if another_point_may_verify(&e) => Ok(Err(e)),
            Err(e) => Err(e),
        };
        if let (stage2, Ok(sol)) = at_level(true)?
            && let Ok(Ok(design)) = verify(&stage2, &sol, LevelPoint::LeastEffort)
        {
            return Ok(Ok(design));
        }
        match at_level(false)? {
            (stage2, Ok(sol)) => verify(&stage2, &sol, LevelPoint::Feasibility),
            (_, Err(e @ (LmiError::SolverFailed { .. } | LmiError::Unbounded { .. }))) => {
                Ok(Err(setup.explain(e, lmi_vertices)))
            }
            // The γ* solve's point is feasible at every level above γ*, so a certificate here
            // contradicts it: neither answer is proved (the 8-DOF car's load box × faults on
            // the road height, γ* accepted at `AlmostSolved`, then `PrimalInfeasible` above).
            (_, Err(LmiError::Infeasible { status })) => Err(DesignError::Unsupported(format!(
                "the robust LMIs are not solved consistently here: the solve for the least \
                     level reached γ* = {gamma_opt:.4e} (Clarabel's {gamma_opt_status:?}), and \
                     at the back-off level {level:.4e} above it Clarabel certifies them \
                     infeasible ({status:?}); no gain is proved or refuted; expected a \
                     narrower parameter box, fewer fault modes or higher limits"
            ))),
            (_, Err(e)) => Err(setup.explain(e, lmi_vertices)),
        }
    })
    .map_err(|e| match e {
        // At every level tried the solver's point (accepted at `AlmostSolved`) left a vertex
        // unstable: the LMIs are not solved to an accuracy that proves anything.
        DesignError::ClosedLoopUnstable { max_real, .. } => DesignError::Unsupported(format!(
            "the robust LMIs are solved only to Clarabel's reduced accuracy here: at \
                 (1 + δ)γ*, (1 + 2δ)γ* and (1 + 4δ)γ* (γ* = {gamma_opt:.4e}) the solver's \
                 gain leaves a vertex unstable (max Re λ = {max_real:.4e}); expected a \
                 narrower parameter box"
        )),
        // A declared limit the gain misses at a vertex, designed at the raised limits: the
        // route of limits per vertex has no gain for them.
        DesignError::RequirementNotMet {
            requirement: Requirement::OutputPeak,
            message,
        } if limits_raised.is_some() => DesignError::RequirementNotMet {
            requirement: Requirement::OutputPeak,
            message: format!(
                "{message}: the limits hold together with one Lyapunov matrix only raised by \
                 a factor {:.4}, and the gain designed with them raised by {:.4} (limits \
                 per vertex) misses the declared ones at every back-off level; expected \
                 higher limits, or a lower energy",
                together.map_or(f64::NAN, |p| p.factor),
                limits_raised.unwrap_or(f64::NAN),
            ),
        },
        other => other,
    })?;
    Ok(RobustDesign {
        gamma_reached: gamma_opt,
        limits_factor: together.map(|p| p.factor),
        limits_raised,
        ..design
    })
}

/// How far above phase 1's least common factor the route of limits per vertex
/// ([`LimitsProof::PerVertex`]) raises the limits in the LMIs. At the least factor itself
/// the LMIs are feasible only at an unbounded H∞ level; 2 % above it the level is finite
/// and the solves well-conditioned (the 8-DOF car's load box × any one wheel actuator
/// failed, raised 1.9 % above its factor, has γ* = 914 and a verified design), while the
/// common matrix still proves the limits to within 2 % of the least it can.
pub(crate) const RAISE_MARGIN: f64 = 1.02;

/// The vertices with every limit multiplied by `factor`.
fn raise_limits(vertices: &[Vertex], factor: f64) -> Vec<Vertex> {
    vertices
        .iter()
        .map(|v| Vertex {
            peaks: v
                .peaks
                .iter()
                .map(|p| PeakLimit {
                    limit: p.limit * factor,
                    ..p.clone()
                })
                .collect(),
            ..v.clone()
        })
        .collect()
}

/// Whether a level's point that failed its verification with `e` leaves the design to try
/// the level's other point and the next level, rather than end. Each of these is a promise of
/// the LMIs that their point keeps only to the solver's accuracy, and near a singular Q̂ that
/// can be far off: a norm above the level; an unstable vertex (a point accepted as
/// `AlmostSolved` may not even stabilize: the quarter car's actuator designs); a decay rate,
/// a limit's worst-case peak or the gain bound missed (with the bound's LMI unweighted, the
/// 8-DOF car on the road height with any one wheel actuator failed and the travels at
/// 0.30 m had ‖K‖₂ = 1.21e5 against 1e5 at the first level's feasibility point, and a design
/// at a later one; module docs, "Conditioning").
fn another_point_may_verify(e: &DesignError) -> bool {
    matches!(
        e,
        DesignError::VerificationFailed { .. }
            | DesignError::ClosedLoopUnstable { .. }
            | DesignError::RequirementNotMet { .. }
    )
}

/// The largest ratio of the fastest to the slowest mode among the vertices (in their common
/// coordinates) for which the robust LMIs are solved (module docs, "Well-posedness").
pub(crate) const MAX_TIME_SCALE_RATIO: f64 = 1e4;

/// Solves, and where Clarabel ends in `NumericalError` or `InsufficientProgress` (the
/// vertices' LMI blocks nearly equal make its KKT systems nearly singular: the 8-DOF car at
/// 1400 and 1450 kg of sprung mass failed at the first iteration, its load box at the 13th
/// with another BLAS kernel), once more with its static regularization a decade stronger,
/// then up to four ([`SolveOptions::static_regularization`]; the quarter car's W_k-weighted
/// design needs more than two decades once its repeated limit cones, which weighed Q̂'s
/// entries up in the first KKT system, are imposed once). The regularization moves only the
/// solver's path: the point is verified at every vertex whatever it is.
///
/// Each solve starts at the default, even where an earlier problem of the same design needed
/// more: whether one did depends on the BLAS kernel, and a problem solved at a stronger
/// regularization than it needs is solved less accurately (starting where the last one
/// succeeded left a quarter car's design at a limit just above its least peak unstable at
/// every level with Prescott's kernels).
fn solve(problem: &LmiProblem, solver: &SolveOptions) -> Result<LmiSolution, LmiError> {
    let mut result = problem.solve(solver);
    for factor in [10.0, 100.0, 1e3, 1e4] {
        match result {
            Err(LmiError::SolverFailed {
                status: SolverStatus::NumericalError | SolverStatus::InsufficientProgress,
                ..
            }) => {
                result = problem.solve(&SolveOptions {
                    static_regularization: solver.static_regularization * factor,
                    ..solver.clone()
                });
            }
            _ => break,
        }
    }
    result
}

/// A mode's |λ| and the index of the vertex it belongs to.
type ModeAt = (f64, usize);

impl Setup {
    fn new(vertices: &[Vertex], opts: &RobustOptions) -> Result<Setup, DesignError> {
        let first = vertices.first().ok_or(DesignError::InvalidOption(
            "a robust design needs at least one vertex",
        ))?;
        let dims = |p: &GeneralizedPlant| {
            (
                p.nstates(),
                p.ndisturbances(),
                p.ncontrols(),
                p.nperformance(),
            )
        };
        let (n, _, nu, _) = dims(&first.plant);
        for v in vertices {
            if dims(&v.plant) != dims(&first.plant) {
                return Err(DesignError::Unsupported(format!(
                    "vertex `{}` has (states, disturbances, controls, outputs) = {:?}, \
                     the first vertex `{}` {:?}: every vertex must be the same plant",
                    v.name,
                    dims(&v.plant),
                    first.name,
                    dims(&first.plant)
                )));
            }
            if v.plant.d11().iter().any(|&x| x != 0.0) {
                return Err(DesignError::Unsupported(format!(
                    "vertex `{}` has D11 ≠ 0 (a disturbance reaches a performance output \
                     directly); the robust design needs D11 = 0",
                    v.name
                )));
            }
            for p in &v.peaks {
                if p.c.shape() != (1, n) || p.d.shape() != (1, nu) {
                    return Err(DesignError::Unsupported(format!(
                        "limited output `{}` at vertex `{}`: c is {:?} and d {:?}, expected \
                         (1, {n}) and (1, {nu})",
                        p.name,
                        v.name,
                        p.c.shape(),
                        p.d.shape()
                    )));
                }
                if !(p.limit.is_finite() && p.limit > 0.0)
                    || p.c.iter().chain(p.d.iter()).any(|x| !x.is_finite())
                {
                    return Err(DesignError::Unsupported(format!(
                        "limited output `{}` at vertex `{}`: the limit must be finite and \
                         positive, and c, d finite (limit {})",
                        p.name, v.name, p.limit
                    )));
                }
            }
        }
        if vertices.iter().any(|v| !v.peaks.is_empty()) {
            match opts.disturbance_energy {
                Some(e) if e.is_finite() && e > 0.0 => {}
                _ => {
                    return Err(DesignError::InvalidOption(
                        "hard output limits need a disturbance energy bound, finite and > 0",
                    ));
                }
            }
        }
        let scaling = PlantScaling::compute_with_actuator_states(&envelope(vertices)?);
        let scaled = vertices
            .iter()
            .map(|v| scaling.apply(&v.plant))
            .collect::<Result<Vec<_>, _>>()?;
        // (Without disturbances there is no s_w to normalize by.)
        let sigma = if first.plant.ndisturbances() > 0 {
            sigma_without_feedthrough(&scaling)
        } else {
            1.0
        };
        // The unit of γ: the largest open-loop norm of the vertices (the least γ is at least
        // the largest vertex's own optimum, which the passive norm is of the order of).
        let gamma_ref = vertices
            .iter()
            .map(|v| reference_gamma(&v.plant))
            .fold(0.0, f64::max);
        let unmeasured = if opts.unmeasured_states.is_empty() {
            None
        } else {
            Some(Unmeasured::new(&scaled[0], &opts.unmeasured_states)?)
        };
        Ok(Setup {
            scaling,
            scaled,
            sigma,
            gamma_ref,
            unmeasured,
        })
    }

    /// The LMIs of the module docs for every vertex, in the scaled coordinates, the limits
    /// at their limits; with [`HinfLevel::Unbounded`] the dissipation inequality without the H∞
    /// level (γ → ∞), which with the limits says whether any level can meet them.
    fn build(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        level: HinfLevel,
    ) -> Result<RobustLmi, DesignError> {
        Ok(self
            .build_with(vertices, opts, level, LimitLevel::AtLimits)?
            .0)
    }

    /// [`Setup::build`] with the limits bounded as `limits` says, and the variable t of
    /// [`LimitLevel::Common`] and [`LimitLevel::Alone`].
    fn build_with(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        level: HinfLevel,
        limits: LimitLevel,
    ) -> Result<(RobustLmi, Option<Var>), DesignError> {
        let sp0 = &self.scaled[0];
        let (n, nu) = (sp0.nstates(), sp0.ncontrols());
        let mut lmi = LmiProblem::new();
        lmi.set_strict_margin(opts.margin)?;
        let (qe, ye) = structured_variables(&mut lmi, n, nu, self.unmeasured.as_ref())?;
        let alpha = tightened_decay_rate(opts.decay_rate);
        let eps = opts.margin;
        let (sigma, gamma_ref) = (self.sigma, self.gamma_ref);
        let s = &self.scaling;
        // The level's block −μ γ_ref² S_z⁻²/σ, the same at every vertex: μ a variable, the
        // fixed level's constant, or no block for γ → ∞.
        let szm2 = level_block_without_feedthrough(s, eps, gamma_ref, sigma);
        let (mu, level_block) = match level {
            HinfLevel::Any => {
                let mu = lmi.scalar();
                let block = mu.expr().scalar_times(&szm2)?;
                (Some(mu), Some(block))
            }
            HinfLevel::Fixed(fixed) => (None, Some(MatExpr::constant(szm2.scale(fixed)))),
            HinfLevel::Unbounded => (None, None),
        };
        for sp in &self.scaled {
            // [He(ÂQ̂ + B̂₂Ŷ) + 2αQ̂ + B̂₁S_w⁻²B̂₁ᵀ/σ, Q̂Ĉ₁ᵀ + ŶᵀD̂₁₂ᵀ; ∗, −μ γ_ref² S_z⁻²/σ]:
            // the state feedback's LMI without D₁₁, one per vertex.
            let m11 = state_block(sp, &qe, &ye, alpha, eps)?
                .add_constant(&disturbance_term(sp, s, sigma))?;
            let m = match &level_block {
                Some(m22) => {
                    let m12 = cross_block(sp, &qe, &ye)?;
                    MatExpr::sym_block(&[
                        vec![Some(m11), Some(m12)],
                        vec![None, Some(m22.clone())],
                    ])?
                }
                None => m11,
            };
            lmi.nsd(&m)?;
        }
        match opts.gain_bound {
            // Q̂ − q T⁻² ≻ 0 there proves Q̂ ≻ 0 (as in the nominal state feedback).
            Some(kappa) => {
                add_gain_bound(
                    &mut lmi,
                    &qe,
                    &ye,
                    s,
                    kappa * (1.0 - REQUIREMENT_MARGIN),
                    true,
                    GainBoundWeighting::Balanced,
                )?;
            }
            None => {
                lmi.pd(&qe)?;
            }
        }
        // Hard limits: [1, v; vᵀ, Q̂] ⪰ 0 with v = (ĉQ̂ + d̂Ŷ)·√(σE)/L (module docs, with
        // Q = σTQ̂T, Y = σS_uŶT, ĉ = cT, d̂ = dS_u); [t, v; vᵀ, Q̂] ⪰ 0 with a variable t.
        let t = DMatrix::from_diagonal(&s.state);
        let su = DMatrix::from_diagonal(&s.control);
        let energy = opts.disturbance_energy.unwrap_or(0.0);
        let level_var = match limits {
            LimitLevel::AtLimits => None,
            LimitLevel::Common | LimitLevel::Alone(_) => Some(lmi.scalar()),
        };
        for (j, p) in distinct_limits(vertices).into_iter().enumerate() {
            let (c_hat, d_hat) = (&p.c * &t, &p.d * &su);
            let unit = match limits {
                LimitLevel::AtLimits | LimitLevel::Common => p.limit * (1.0 - REQUIREMENT_MARGIN),
                LimitLevel::Alone(only) if only == j => {
                    // The row's own size: t is then of the order of Q̂'s entries.
                    c_hat.amax().max(d_hat.amax()) * (sigma * energy).sqrt()
                }
                LimitLevel::Alone(_) => continue,
            };
            let factor = (sigma * energy).sqrt() / unit;
            let v = qe
                .left_mul(&(c_hat * factor))?
                .add(&ye.left_mul(&(d_hat * factor))?)?;
            let bound = match &level_var {
                Some(var) => var.expr(),
                None => MatExpr::scalar_constant(1.0),
            };
            let block =
                MatExpr::sym_block(&[vec![Some(bound), Some(v)], vec![None, Some(qe.clone())]])?;
            lmi.psd(&block)?;
        }
        Ok((
            RobustLmi {
                problem: lmi,
                q: qe,
                y: ye,
                mu,
            },
            level_var,
        ))
    }

    /// With unmeasured states, the coupling N of the structure taken from the optimum of the
    /// LMIs without it, N = Q̂_mm⁻¹Q̂_mr of its Q̂ (module docs, "Unmeasured states"): the
    /// structured problem then holds that Lyapunov matrix, and loses only the gain's
    /// unmeasured columns. Where that optimum cannot be computed, N stays the static one.
    fn couple_as_the_free_optimum(
        &mut self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        solver: &SolveOptions,
    ) -> Result<(), DesignError> {
        let Some(structure) = self.unmeasured.take() else {
            return Ok(());
        };
        let mut free = self.build(vertices, opts, HinfLevel::Any)?;
        free.problem.minimize(&free.mu().expr())?;
        let coupling = solve(&free.problem, solver)
            .ok()
            .and_then(|sol| sol.eval(&free.q).ok())
            .and_then(|q| {
                let q_mm = structure.e_m.transpose() * &q * &structure.e_m;
                let q_mr = structure.e_m.transpose() * &q * &structure.e_r;
                linalg::solve(&q_mm, &q_mr)
            })
            .filter(|c| c.iter().all(|v| v.is_finite()));
        self.unmeasured = Some(match coupling {
            Some(coupling) => Unmeasured {
                coupling,
                ..structure
            },
            None => structure,
        });
        Ok(())
    }

    /// The checks of the module docs, "Well-posedness", before any solve: every vertex can
    /// be given the decay rate by some gain, and the vertices' modes are not further apart
    /// than [`MAX_TIME_SCALE_RATIO`].
    fn check_well_posed(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
    ) -> Result<(), DesignError> {
        for (v, sp) in vertices.iter().zip(&self.scaled) {
            // In the common coordinates, so that an actuator left with a tiny part of its
            // force reaches nothing (its column is tiny against the healthy one's). With
            // unmeasured states this is a necessary condition only; the LMIs decide the rest.
            let hidden = unstabilizable_modes_in_units(sp.a(), sp.b2(), opts.decay_rate)?;
            if let Some(mode) = hidden.first() {
                let lambda = mode.eigenvalue;
                let states: Vec<String> =
                    mode.main_states().iter().map(|i| i.to_string()).collect();
                return Err(DesignError::RequirementNotMet {
                    requirement: Requirement::Stabilizable,
                    message: format!(
                        "at vertex `{}` the mode λ = {:.6e}{:+.6e}i (on states {} of the \
                         design's state vector) is {} and no actuator reaches it (to {:.0e} \
                         of the design's data): no gain gives it {}; expected a vertex whose \
                         slow modes the actuators reach (an actuator's fault effectiveness \
                         above 0, a narrower parameter box{})",
                        v.name,
                        lambda.re,
                        lambda.im,
                        states.join(", "),
                        if opts.decay_rate > 0.0 {
                            format!("slower than the decay rate {}", opts.decay_rate)
                        } else {
                            "not stable".to_string()
                        },
                        PBH_RANK_TOL,
                        if opts.decay_rate > 0.0 {
                            "the decay rate"
                        } else {
                            "stability"
                        },
                        if opts.decay_rate > 0.0 {
                            ", or a lower decay rate"
                        } else {
                            ""
                        },
                    ),
                });
            }
        }
        let (slowest, fastest) = self.time_scales(vertices)?;
        if let (Some((slow, slow_at)), Some((fast, fast_at))) = (slowest, fastest)
            && fast > MAX_TIME_SCALE_RATIO * slow
        {
            return Err(DesignError::Unsupported(format!(
                "the vertices' modes are {:.1e} times apart (|λ| = {slow:.4e} rad/s at vertex \
                 `{slow_at}`, {fast:.4e} rad/s at vertex `{fast_at}`), more than the \
                 {MAX_TIME_SCALE_RATIO:.0e} for which one Lyapunov matrix common to all is \
                 computed accurately in double precision; expected a narrower parameter box, \
                 or weights and actuator bandwidths nearer the model's own frequencies",
                fast / slow,
                slow_at = vertices[slow_at].name,
                fast_at = vertices[fast_at].name,
            )));
        }
        Ok(())
    }

    /// The slowest and the fastest |λ| of the vertices' A (common coordinates) and the
    /// vertex of each; the decay rate stands for any slower mode (it is the slowest the
    /// closed loop may have), and modes at 0 are not counted.
    fn time_scales(
        &self,
        vertices: &[Vertex],
    ) -> Result<(Option<ModeAt>, Option<ModeAt>), DesignError> {
        let mut slowest: Option<ModeAt> = None;
        let mut fastest: Option<ModeAt> = None;
        for (i, sp) in self.scaled.iter().enumerate() {
            let eig = linalg::eigenvalues(sp.a()).ok_or(DesignError::Reconstruction(format!(
                "the eigenvalues of vertex `{}`",
                vertices[i].name
            )))?;
            let largest = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
            for l in eig.iter().map(|l| l.norm()) {
                if l > 1e-12 * largest {
                    if slowest.is_none_or(|(s, _)| l < s) {
                        slowest = Some((l, i));
                    }
                    if fastest.is_none_or(|(f, _)| l > f) {
                        fastest = Some((l, i));
                    }
                }
            }
        }
        Ok((slowest, fastest))
    }

    /// `f` on the problem without the gain's structure (every state's column of the gain
    /// free, the Lyapunov matrix full): a relaxation of the structured problem.
    fn without_structure<R>(&mut self, f: impl FnOnce(&Setup) -> R) -> R {
        let structure = self.unmeasured.take();
        let result = f(self);
        self.unmeasured = structure;
        result
    }

    /// The phrase naming the common Lyapunov matrix (and its structure) of the limits' errors.
    fn common_matrix(&self, opts: &RobustOptions) -> &'static str {
        match (&self.unmeasured, opts.unmeasured_states.is_empty()) {
            (_, true) => " with one Lyapunov matrix common to every vertex",
            (Some(_), false) => {
                " with one Lyapunov matrix common to every vertex, block-diagonal between the \
                 measured and the unmeasured states"
            }
            // The relaxation: what it refuses, the structured problem refuses too.
            (None, false) => {
                " with one Lyapunov matrix common to every vertex, even for a gain that used \
                 the unmeasured states"
            }
        }
    }

    /// Whether each limit alone can be met by any gain (module docs, "Infeasible limits"):
    /// `Err` naming the first limit no gain meets, with the least peak it reaches; `Ok` when
    /// each can be met or its problem cannot be solved.
    fn check_each_limit_reachable(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        solver: &SolveOptions,
    ) -> Result<(), DesignError> {
        let energy = opts.disturbance_energy.unwrap_or(0.0);
        let (sigma, s) = (self.sigma, &self.scaling);
        for (j, p) in distinct_limits(vertices).iter().enumerate() {
            let (mut lmi, t) =
                self.build_with(vertices, opts, HinfLevel::Unbounded, LimitLevel::Alone(j))?;
            let t = t.expect("a limit level");
            lmi.problem.minimize(&t.expr())?;
            let Ok(sol) = solve(&lmi.problem, solver) else {
                continue;
            };
            let unit = (&p.c * DMatrix::from_diagonal(&s.state))
                .amax()
                .max((&p.d * DMatrix::from_diagonal(&s.control)).amax())
                * (sigma * energy).sqrt();
            let least = unit * sol.scalar(&t)?.max(0.0).sqrt();
            if least > p.limit {
                return Err(DesignError::RequirementNotMet {
                    requirement: Requirement::OutputPeak,
                    message: format!(
                        "the limit {} on `{}` cannot be met for disturbances of energy {energy:.4e} \
                         at every vertex{}{}, whatever the H∞ level: the least \
                         guaranteed peak any gain reaches is {least:.4e} (the LMIs of that \
                         limit and the energy bound alone; the common matrix is a sufficient \
                         condition); expected a limit above it, or a lower energy",
                        p.limit,
                        p.name,
                        self.common_matrix(opts),
                        opts.gain_bound
                            .map_or(String::new(), |k| format!(" and ‖K‖₂ ≤ {k:e}")),
                    ),
                });
            }
        }
        Ok(())
    }

    /// Phase 1 (module docs, "Infeasible limits"): min t with every limit's row over its L
    /// bounded by t and the dissipation inequality without the H∞ level, so the factor √t*
    /// by which the limits must be raised together for some level to meet them. `None`
    /// where the problem cannot be solved (the design's own solves then decide).
    fn limits_together(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        solver: &SolveOptions,
    ) -> Result<Option<LimitsTogether>, DesignError> {
        let (mut lmi, t) =
            self.build_with(vertices, opts, HinfLevel::Unbounded, LimitLevel::Common)?;
        let t = t.expect("a limit level");
        lmi.problem.minimize(&t.expr())?;
        Ok(match solve(&lmi.problem, solver) {
            Ok(sol) => Some(LimitsTogether {
                factor: sol.scalar(&t)?.max(0.0).sqrt(),
                status: sol.status,
            }),
            Err(_) => None,
        })
    }

    /// The error of limits phase 1 refuses with `factor` (> 1): the first limit no gain meets
    /// alone, where there is one ([`Setup::check_each_limit_reachable`]), else the factor's
    /// ([`Setup::limits_not_together`]).
    fn limits_refused(
        &self,
        factor: f64,
        vertices: &[Vertex],
        opts: &RobustOptions,
        solver: &SolveOptions,
    ) -> DesignError {
        match self.check_each_limit_reachable(vertices, opts, solver) {
            Err(alone) => alone,
            Ok(()) => self.limits_not_together(factor, vertices, opts),
        }
    }

    /// The error of limits that hold together only raised by `factor` (> 1).
    fn limits_not_together(
        &self,
        factor: f64,
        vertices: &[Vertex],
        opts: &RobustOptions,
    ) -> DesignError {
        let energy = opts.disturbance_energy.unwrap_or(0.0);
        let limits = distinct_limits(vertices);
        let (each, subject) = if limits.len() > 1 {
            ("can each be met but not together", "together they hold")
        } else {
            ("cannot be met", "it holds")
        };
        DesignError::RequirementNotMet {
            requirement: Requirement::OutputPeak,
            message: format!(
                "the output limits ({}) {each} for disturbances of energy {energy:.4e} at every \
                 vertex{}{}, whatever the H∞ level: {subject} only raised by a factor \
                 {factor:.4} (the LMIs of the limits and the energy bound alone; the common \
                 matrix is a sufficient condition); expected higher limits, or a lower energy",
                limits
                    .iter()
                    .map(|p| format!("`{}` ≤ {}", p.name, p.limit))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.common_matrix(opts),
                opts.gain_bound
                    .map_or(String::new(), |k| format!(" and ‖K‖₂ ≤ {k:e}")),
            ),
        }
    }

    /// A failure of the robust LMIs, said with what the problem is: an infeasibility
    /// certificate is the verdict that no common Lyapunov matrix exists; a solver that
    /// stalls gets the spread of the vertices' modes, the usual reason.
    fn explain(&self, e: LmiError, vertices: &[Vertex]) -> DesignError {
        let limits = vertices.iter().any(|v| !v.peaks.is_empty());
        match e {
            LmiError::Infeasible { status } => DesignError::Unsupported(format!(
                "no gain with one Lyapunov matrix common to every vertex{} meets the design's \
                 LMIs{} at any level (Clarabel's certificate: {status:?}); the common matrix \
                 is a sufficient condition: expected a narrower parameter box, fewer fault \
                 modes{}",
                // The structure's coupling is chosen, not optimized: another choice (which
                // other limits give) may be feasible (module docs, "Unmeasured states").
                if self.unmeasured.is_some() {
                    ", block-diagonal between the measured and the unmeasured states with the \
                     coupling taken from the optimum without that structure (a choice, which \
                     other limits change),"
                } else {
                    ""
                },
                if limits {
                    ", its limits with the energy bound included,"
                } else {
                    ""
                },
                if limits { " or higher limits" } else { "" },
            )),
            LmiError::SolverFailed { status, .. } => DesignError::Unsupported(format!(
                "the robust LMIs could not be solved to the solver's accuracy (Clarabel's \
                 {status:?}, with every regularization tried), though the vertices pass the \
                 design's checks of well-posedness; expected a narrower parameter box"
            )),
            LmiError::Unbounded { status } => DesignError::Unsupported(format!(
                "the robust LMIs could not be solved to the solver's accuracy (Clarabel \
                 reported {status:?} for a level that is bounded below by 0, with every \
                 regularization tried), though the vertices are within the design's limits \
                 of well-posedness; expected a narrower parameter box"
            )),
            other => other.into(),
        }
    }
    /// The gain of a solution, checked at every vertex (module docs, "Verification").
    fn verified(
        &self,
        vertices: &[Vertex],
        opts: &RobustOptions,
        lmi: &RobustLmi,
        sol: &LmiSolution,
        gamma: f64,
        point: LevelPoint,
    ) -> Result<RobustDesign, DesignError> {
        let (qhat, yhat) = (sol.eval(&lmi.q)?, sol.eval(&lmi.y)?);
        let mut k = gain_of_solution(&self.scaling, &qhat, &yhat)?;
        // Zero in exact arithmetic (Ŷ's columns are, Q̂ is block-diagonal); zero here too.
        for &i in &opts.unmeasured_states {
            k.column_mut(i).fill(0.0);
        }
        let energy = opts.disturbance_energy.unwrap_or(0.0);
        let mut checks = Vec::with_capacity(vertices.len());
        for vertex in vertices {
            let cl = vertex.plant.closed_loop(&k)?;
            let max_real = certified_max_real(cl.a())?;
            check_decay_rate(max_real, opts.decay_rate).map_err(|e| at_vertex(e, vertex))?;
            let norm = hinf_norm(&cl)?.value;
            if norm > gamma {
                return Err(DesignError::VerificationFailed {
                    gamma,
                    closed_loop: norm,
                });
            }
            let peaks = vertex
                .peaks
                .iter()
                .map(|p| {
                    let worst_peak =
                        worst_case_peak(cl.a(), vertex.plant.b1(), &(&p.c + &p.d * &k), energy)?;
                    if worst_peak > p.limit {
                        return Err(DesignError::RequirementNotMet {
                            requirement: Requirement::OutputPeak,
                            message: format!(
                                "at vertex `{}`, `{}` reaches {worst_peak:.6e} for a disturbance \
                                 of energy {energy:.4e}, above its limit {}",
                                vertex.name, p.name, p.limit
                            ),
                        });
                    }
                    Ok(PeakCheck {
                        name: p.name.clone(),
                        limit: p.limit,
                        worst_peak,
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            checks.push(VertexCheck {
                name: vertex.name.clone(),
                closed_loop_norm: norm,
                max_real,
                peaks,
            });
        }
        let gain_norm = linalg::sigma_max(&k)
            .ok_or(DesignError::Reconstruction("the SVD of K failed".into()))?;
        if let Some(kappa) = opts.gain_bound
            && gain_norm > kappa
        {
            return Err(DesignError::RequirementNotMet {
                requirement: Requirement::GainBound,
                message: format!("‖K‖₂ = {gain_norm:.6e} exceeds gain_bound = {kappa:.6e}"),
            });
        }
        Ok(RobustDesign {
            k,
            gamma,
            gamma_reached: gamma,
            gain_norm,
            vertices: checks,
            iterations: sol.iterations,
            point,
            limits_factor: None,
            limits_raised: None,
        })
    }
}

/// Q̂ and Ŷ of an LMI problem with n states and nu controls: a symmetric Q̂ and a full Ŷ, or
/// with `structure` (unmeasured states) Q̂ = GᵀQ_mG + E_rQ_rE_rᵀ and Ŷ = Y_mG with
/// G = E_mᵀ + N E_rᵀ, so that K = ŶQ̂⁻¹ is zero in the unmeasured columns (module docs,
/// "Unmeasured states"); E_m, E_r the identity's columns of the measured and unmeasured
/// states.
fn structured_variables(
    lmi: &mut LmiProblem,
    n: usize,
    nu: usize,
    structure: Option<&Unmeasured>,
) -> Result<(MatExpr, MatExpr), DesignError> {
    let Some(structure) = structure else {
        return Ok((lmi.symmetric(n).expr(), lmi.full(nu, n).expr()));
    };
    let (e_m, e_r) = (&structure.e_m, &structure.e_r);
    let g = e_m.transpose() + &structure.coupling * e_r.transpose();
    let q_m = lmi.symmetric(e_m.ncols()).expr();
    let q_r = lmi.symmetric(e_r.ncols()).expr();
    let q = q_m
        .left_mul(&g.transpose())?
        .right_mul(&g)?
        .add(&q_r.left_mul(e_r)?.right_mul(&e_r.transpose())?)?;
    let y = lmi.full(nu, e_m.ncols()).expr().right_mul(&g)?;
    Ok((q, y))
}

/// The structure of a gain that may not use some states (module docs, "Unmeasured
/// states"), in the scaled coordinates.
struct Unmeasured {
    /// The identity's columns of the measured states (n × n_m).
    e_m: DMatrix<f64>,
    /// The identity's columns of the unmeasured states (n × n_r).
    e_r: DMatrix<f64>,
    /// N (n_m × n_r): Q̂'s coupling Q̂_mr = Q̂_mm N, the unmeasured states' static estimate
    /// from the measured ones (module docs).
    coupling: DMatrix<f64>,
}

impl Unmeasured {
    /// The structure for the `unmeasured` states of the scaled plant `sp` (the first
    /// vertex): N = S(SᵀS)⁻¹ with S = −Â_mm⁻¹Â_mr the measured states' static response to the
    /// unmeasured ones, so that NᵀS = I (N = 0 where S is not defined: Â_mm singular, or SᵀS).
    fn new(sp: &GeneralizedPlant, unmeasured: &[usize]) -> Result<Unmeasured, DesignError> {
        let n = sp.nstates();
        if let Some(&i) = unmeasured.iter().find(|&&i| i >= n) {
            return Err(SystemError::IndexOutOfRange {
                what: "unmeasured state",
                index: i,
                len: n,
            }
            .into());
        }
        let measured: Vec<usize> = (0..n).filter(|i| !unmeasured.contains(i)).collect();
        let unmeasured: Vec<usize> = (0..n).filter(|i| unmeasured.contains(i)).collect();
        let select = |set: &[usize]| {
            DMatrix::from_fn(n, set.len(), |i, j| if set[j] == i { 1.0 } else { 0.0 })
        };
        let (e_m, e_r) = (select(&measured), select(&unmeasured));
        let a_mm = e_m.transpose() * sp.a() * &e_m;
        let a_mr = e_m.transpose() * sp.a() * &e_r;
        let coupling = linalg::solve(&a_mm, &(-a_mr))
            .and_then(|response| {
                let gram = response.transpose() * &response;
                linalg::solve(&gram, &DMatrix::identity(gram.nrows(), gram.nrows()))
                    .map(|inv| &response * inv)
            })
            .filter(|c| c.iter().all(|v| v.is_finite()))
            .unwrap_or_else(|| DMatrix::zeros(measured.len(), unmeasured.len()));
        Ok(Unmeasured { e_m, e_r, coupling })
    }
}

/// The plant whose entries are the largest magnitude of each entry over the vertices: the
/// scaling computed on it ([`PlantScaling::compute`] looks at magnitudes only) is one change
/// of coordinates for every vertex (one Q̂ must serve them all) that is fitted to the largest
/// data of each entry, not to the first vertex's (module docs, "Scaling").
fn envelope(vertices: &[Vertex]) -> Result<GeneralizedPlant, DesignError> {
    let largest = |of: fn(&GeneralizedPlant) -> &DMatrix<f64>| {
        let first = of(&vertices[0].plant);
        let mut m = first.abs();
        for v in &vertices[1..] {
            m.zip_apply(of(&v.plant), |e, x| *e = e.max(x.abs()));
        }
        m
    };
    Ok(GeneralizedPlant::new(
        largest(GeneralizedPlant::a),
        largest(GeneralizedPlant::b1),
        largest(GeneralizedPlant::b2),
        largest(GeneralizedPlant::c1),
        largest(GeneralizedPlant::d11),
        largest(GeneralizedPlant::d12),
    )?)
}

/// The limits of every vertex with each (c, d, L) once: its LMI involves only the common
/// Q̂ and Ŷ, so a limit that is the same at several vertices (a travel's geometry, a force)
/// is one cone, not one per vertex (module docs, "Conditioning").
fn distinct_limits(vertices: &[Vertex]) -> Vec<&PeakLimit> {
    let mut distinct: Vec<&PeakLimit> = Vec::new();
    for p in vertices.iter().flat_map(|v| &v.peaks) {
        if !distinct
            .iter()
            .any(|q| q.c == p.c && q.d == p.d && q.limit == p.limit)
        {
            distinct.push(p);
        }
    }
    distinct
}

/// The plant with actuator `actuator` delivering `effectiveness` ∈ [0, 1] times the force
/// asked for (0: failed): its column of B₂ and of D₁₂ scaled, except in `effort_rows`, the
/// performance rows that weigh the command itself (e.g. ρ·u), which the fault does not change.
pub fn actuator_fault(
    plant: &GeneralizedPlant,
    actuator: usize,
    effectiveness: f64,
    effort_rows: &[usize],
) -> Result<GeneralizedPlant, DesignError> {
    if actuator >= plant.ncontrols() {
        return Err(SystemError::IndexOutOfRange {
            what: "actuator",
            index: actuator,
            len: plant.ncontrols(),
        }
        .into());
    }
    if let Some(&row) = effort_rows.iter().find(|&&r| r >= plant.nperformance()) {
        return Err(SystemError::IndexOutOfRange {
            what: "effort row",
            index: row,
            len: plant.nperformance(),
        }
        .into());
    }
    if !(0.0..=1.0).contains(&effectiveness) {
        return Err(DesignError::InvalidOption(
            "an actuator's effectiveness is in [0, 1]",
        ));
    }
    let mut b2 = plant.b2().clone();
    b2.column_mut(actuator).scale_mut(effectiveness);
    let mut d12 = plant.d12().clone();
    for row in 0..plant.nperformance() {
        if !effort_rows.contains(&row) {
            d12[(row, actuator)] *= effectiveness;
        }
    }
    Ok(GeneralizedPlant::new(
        plant.a().clone(),
        plant.b1().clone(),
        b2,
        plant.c1().clone(),
        plant.d11().clone(),
        d12,
    )?)
}

/// The fault modes of `may_fail` (actuator indices) with at most `at_once` failed together,
/// each as the sorted list of the failed actuators, the healthy mode (none failed) first, then
/// by number failed and lexicographically: C(m, 0) + … + C(m, at_once) modes.
pub fn fault_modes(may_fail: &[usize], at_once: usize) -> Vec<Vec<usize>> {
    let mut actuators = may_fail.to_vec();
    actuators.sort_unstable();
    actuators.dedup();
    let mut modes = vec![Vec::new()];
    for size in 1..=at_once.min(actuators.len()) {
        // Combinations of `size` by index vectors in lexicographic order.
        let mut idx: Vec<usize> = (0..size).collect();
        loop {
            modes.push(idx.iter().map(|&i| actuators[i]).collect());
            // The rightmost index that can still move.
            let Some(k) = (0..size)
                .rev()
                .find(|&k| idx[k] < actuators.len() - size + k)
            else {
                break;
            };
            idx[k] += 1;
            for j in k + 1..size {
                idx[j] = idx[j - 1] + 1;
            }
        }
    }
    modes
}

/// A decay-rate error said at the vertex where it happened.
fn at_vertex(e: DesignError, vertex: &Vertex) -> DesignError {
    match e {
        DesignError::RequirementNotMet {
            requirement,
            message,
        } => DesignError::RequirementNotMet {
            requirement,
            message: format!("at vertex `{}`, {message}", vertex.name),
        },
        other => other,
    }
}

/// sup |c̄ x(t)| over every input of energy ∫wᵀw ≤ E for ẋ = A_cl x + B₁w, x(0) = 0, A_cl
/// Hurwitz: √(E · c̄ W c̄ᵀ) with W the controllability Gramian (A_cl W + W A_clᵀ + B₁B₁ᵀ = 0).
/// The supremum is approached by w(t) = B₁ᵀe^{A_clᵀ(T−t)}c̄ᵀ (scaled to energy E) as T → ∞.
pub fn worst_case_peak(
    a_cl: &DMatrix<f64>,
    b1: &DMatrix<f64>,
    c_bar: &DMatrix<f64>,
    energy: f64,
) -> Result<f64, DesignError> {
    let gramian = lyapunov(&a_cl.transpose(), &(b1 * b1.transpose()))
        .map_err(|e| DesignError::Reconstruction(format!("controllability Gramian: {e}")))?;
    let value = (c_bar * gramian * c_bar.transpose())[(0, 0)];
    Ok((energy * value.max(0.0)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::hinf_norm::max_real_eigenvalue;
    use crate::control::riccati::{GammaIterationOptions, hinf_state_feedback_optimal};

    fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    /// The quarter car of the tests with sprung mass `ms`, z = [z̈_s; ρu] (ρ = 1e-3); the
    /// outputs limited below are the suspension travel x₁ and the force u.
    fn quarter_car(ms: f64) -> GeneralizedPlant {
        crate::control::test_support::quarter_car(ms, 1e-3)
    }

    fn vertex(name: &str, plant: GeneralizedPlant, peaks: Vec<PeakLimit>) -> Vertex {
        Vertex {
            name: name.into(),
            plant,
            peaks,
        }
    }

    fn travel(limit: f64) -> PeakLimit {
        PeakLimit {
            name: "travel".into(),
            c: mat(1, 4, &[1.0, 0.0, 0.0, 0.0]),
            d: mat(1, 1, &[0.0]),
            limit,
        }
    }

    fn force(limit: f64) -> PeakLimit {
        PeakLimit {
            name: "force".into(),
            c: mat(1, 4, &[0.0; 4]),
            d: mat(1, 1, &[1.0]),
            limit,
        }
    }

    fn riccati_optimum(plant: &GeneralizedPlant) -> f64 {
        hinf_state_feedback_optimal(
            plant,
            &GammaIterationOptions {
                rel_tol: 1e-9,
                ..GammaIterationOptions::default()
            },
        )
        .unwrap()
        .gamma_optimal
    }

    /// With one vertex and no limits the design is the ordinary one: γ* is the Riccati
    /// optimum (to the solver's accuracy on this flat optimum), γ the back-off above it.
    #[test]
    fn one_vertex_without_limits_is_the_optimal_state_feedback() {
        let plant = quarter_car(300.0);
        let optimum = riccati_optimum(&plant);
        let d = robust_state_feedback(
            &[vertex("nominal", plant, vec![])],
            &RobustOptions::default(),
        )
        .unwrap();
        assert!(
            (d.gamma_reached - optimum).abs() <= 2e-3 * optimum,
            "{} against {optimum}",
            d.gamma_reached
        );
        assert!((d.gamma - 1.01 * d.gamma_reached).abs() <= 1e-12 * d.gamma);
        assert!(d.vertices[0].closed_loop_norm <= d.gamma);
    }

    /// A common gain for an empty and a loaded car: it cannot beat the harder vertex's own
    /// optimum, and every vertex keeps the level; the verification is at every vertex.
    #[test]
    fn a_common_gain_serves_every_vertex() {
        let (empty, loaded) = (quarter_car(250.0), quarter_car(400.0));
        let worst_alone = riccati_optimum(&empty).max(riccati_optimum(&loaded));
        let d = robust_state_feedback(
            &[
                vertex("empty", empty.clone(), vec![]),
                vertex("loaded", loaded.clone(), vec![]),
            ],
            &RobustOptions {
                decay_rate: 0.5,
                ..RobustOptions::default()
            },
        )
        .unwrap();
        assert!(d.gamma_reached >= worst_alone * (1.0 - 1e-3));
        for (check, plant) in d.vertices.iter().zip([&empty, &loaded]) {
            let cl = plant.closed_loop(&d.k).unwrap();
            let norm = hinf_norm(&cl).unwrap().value;
            assert!(norm <= d.gamma, "{}: {norm} > {}", check.name, d.gamma);
            assert!(check.max_real < -0.5);
        }
        // Between the vertices (the data are affine in 1/m_s, so the hull is the segment of
        // 1/m_s) the same gain holds as well.
        for ms in [280.0, 320.0, 360.0] {
            let cl = quarter_car(ms).closed_loop(&d.k).unwrap();
            assert!(hinf_norm(&cl).unwrap().value <= d.gamma, "m_s = {ms}");
        }
    }

    /// A failed-in-part actuator is a vertex of its own: the gain stays stabilizing with
    /// half the force.
    #[test]
    fn a_fault_mode_is_a_vertex() {
        let d = robust_state_feedback(
            &[
                vertex("healthy", quarter_car(300.0), vec![]),
                vertex(
                    "half force",
                    actuator_fault(&quarter_car(300.0), 0, 0.5, &[1]).unwrap(),
                    vec![],
                ),
            ],
            &RobustOptions::default(),
        )
        .unwrap();
        assert_eq!(d.vertices.len(), 2);
        assert!(d.vertices.iter().all(|v| v.closed_loop_norm <= d.gamma));
    }

    /// Limits on travel and force that the unconstrained design violates: the constrained
    /// design meets them (by the exact worst-case peak, not the LMI's bound), at a higher γ.
    #[test]
    fn hard_limits_are_met_and_cost_performance() {
        let plant = quarter_car(300.0);
        let energy = 1e-2; // ∫ż_r² dt in m²/s
        let free = robust_state_feedback(
            &[vertex("nominal", plant.clone(), vec![])],
            &RobustOptions::default(),
        )
        .unwrap();
        let cl = plant.closed_loop(&free.k).unwrap();
        let peak = |c: &DMatrix<f64>, d: &DMatrix<f64>| {
            worst_case_peak(cl.a(), plant.b1(), &(c + d * &free.k), energy).unwrap()
        };
        let free_travel = peak(&travel(1.0).c, &travel(1.0).d);
        let free_force = peak(&force(1.0).c, &force(1.0).d);
        // (Tighter pairs, e.g. 0.6 and 1.5 times, need γ an order of magnitude above the
        // open-loop norm, where the minimizing solve ends in `InsufficientProgress`.)
        let (travel_limit, force_limit) = (0.8 * free_travel, 2.0 * free_force);
        let limited = robust_state_feedback(
            &[vertex(
                "nominal",
                plant.clone(),
                vec![travel(travel_limit), force(force_limit)],
            )],
            &RobustOptions {
                disturbance_energy: Some(energy),
                ..RobustOptions::default()
            },
        )
        .unwrap();
        let peaks = &limited.vertices[0].peaks;
        assert!(peaks[0].worst_peak <= travel_limit, "{peaks:?}");
        assert!(peaks[1].worst_peak <= force_limit, "{peaks:?}");
        assert!(limited.gamma_reached > free.gamma_reached * (1.0 + 1e-3));
        // The peaks reported are the plant's: recomputed from the gain.
        let cl = plant.closed_loop(&limited.k).unwrap();
        let recomputed = worst_case_peak(
            cl.a(),
            plant.b1(),
            &(&travel(1.0).c + &travel(1.0).d * &limited.k),
            energy,
        )
        .unwrap();
        assert!((recomputed - peaks[0].worst_peak).abs() <= 1e-9 * recomputed);
    }

    /// A travel limit no gain can meet for that energy is said to be one, whatever γ.
    #[test]
    fn impossible_limits_are_infeasible() {
        let e = robust_state_feedback(
            &[vertex("nominal", quarter_car(300.0), vec![travel(1e-9)])],
            &RobustOptions {
                disturbance_energy: Some(1.0),
                ..RobustOptions::default()
            },
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                DesignError::RequirementNotMet {
                    requirement: Requirement::OutputPeak,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn bad_designs_are_errors() {
        let plant = quarter_car(300.0);
        assert!(robust_state_feedback(&[], &RobustOptions::default()).is_err());
        // Limits without an energy bound.
        assert!(matches!(
            robust_state_feedback(
                &[vertex("v", plant.clone(), vec![travel(0.1)])],
                &RobustOptions::default()
            ),
            Err(DesignError::InvalidOption(_))
        ));
        // A limit of the wrong shape, and a negative one.
        let mut wrong = travel(0.1);
        wrong.c = mat(1, 3, &[1.0, 0.0, 0.0]);
        let opts = RobustOptions {
            disturbance_energy: Some(1.0),
            ..RobustOptions::default()
        };
        for p in [wrong, travel(-1.0)] {
            assert!(matches!(
                robust_state_feedback(&[vertex("v", plant.clone(), vec![p])], &opts),
                Err(DesignError::Unsupported(_))
            ));
        }
    }

    /// The worst-case peak against the input that attains it: w(t) = B₁ᵀe^{A_clᵀ(T−t)}c̄ᵀ
    /// over a long horizon T, scaled to energy E, simulated (exact discretization of the
    /// first-order hold is not needed: the integral is evaluated by the Gramian's own
    /// definition on a fine grid), reaches the formula's value; random inputs of the same
    /// energy stay below it.
    #[test]
    fn worst_case_peak_is_attained_and_not_exceeded() {
        let a = mat(2, 2, &[0.0, 1.0, -4.0, -0.8]);
        let b = mat(2, 1, &[0.0, 1.0]);
        let c = mat(1, 2, &[1.0, 0.0]);
        let energy = 2.0;
        let bound = worst_case_peak(&a, &b, &c, energy).unwrap();
        // z(T) = ∫₀ᵀ c e^{A(T−t)} B w(t) dt; with h(s) = c e^{As}B the worst input is
        // w(t) ∝ h(T − t) and z(T) = √E ‖h‖_{L²(0,T)}.
        let (dt, steps) = (1e-3, 40_000);
        let step = linalg::exp(&(a.clone() * dt)).unwrap();
        let mut x = b.clone();
        let mut h = Vec::with_capacity(steps);
        for _ in 0..steps {
            h.push((&c * &x)[(0, 0)]);
            x = &step * x;
        }
        let l2: f64 = (h.iter().map(|v| v * v).sum::<f64>() * dt).sqrt();
        let attained = energy.sqrt() * l2;
        assert!(
            (attained - bound).abs() <= 2e-3 * bound,
            "{attained} vs {bound}"
        );
        // Random inputs of energy E: z(T) = Σ h(T − t) w(t) dt by the same kernel.
        let mut rng = crate::control::test_support::lcg(7);
        for _ in 0..20 {
            let w: Vec<f64> = (0..steps).map(|_| rng()).collect();
            let scale = (energy / (w.iter().map(|v| v * v).sum::<f64>() * dt)).sqrt();
            let z: f64 = h
                .iter()
                .rev()
                .zip(&w)
                .map(|(hv, wv)| hv * wv * scale * dt)
                .sum();
            assert!(z.abs() <= bound * (1.0 + 1e-9));
        }
    }

    /// A limit that is the same at every vertex (a travel's geometry, a force) is one cone of
    /// the LMI problem, not one per vertex: the 8-DOF car's eight limits at 20 vertices would
    /// be 160 cones of size 25, more memory than 4 GB.
    #[test]
    fn a_limit_shared_by_vertices_is_one_cone() {
        let vertices: Vec<Vertex> = [250.0, 300.0, 400.0]
            .iter()
            .map(|&ms| vertex("v", quarter_car(ms), vec![travel(0.1), force(3e3)]))
            .collect();
        assert_eq!(distinct_limits(&vertices).len(), 2);
        let mut other = vertices.clone();
        other[2].peaks[0].limit = 0.2;
        assert_eq!(distinct_limits(&other).len(), 3);
        let opts = RobustOptions {
            disturbance_energy: Some(1e-3),
            ..RobustOptions::default()
        };
        let cones = |v: &[Vertex]| {
            let setup = Setup::new(v, &opts).unwrap();
            let mut lmi = setup.build(v, &opts, HinfLevel::Any).unwrap();
            // The index the next constraint gets: the number of constraints so far.
            lmi.problem.nonneg(&lmi.mu().expr()).unwrap()
        };
        // One cone per vertex, Q̂ ≻ 0, and one per distinct limit.
        assert_eq!(cones(&vertices), 3 + 1 + 2);
        assert_eq!(cones(&other), 3 + 1 + 3);
    }

    /// The spec's gain bound holds on the robust gain too, at a cost in γ; a bound that is not
    /// positive and finite is refused.
    #[test]
    fn the_gain_bound_is_kept() {
        let vertices = vec![
            vertex("empty", quarter_car(250.0), vec![]),
            vertex("loaded", quarter_car(400.0), vec![]),
        ];
        let free = robust_state_feedback(&vertices, &RobustOptions::default()).unwrap();
        let kappa = 0.5 * free.gain_norm;
        let bounded = robust_state_feedback(
            &vertices,
            &RobustOptions {
                gain_bound: Some(kappa),
                ..RobustOptions::default()
            },
        )
        .unwrap();
        assert!(
            bounded.gain_norm <= kappa,
            "{} > {kappa}",
            bounded.gain_norm
        );
        assert!(bounded.gamma_reached >= free.gamma_reached * (1.0 - 1e-3));
        for bad in [0.0, -1.0, f64::INFINITY] {
            assert!(matches!(
                robust_state_feedback(
                    &vertices,
                    &RobustOptions {
                        gain_bound: Some(bad),
                        ..RobustOptions::default()
                    }
                ),
                Err(DesignError::InvalidOption(_))
            ));
        }
    }

    /// The gain bound in any unit of the force: the quarter car with its force in N and in mN
    /// (B₂ and D₁₂ divided by 1000, so K and κ 1000 times larger) is one design. Weighted as
    /// the nominal designs weigh it, the bound's second LMI in mN has q's coefficients 10⁻⁶
    /// times smaller and its content below the solver's residuals: every point at every level
    /// broke the bound (‖K‖₂ = 5.2e6 against κ = 3.1e6). Balanced, both units take the
    /// least-effort point, keep ‖K‖₂ ≤ κ on the gain itself and each vertex's norm ≤ γ by
    /// `hinf_norm`, and agree to 1e-3 (the two problems differ by 1000/1024 in their scaled
    /// data, so the solver's paths differ; measured 6e-5 in γ).
    #[test]
    fn the_gain_bound_holds_whatever_the_unit_of_the_force() {
        let in_unit = |ms: f64, unit: f64| {
            crate::control::test_support::with_force_in(&quarter_car(ms), unit)
        };
        let vertices = |unit: f64| {
            vec![
                vertex("empty", in_unit(250.0, unit), vec![]),
                vertex("loaded", in_unit(400.0, unit), vec![]),
            ]
        };
        let free = robust_state_feedback(&vertices(1.0), &RobustOptions::default()).unwrap();
        let kappa = 0.5 * free.gain_norm;
        let designs: Vec<_> = [1.0, 1e3]
            .into_iter()
            .map(|unit| {
                let d = robust_state_feedback(
                    &vertices(unit),
                    &RobustOptions {
                        gain_bound: Some(unit * kappa),
                        ..RobustOptions::default()
                    },
                )
                .unwrap();
                assert_eq!(d.point, LevelPoint::LeastEffort, "force in {unit} N");
                let gain = linalg::sigma_max(&d.k).unwrap();
                assert!(gain <= unit * kappa, "{gain:e} > {:e}", unit * kappa);
                for v in vertices(unit) {
                    let norm = hinf_norm(&v.plant.closed_loop(&d.k).unwrap())
                        .unwrap()
                        .value;
                    assert!(norm <= d.gamma, "{}: {norm} > {}", v.name, d.gamma);
                }
                d
            })
            .collect();
        let (newton, milli) = (&designs[0], &designs[1]);
        assert!((milli.gamma - newton.gamma).abs() <= 1e-3 * newton.gamma);
        let k_in_newton = &milli.k / 1e3;
        assert!(
            (&k_in_newton - &newton.k).norm() <= 1e-3 * newton.k.norm(),
            "{k_in_newton} against {}",
            newton.k
        );
    }

    /// An actuator left with 1e-12 of its force at a vertex whose passive modes are slower
    /// than the decay rate: no gain of sensible size moves them, which is said before any
    /// solve, naming the vertex (Clarabel ends such corpus cases in `NumericalError`,
    /// `DualInfeasible` or `AlmostPrimalInfeasible`).
    #[test]
    fn a_vertex_no_actuator_can_stabilize_is_said_to_be_one() {
        let plant = quarter_car(300.0);
        let slowest = max_real_eigenvalue(plant.a()).unwrap();
        let vertices = vec![
            vertex("healthy", plant.clone(), vec![]),
            vertex(
                "nearly failed",
                actuator_fault(&plant, 0, 1e-12, &[1]).unwrap(),
                vec![],
            ),
        ];
        let opts = RobustOptions {
            decay_rate: -slowest * 2.0,
            ..RobustOptions::default()
        };
        let e = robust_state_feedback(&vertices, &opts).unwrap_err();
        assert!(
            matches!(
                &e,
                DesignError::RequirementNotMet {
                    requirement: Requirement::Stabilizable,
                    message,
                } if message.contains("`nearly failed`")
            ),
            "{e}"
        );
        // Below the passive decay rate the same vertices are a design.
        let d = robust_state_feedback(
            &vertices,
            &RobustOptions {
                decay_rate: -slowest * 0.5,
                ..RobustOptions::default()
            },
        )
        .unwrap();
        assert!(d.vertices.iter().all(|v| v.max_real < slowest * 0.5));
    }

    /// Vertices whose modes are further apart than one Lyapunov matrix resolves (an
    /// oscillator at 1 rad/s beside one at 1e5 rad/s, each fully actuated) are refused before
    /// any solve, with both vertices named; 1e3 apart they are a design.
    #[test]
    fn vertices_too_far_apart_in_time_are_refused() {
        // ẍ + s ẋ + s² x = w + u, z = [x; 0.1 u]: |λ| = s.
        let oscillator = |s: f64| {
            GeneralizedPlant::without_feedthrough(
                mat(2, 2, &[0.0, 1.0, -s * s, -s]),
                mat(2, 1, &[0.0, 1.0]),
                mat(2, 1, &[0.0, 1.0]),
                mat(2, 2, &[1.0, 0.0, 0.0, 0.0]),
                mat(2, 1, &[0.0, 0.1]),
            )
            .unwrap()
        };
        let near = robust_state_feedback(
            &[
                vertex("slow", oscillator(1.0), vec![]),
                vertex("fast", oscillator(1e3), vec![]),
            ],
            &RobustOptions::default(),
        );
        assert!(near.is_ok(), "{near:?}");
        let e = robust_state_feedback(
            &[
                vertex("light", oscillator(1e5), vec![]),
                vertex("heavy", oscillator(1.0), vec![]),
            ],
            &RobustOptions::default(),
        )
        .unwrap_err();
        let DesignError::Unsupported(message) = &e else {
            panic!("{e}");
        };
        assert!(
            message.contains("`light`") && message.contains("`heavy`"),
            "{message}"
        );
    }

    /// A limit nine orders of magnitude below reach (Clarabel stopped at its first iteration
    /// on its coefficients) is decided alone: the error says the least peak a gain reaches,
    /// and that peak is a limit the design then meets.
    #[test]
    fn an_unreachable_limit_says_the_least_peak_and_that_peak_is_reachable() {
        let plant = quarter_car(300.0);
        let opts = RobustOptions {
            disturbance_energy: Some(1e-2),
            ..RobustOptions::default()
        };
        let e = robust_state_feedback(&[vertex("v", plant.clone(), vec![travel(1e-9)])], &opts)
            .unwrap_err();
        let DesignError::RequirementNotMet { message, .. } = &e else {
            panic!("{e}");
        };
        let least: f64 = message
            .split("reaches is ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{message}"));
        assert!(least > 1e-6, "{message}");
        let d = robust_state_feedback(&[vertex("v", plant, vec![travel(1.05 * least)])], &opts)
            .unwrap();
        assert!(d.vertices[0].peaks[0].worst_peak <= 1.05 * least);
    }

    /// Phase 1's factor is where the limits become feasible together: raised by a little
    /// more, a verified design keeps them; by a little less, phase 1 still refuses them, with
    /// the factor that scales exactly as the limits do (the rows are over L). Each limit
    /// alone is within reach here, so the error is the factor's.
    #[test]
    fn the_limits_together_hold_from_phase_ones_factor_on() {
        let plant = quarter_car(300.0);
        let energy = 1e-2;
        let opts = RobustOptions {
            disturbance_energy: Some(energy),
            ..RobustOptions::default()
        };
        // Half the worst-case travel and force of the design without limits: each alone is
        // reachable, together they are not.
        let (travel_limit, force_limit) = (0.5 * 0.031715, 0.5 * 349.78);
        let design = |scale: f64| {
            robust_state_feedback(
                &[vertex(
                    "v",
                    plant.clone(),
                    vec![travel(scale * travel_limit), force(scale * force_limit)],
                )],
                &opts,
            )
        };
        let factor = factor_of(&design(1.0).unwrap_err());
        assert!(factor > DECIDED_FACTOR, "{factor}");
        let below = factor_of(&design(0.95 * factor).unwrap_err());
        assert!((below - 1.0 / 0.95).abs() < 1e-3, "{below}");
        let scale = 1.05 * factor;
        let d = design(scale).unwrap();
        let cl = plant.closed_loop(&d.k).unwrap();
        for (limit, row) in [
            (scale * travel_limit, travel(1.0)),
            (scale * force_limit, force(1.0)),
        ] {
            let peak =
                worst_case_peak(cl.a(), plant.b1(), &(&row.c + &row.d * &d.k), energy).unwrap();
            assert!(peak <= limit, "{} {peak} > {limit}", row.name);
        }
    }

    /// The message of an output-peak error (a limit's verdict); a panic for any other.
    fn output_peak_message(e: &DesignError) -> &str {
        match e {
            DesignError::RequirementNotMet {
                requirement: Requirement::OutputPeak,
                message,
            } => message,
            other => panic!("{other}"),
        }
    }

    /// The factor of a "together they hold only raised by a factor F" error.
    fn factor_of(e: &DesignError) -> f64 {
        let DesignError::RequirementNotMet { message, .. } = e else {
            panic!("{e}");
        };
        message
            .split("only raised by a factor ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.trim_end_matches(',').parse().ok())
            .unwrap_or_else(|| panic!("{message}"))
    }

    /// Limits that one Lyapunov matrix proves together only raised by 10 % on the empty and
    /// the loaded quarter car: refused with the common proof; with limits per vertex the
    /// gain designed at the raised limits keeps the declared ones at each vertex, checked
    /// here on each closed loop's own Gramian, and the design says by how much it raised them.
    #[test]
    fn limits_per_vertex_give_a_gain_where_the_common_matrix_cannot() {
        let energy = 1e-2;
        let with_limits = |travel_limit: f64, force_limit: f64| -> Vec<Vertex> {
            [250.0, 400.0]
                .iter()
                .map(|&ms| {
                    vertex(
                        &format!("m_s = {ms}"),
                        quarter_car(ms),
                        vec![travel(travel_limit), force(force_limit)],
                    )
                })
                .collect()
        };
        let opts = |limits_proof| RobustOptions {
            disturbance_energy: Some(energy),
            limits_proof,
            ..RobustOptions::default()
        };
        let common = opts(LimitsProof::CommonLyapunov);
        let per_vertex = opts(LimitsProof::PerVertex);
        let base =
            factor_of(&robust_state_feedback(&with_limits(0.03, 150.0), &common).unwrap_err());
        let (travel_limit, force_limit) = (0.03 * base / 1.1, 150.0 * base / 1.1);
        let vertices = with_limits(travel_limit, force_limit);
        let factor = factor_of(&robust_state_feedback(&vertices, &common).unwrap_err());
        assert!((factor - 1.1).abs() < 1e-3, "{factor}");
        let d = robust_state_feedback(&vertices, &per_vertex).unwrap();
        let raised = d.limits_raised.expect("raised limits");
        assert!((raised - factor * RAISE_MARGIN).abs() < 1e-3, "{raised}");
        assert!((d.limits_factor.unwrap() - factor).abs() < 1e-3);
        for v in &vertices {
            let cl = v.plant.closed_loop(&d.k).unwrap();
            assert!(hinf_norm(&cl).unwrap().value <= d.gamma);
            for (limit, row) in [(travel_limit, travel(1.0)), (force_limit, force(1.0))] {
                let peak = worst_case_peak(cl.a(), v.plant.b1(), &(&row.c + &row.d * &d.k), energy)
                    .unwrap();
                assert!(
                    peak <= limit,
                    "{} at {}: {peak} > {limit}",
                    row.name,
                    v.name
                );
            }
        }
        // Limits the common matrix proves need no raise: the stronger proof is kept.
        let roomy = robust_state_feedback(&with_limits(0.1, 1e3), &per_vertex).unwrap();
        assert_eq!(roomy.limits_raised, None);
        assert!(roomy.limits_factor.unwrap() < 1.0);
    }

    /// On one vertex phase 1 is exact (for a fixed gain the least Q is its Gramian, which
    /// serves every limit), so limits it refuses no gain keeps: limits per vertex end in an
    /// error that names the declared limit missed and the raise that was tried.
    #[test]
    fn limits_per_vertex_cannot_help_one_vertex() {
        let vertices = [vertex(
            "v",
            quarter_car(300.0),
            vec![travel(0.5 * 0.031715), force(0.5 * 349.78)],
        )];
        let e = robust_state_feedback(
            &vertices,
            &RobustOptions {
                disturbance_energy: Some(1e-2),
                limits_proof: LimitsProof::PerVertex,
                ..RobustOptions::default()
            },
        )
        .unwrap_err();
        let message = output_peak_message(&e);
        assert!(message.contains("at vertex `v`"), "{message}");
        assert!(message.contains("(limits per vertex)"), "{message}");
        assert!(factor_of(&e) > DECIDED_FACTOR, "{message}");
    }

    /// Without a gain bound the controller is the least-effort point at the backed-off
    /// level: the gain stays of the order the level needs. The feasibility point alone
    /// reached ‖K‖₂ = 1.8e8 on the quarter car with the velocity road; here the quarter car
    /// with a 1 % back-off gives a gain within 10⁵, and re-solving gives the same gain.
    #[test]
    fn the_backed_off_gain_is_the_least_effort_one() {
        let vertices = vec![
            vertex("empty", quarter_car(250.0), vec![]),
            vertex("loaded", quarter_car(400.0), vec![]),
        ];
        let d = robust_state_feedback(&vertices, &RobustOptions::default()).unwrap();
        assert!(d.gain_norm < 1e5, "{}", d.gain_norm);
        let again = robust_state_feedback(&vertices, &RobustOptions::default()).unwrap();
        assert_eq!(d.k, again.k);
    }

    /// A first-order actuator's force state is driven by the command alone, so
    /// Parlett–Reinsch leaves it unscaled (T = 1, the command S_u = T/ω); the robust
    /// design's scaling fits it to its force's effect on the car and gives the command the
    /// force's scale, and the least-effort problem then solves: the controller is its point,
    /// the same on a second solve, with the faulty vertex of the spec's failing case.
    #[test]
    fn an_actuator_state_is_scaled_as_its_force_and_the_least_effort_point_solves() {
        let omega = 300.0;
        let with_actuator = |p: GeneralizedPlant| {
            crate::control::weighting::actuator_bandwidth(&p, 0, omega, 1e-3).unwrap()
        };
        let vertices = vec![
            vertex("empty", with_actuator(quarter_car(250.0)), vec![]),
            vertex("loaded", with_actuator(quarter_car(400.0)), vec![]),
            vertex(
                "loaded, half force",
                with_actuator(actuator_fault(&quarter_car(400.0), 0, 0.5, &[1]).unwrap()),
                vec![],
            ),
        ];
        let opts = RobustOptions {
            decay_rate: 0.5,
            ..RobustOptions::default()
        };
        let plain = PlantScaling::compute(&envelope(&vertices).unwrap());
        assert_eq!(plain.state[4], 1.0);
        assert_eq!(plain.control[0], 2f64.powi(-(omega.log2().round() as i32)));
        let setup = Setup::new(&vertices, &opts).unwrap();
        let fitted = &setup.scaling;
        assert_eq!(fitted.control[0], fitted.state[4]);
        // The force's largest entry in the car's scaled rows is of order one.
        let column = (0..4)
            .map(|k| (vertices[0].plant.a()[(k, 4)] * fitted.state[4] / fitted.state[k]).abs())
            .fold(0.0, f64::max);
        assert!((0.5..=2.0).contains(&column), "{column}");
        // The car's own states keep their balancing.
        assert_eq!(fitted.state.rows(0, 4), plain.state.rows(0, 4));
        let d = robust_state_feedback(&vertices, &opts).unwrap();
        assert_eq!(d.point, LevelPoint::LeastEffort);
        let again = robust_state_feedback(&vertices, &opts).unwrap();
        assert_eq!(d.k, again.k);
    }

    /// With the road state unmeasured the gain's column of it is exactly zero, and the
    /// design is verified like any other: a road filter ż_r = −a z_r + w in front of the
    /// quarter car's road input.
    #[test]
    fn an_unmeasured_state_gets_no_gain() {
        let with_road = quarter_car_on_a_velocity_road;
        let vertices = vec![
            vertex("empty", with_road(250.0), vec![]),
            vertex("loaded", with_road(400.0), vec![]),
        ];
        let opts = RobustOptions {
            unmeasured_states: vec![4],
            decay_rate: 0.1,
            ..RobustOptions::default()
        };
        let d = robust_state_feedback(&vertices, &opts).unwrap();
        assert_eq!(d.k[(0, 4)], 0.0);
        for v in &vertices {
            let cl = v.plant.closed_loop(&d.k).unwrap();
            assert!(hinf_norm(&cl).unwrap().value <= d.gamma);
            assert!(max_real_eigenvalue(cl.a()).unwrap() < -0.1);
        }
        // The free design may use the road state and does no worse.
        let free = robust_state_feedback(
            &vertices,
            &RobustOptions {
                decay_rate: 0.1,
                ..RobustOptions::default()
            },
        )
        .unwrap();
        assert!(free.gamma_reached <= d.gamma_reached * (1.0 + 1e-3));
        assert!(
            robust_state_feedback(
                &vertices,
                &RobustOptions {
                    unmeasured_states: vec![5],
                    ..RobustOptions::default()
                }
            )
            .is_err()
        );
    }

    /// The quarter car of the tests driven through a first-order road filter
    /// ż_r = −0.6 z_r + w (state 4, which no sensor measures), as `road = "velocity"` builds.
    fn quarter_car_on_a_velocity_road(ms: f64) -> GeneralizedPlant {
        let p = quarter_car(ms);
        let a = 0.6;
        let mut aug_a = DMatrix::zeros(5, 5);
        aug_a.view_mut((0, 0), (4, 4)).copy_from(p.a());
        aug_a.view_mut((0, 4), (4, 1)).copy_from(p.b1());
        aug_a[(4, 4)] = -a;
        let mut b1 = DMatrix::zeros(5, 1);
        b1[(4, 0)] = 1.0;
        GeneralizedPlant::new(
            aug_a,
            b1,
            p.b2().clone().insert_row(4, 0.0),
            p.c1().clone().insert_column(4, 0.0),
            DMatrix::zeros(p.nperformance(), 1),
            p.d12().clone(),
        )
        .unwrap()
    }

    /// With unmeasured states, limits that no gain keeps even when it may use every state
    /// are refused by the relaxation's phase 1, before the structured problem's coupling is
    /// solved for: the error names the relaxation.
    #[test]
    fn limits_the_free_gain_cannot_keep_are_refused_before_the_coupling() {
        let limited = |ms: f64| {
            let mut travel = travel(1e-3);
            travel.c = travel.c.insert_column(4, 0.0);
            let mut force = force(1.0);
            force.c = force.c.insert_column(4, 0.0);
            vertex(
                &format!("m_s = {ms}"),
                quarter_car_on_a_velocity_road(ms),
                vec![travel, force],
            )
        };
        let e = robust_state_feedback(
            &[limited(250.0), limited(400.0)],
            &RobustOptions {
                disturbance_energy: Some(1e-2),
                unmeasured_states: vec![4],
                ..RobustOptions::default()
            },
        )
        .unwrap_err();
        let message = output_peak_message(&e);
        assert!(
            message.contains("even for a gain that used the unmeasured states"),
            "{message}"
        );
    }

    #[test]
    fn a_point_that_misses_a_promise_leaves_the_next_point_to_try() {
        for requirement in [
            Requirement::GainBound,
            Requirement::DecayRate,
            Requirement::OutputPeak,
        ] {
            let missed = DesignError::RequirementNotMet {
                requirement,
                message: String::new(),
            };
            assert!(another_point_may_verify(&missed), "{requirement:?}");
        }
        assert!(another_point_may_verify(&DesignError::VerificationFailed {
            gamma: 1.0,
            closed_loop: 2.0,
        }));
        assert!(!another_point_may_verify(&DesignError::Reconstruction(
            "the SVD of K failed".into()
        )));
    }

    #[test]
    fn fault_modes_are_every_combination_up_to_the_number_at_once() {
        assert_eq!(fault_modes(&[], 2), vec![Vec::<usize>::new()]);
        assert_eq!(
            fault_modes(&[3, 1, 2, 1], 2),
            vec![
                vec![],
                vec![1],
                vec![2],
                vec![3],
                vec![1, 2],
                vec![1, 3],
                vec![2, 3]
            ]
        );
        assert_eq!(fault_modes(&[0, 1, 2, 3], 4).len(), 16);
        assert_eq!(fault_modes(&[0, 1, 2, 3], 1).len(), 5);
    }

    /// Two masses side by side, each with its actuator: one gain keeps both H∞ and stability
    /// with either actuator failed; the failed actuator's effort row is unchanged.
    #[test]
    fn a_gain_that_survives_any_one_actuator_failing() {
        let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        // x = [p₁, v₁, p₂, v₂], coupled by a spring; w pushes mass 1; z = [p₁; p₂; ρu₁; ρu₂].
        let (k, c, kc, rho) = (4.0, 0.2, 1.0, 0.1);
        let plant = GeneralizedPlant::without_feedthrough(
            m(
                4,
                4,
                &[
                    0.0,
                    1.0,
                    0.0,
                    0.0, //
                    -k - kc,
                    -c,
                    kc,
                    0.0, //
                    0.0,
                    0.0,
                    0.0,
                    1.0, //
                    kc,
                    0.0,
                    -k - kc,
                    -c,
                ],
            ),
            m(4, 1, &[0.0, 1.0, 0.0, 0.0]),
            m(4, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            m(
                4,
                4,
                &[
                    1.0, 0.0, 0.0, 0.0, //
                    0.0, 0.0, 1.0, 0.0, //
                    0.0, 0.0, 0.0, 0.0, //
                    0.0, 0.0, 0.0, 0.0,
                ],
            ),
            m(4, 2, &[0.0, 0.0, 0.0, 0.0, rho, 0.0, 0.0, rho]),
        )
        .unwrap();
        let effort = [2, 3];
        let failed = actuator_fault(&plant, 0, 0.0, &effort).unwrap();
        assert_eq!(failed.b2().column(0).amax(), 0.0);
        assert_eq!(failed.d12()[(2, 0)], rho);
        let vertices: Vec<Vertex> = fault_modes(&[0, 1], 1)
            .into_iter()
            .map(|mode| {
                let mut p = plant.clone();
                for &a in &mode {
                    p = actuator_fault(&p, a, 0.0, &effort).unwrap();
                }
                vertex(&format!("failed {mode:?}"), p, vec![])
            })
            .collect();
        assert_eq!(vertices.len(), 3);
        let d = robust_state_feedback(
            &vertices,
            &RobustOptions {
                decay_rate: 0.05,
                ..RobustOptions::default()
            },
        )
        .unwrap();
        for (check, v) in d.vertices.iter().zip(&vertices) {
            let cl = v.plant.closed_loop(&d.k).unwrap();
            assert!(hinf_norm(&cl).unwrap().value <= d.gamma, "{}", check.name);
            assert!(check.max_real < -0.05);
        }
        // Failing both is not a mode asked for; the healthy plant alone does better.
        let healthy = riccati_optimum(&plant);
        assert!(d.gamma_reached >= healthy * (1.0 - 1e-3));
        assert!(actuator_fault(&plant, 2, 0.0, &effort).is_err());
        assert!(actuator_fault(&plant, 0, 1.5, &effort).is_err());
        assert!(actuator_fault(&plant, 0, 0.5, &[4]).is_err());
    }
}
