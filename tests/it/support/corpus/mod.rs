//! The synthesis corpus: generators of well-posed plants from random mechanical specs (spec
//! text derived by the library, never hand-made matrices), and the checks every plant of the
//! corpus must pass.
//!
//! A plant is named by its class and seed (`chain(n = 7, seed = 12)`), from which its spec is
//! a deterministic function: the same corpus on every machine, and every failure has a
//! reproducer.

pub mod cars;
pub mod chain;
pub mod pendulum;
pub mod spec;

use std::path::Path;
use std::time::{Duration, Instant};

use nalgebra::DMatrix;
use ridegen::control::{
    DesignMethod, GammaIterationOptions, GeneralizedPlant, MethodChoice, OutputFeedbackOptions,
    OutputFeedbackPlant, StateFeedbackOptions, StateSpace, hinf_norm, hinf_output_feedback_optimal,
    hinf_state_feedback_gain, hinf_state_feedback_optimal, max_real_eigenvalue,
    realizable_output_feedback, realizable_state_feedback,
};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::{Formulation, SynthesisOptions, synthesize_with};

use spec::{Rng, SpecText};

/// The back-off δ of the realizable designs (`StateFeedbackOptions::backoff`'s default): their
/// γ is (1 + δ)γ*.
const BACKOFF: f64 = 0.01;

/// How far a design's optimum may be from the Riccati optimum of the same problem (issue 10:
/// 1 %), on top of the back-off.
const OPTIMUM_TOLERANCE: f64 = 0.01;

/// The relative accuracy of the Riccati optimum as a lower bound: the bisection is closed to
/// 1e-8, but its test near γ* (where X∞ grows without bound) is decided with numerical margins
/// (X ⪰ 0, a Hurwitz loop) and may reject a level a little above the true optimum (seen
/// about 1e-7–1e-6, `tests/it/synth_corpus.rs`); 1e-4 leaves a wide margin over that.
const RICCATI_ACCURACY: f64 = 1e-4;

/// A plant of the corpus: its name (class and seed), spec text and the LMI-only
/// requirements it sets.
pub struct Plant {
    /// Class and seed, e.g. `quarter_car(seed = 3)`.
    pub name: String,
    /// The spec file.
    pub text: String,
    /// `[synthesis] decay_rate` (0: none).
    pub decay_rate: f64,
    /// `[synthesis] gain_bound`.
    pub gain_bound: Option<f64>,
}

impl Plant {
    /// Whether an LMI-only requirement is set (then the Riccati comparison does not apply).
    pub fn constrained(&self) -> bool {
        self.decay_rate > 0.0 || self.gain_bound.is_some()
    }
}

/// The plant's spec derived.
pub fn derive(name: &str, text: &str) -> Result<Derivation, String> {
    let spec = ridegen::spec::from_str(Path::new("corpus.toml"), text)
        .map_err(|e| format!("{name}: spec: {e}"))?;
    Derivation::from_spec(&spec).map_err(|e| format!("{name}: derivation: {e}"))
}

/// Adds random LMI-only requirements to a fraction of the plants: a decay rate (on about one
/// in six), a gain bound (one in eight), both (one in twenty, where the passive loop already
/// decays faster than the rate so that the two can be met together). The rate is drawn
/// against the open loop's slowest mode (or 0.1–1/s for an unstable plant), the bound
/// against the norm of the plant's LQR gain (the plant with D₁₁ left out, only for the
/// scale): either may be far from active or well inside.
pub fn finish(name: String, mut s: SpecText, r: &mut Rng) -> Plant {
    let pick = r.unit();
    let (rate, bound) = match pick {
        p if p < 1.0 / 6.0 => (true, false),
        p if p < 1.0 / 6.0 + 1.0 / 8.0 => (false, true),
        p if p < 1.0 / 6.0 + 1.0 / 8.0 + 1.0 / 20.0 => (true, true),
        _ => (false, false),
    };
    let (f_rate, f_bound) = (r.unit(), r.unit());
    let mut plant = Plant {
        name,
        text: s.text(),
        decay_rate: 0.0,
        gain_bound: None,
    };
    if !(rate || bound) {
        return plant;
    }
    let d = derive(&plant.name, &plant.text).unwrap_or_else(|e| panic!("{e}"));
    let a = &d.state_space.a;
    let slowest = -max_real_eigenvalue(a).expect("eigenvalues of A");
    if rate {
        plant.decay_rate = match (slowest > 0.0, bound) {
            // Both: the passive loop meets the rate, so K = 0 meets both requirements.
            (true, true) => slowest * (0.2 + 0.7 * f_rate),
            (true, false) => slowest * (0.2 + 2.8 * f_rate),
            (false, _) => 0.1 + 0.9 * f_rate,
        };
        s.decay_rate(plant.decay_rate);
    }
    if bound {
        let generalized =
            ridegen::synthesis::generalized_plant(&d, Formulation::Realizable, &d.synthesis)
                .unwrap_or_else(|e| panic!("{}: {e}", plant.name));
        let g = generalized.plant.plant();
        let without_d11 = GeneralizedPlant::new(
            g.a().clone(),
            g.b1().clone(),
            g.b2().clone(),
            g.c1().clone(),
            DMatrix::zeros(g.c1().nrows(), g.b1().ncols()),
            g.d12().clone(),
        )
        .unwrap();
        let lqr = hinf_state_feedback_gain(&without_d11, f64::INFINITY)
            .unwrap_or_else(|e| panic!("{}: LQR gain: {e}", plant.name));
        // An unstable plant needs a bound its stabilizing gains can meet.
        let factor = if slowest > 0.0 {
            0.2 + 1.8 * f_bound
        } else {
            1.5 + 2.5 * f_bound
        };
        let kappa = factor * spectral_norm(&lqr.k);
        plant.gain_bound = Some(kappa);
        s.gain_bound(kappa);
    }
    plant.text = s.text();
    plant
}

/// ‖K‖₂ as the square root of the largest eigenvalue of KKᵀ (symmetric eigenvalues: not the
/// library's SVD, which the designs use).
fn spectral_norm(k: &DMatrix<f64>) -> f64 {
    let kkt = k * k.transpose();
    kkt.symmetric_eigenvalues().max().max(0.0).sqrt()
}

/// What the checks of one plant found, beside their verdict.
#[derive(Debug, Default, Clone)]
pub struct Checked {
    /// Whether the designs were compared with the Riccati optima (unconstrained plants).
    pub compared_with_riccati: bool,
    /// Whether the LMI route was cross-checked too.
    pub lmi_cross_checked: bool,
    /// Time of the synthesis and the checks.
    pub time: Duration,
}

/// Checks one plant: both realizable designs succeed and verify (the closed loop's certified
/// H∞ norm ≤ γ, recomputed here without a tolerance; stable; the decay rate and the gain
/// bound met where set); without LMI-only requirements each γ is within the back-off and
/// 1 % of the Riccati optimum of its problem, and no controller beats that optimum; with
/// `lmi_cross_check`, the LMI route's optima land within 1 % of the Riccati optima too.
pub fn check(plant: &Plant, lmi_cross_check: bool) -> Result<Checked, String> {
    let start = Instant::now();
    let name = &plant.name;
    let d = derive(name, &plant.text)?;
    let s = synthesize_with(
        &d,
        Formulation::Realizable,
        &d.synthesis,
        &SynthesisOptions::default(),
    )
    .map_err(|e| format!("{name}: synthesis: {e}"))?;
    let p = &s.plant.plant;
    let g = p.plant();
    let sf = s
        .state_feedback
        .as_ref()
        .map_err(|e| format!("{name}: state feedback: {e}"))?;
    let of = s
        .output_feedback
        .as_ref()
        .ok_or_else(|| format!("{name}: no output feedback designed"))?
        .as_ref()
        .map_err(|e| format!("{name}: output feedback: {e}"))?;

    let sf_loop = g
        .closed_loop(&sf.design.k)
        .map_err(|e| format!("{name}: SF loop: {e}"))?;
    verify_loop(
        plant,
        "SF",
        &sf_loop,
        sf.design.gamma,
        sf.design.gamma_reached,
    )?;
    if let Some(kappa) = plant.gain_bound {
        let norm = spectral_norm(&sf.design.k);
        if norm > kappa {
            return Err(format!("{name}: SF ‖K‖₂ = {norm:e} > gain_bound {kappa:e}"));
        }
    }
    let of_design = &of.design;
    let of_loop = p
        .closed_loop(&of_design.ac, &of_design.bc, &of_design.cc, &of_design.dc)
        .map_err(|e| format!("{name}: OF loop: {e}"))?;
    verify_loop(
        plant,
        "OF",
        &of_loop,
        of_design.gamma,
        of_design.gamma_reached,
    )?;

    let mut checked = Checked::default();
    if !plant.constrained() {
        let references = RiccatiOptima::of(p).map_err(|e| format!("{name}: {e}"))?;
        let sf_norm = hinf_norm(&sf_loop)
            .map_err(|e| format!("{name}: {e}"))?
            .value;
        let of_norm = hinf_norm(&of_loop)
            .map_err(|e| format!("{name}: {e}"))?
            .value;
        let sf_what = format!("SF ({})", sf.method);
        near_optimum(
            name,
            &sf_what,
            sf.design.gamma,
            sf_norm,
            &references.state_feedback,
        )?;
        if let Some(reference) = &references.output_feedback {
            let of_what = format!("OF ({})", of.method);
            near_optimum(name, &of_what, of_design.gamma, of_norm, reference)?;
        }
        // The measurements see no disturbance but their own noise: an output feedback is a
        // dynamic state feedback, which cannot beat the best static one (the projection
        // lemma gives the same existence condition for both, D₁₁ ≠ 0 included).
        let road = s.plant.road_disturbances;
        if p.d21().columns(0, road).iter().all(|&v| v == 0.0) {
            let tolerance = match sf.design_method {
                DesignMethod::Riccati => RICCATI_ACCURACY,
                DesignMethod::Lmi => OPTIMUM_TOLERANCE,
            };
            if of_design.gamma_reached < sf.design.gamma_reached * (1.0 - tolerance) {
                return Err(format!(
                    "{name}: the OF optimum {:e} ({}) is below the SF optimum {:e} ({})",
                    of_design.gamma_reached, of.method, sf.design.gamma_reached, sf.method
                ));
            }
        }
        checked.compared_with_riccati = true;
        if lmi_cross_check {
            lmi_route(name, p, &references)?;
            checked.lmi_cross_checked = true;
        }
    }
    checked.time = start.elapsed();
    Ok(checked)
}

/// The closed loop of a design: certified stable (and as fast as the decay rate), its
/// certified H∞ norm (the upper end of Bruinsma–Steinbuch's bracket) at most γ, γ at least
/// the optimum the design reports. (The comparisons are negated so that a NaN fails.)
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn verify_loop(
    plant: &Plant,
    what: &str,
    cl: &StateSpace,
    gamma: f64,
    gamma_reached: f64,
) -> Result<(), String> {
    let name = &plant.name;
    let max_real = max_real_eigenvalue(cl.a()).map_err(|e| format!("{name}: {what}: {e}"))?;
    if !(max_real < 0.0) {
        return Err(format!("{name}: {what} loop unstable, Re λ = {max_real:e}"));
    }
    if plant.decay_rate > 0.0 && max_real > -plant.decay_rate {
        return Err(format!(
            "{name}: {what} slowest mode Re λ = {max_real:e} misses decay_rate {}",
            plant.decay_rate
        ));
    }
    let norm = hinf_norm(cl).map_err(|e| format!("{name}: {what} norm: {e}"))?;
    if !(norm.upper <= gamma) {
        return Err(format!(
            "{name}: {what} ‖T_zw‖∞ ≤ {:e} exceeds γ = {gamma:e}",
            norm.upper
        ));
    }
    if !(gamma_reached <= gamma) {
        return Err(format!(
            "{name}: {what} γ* = {gamma_reached:e} > γ = {gamma:e}"
        ));
    }
    Ok(())
}

/// A design's γ within the back-off and 1 % of the Riccati optimum γ*, and, where γ* is the
/// optimum itself (not an upper bound), its closed loop no better than γ* (to the Riccati
/// test's accuracy).
fn near_optimum(
    name: &str,
    what: &str,
    gamma: f64,
    norm: f64,
    reference: &Reference,
) -> Result<(), String> {
    let optimum = reference.gamma;
    if gamma > optimum * (1.0 + BACKOFF) * (1.0 + OPTIMUM_TOLERANCE) {
        return Err(format!(
            "{name}: {what} γ = {gamma:e} is more than 1 % above (1 + δ)γ* = {:e}, γ* by {}",
            optimum * (1.0 + BACKOFF),
            reference.how
        ));
    }
    if reference.exact && norm < optimum * (1.0 - RICCATI_ACCURACY) {
        return Err(format!(
            "{name}: {what} ‖T_zw‖∞ = {norm:e} beats the optimum γ* = {optimum:e} by {}",
            reference.how
        ));
    }
    Ok(())
}

/// A Riccati optimum, or an upper bound on the optimum.
pub struct Reference {
    /// The level.
    pub gamma: f64,
    /// Whether it is the optimum of the problem itself (else an upper bound on it).
    pub exact: bool,
    /// How it was found, in words.
    pub how: &'static str,
}

/// The Riccati optima of a plant's two problems, where the Riccati characterization applies.
pub struct RiccatiOptima {
    /// Static state feedback: the DGKF γ-iteration where D₁₁ = 0; with D₁₁ ≠ 0 an upper bound,
    /// the output feedback's γ-iteration on the plant with every state measured
    /// ([`full_state`]).
    pub state_feedback: Reference,
    /// Output feedback: the DGKF γ-iteration (D₁₁ ≠ 0 by loop shifting); `None` for a
    /// singular problem (a noise-free sensor).
    pub output_feedback: Option<Reference>,
}

/// The γ-iteration's accuracy: the realizable designs' own.
fn iteration() -> GammaIterationOptions {
    GammaIterationOptions {
        rel_tol: 1e-8,
        ..GammaIterationOptions::default()
    }
}

impl RiccatiOptima {
    fn of(p: &OutputFeedbackPlant) -> Result<RiccatiOptima, String> {
        let g = p.plant();
        let state_feedback = if g.d11().iter().all(|&v| v == 0.0) {
            Reference {
                gamma: hinf_state_feedback_optimal(g, &iteration())
                    .map_err(|e| format!("Riccati SF optimum: {e}"))?
                    .gamma_optimal,
                exact: true,
                how: "the Riccati state feedback",
            }
        } else {
            full_state_bound(g)?
        };
        let d21 = p.d21();
        let regular = (d21 * d21.transpose()).symmetric_eigenvalues().min() > 0.0;
        let output_feedback = if regular {
            Some(Reference {
                gamma: hinf_output_feedback_optimal(p, &iteration())
                    .map_err(|e| format!("Riccati OF optimum: {e}"))?
                    .gamma_optimal,
                exact: true,
                how: "the Riccati output feedback",
            })
        } else {
            None
        };
        Ok(RiccatiOptima {
            state_feedback,
            output_feedback,
        })
    }
}

/// The upper bound of [`full_state`] on the static state feedback's optimum, at the first
/// noise level ε whose γ-iteration succeeds (the smallest ones make the filter equation
/// stiff: its Hamiltonian scales with ε⁻²). Every level the iteration returns is achieved by
/// a verified controller, so it bounds the optimum from above whatever the Riccati tests
/// below it decided.
fn full_state_bound(g: &GeneralizedPlant) -> Result<Reference, String> {
    let mut last = String::new();
    for epsilon in [1e-6, 1e-4, 1e-2] {
        match hinf_output_feedback_optimal(&full_state(g, epsilon), &iteration()) {
            Ok(optimum) => {
                return Ok(Reference {
                    gamma: optimum.gamma,
                    exact: false,
                    how: "the Riccati output feedback of the full-state plant (an upper bound)",
                });
            }
            Err(e) => last = e.to_string(),
        }
    }
    Err(format!("Riccati full-state bound: {last}"))
}

/// The plant with every state measured, y = x + εv (v new disturbances that enter nothing
/// else): its output-feedback optimum bounds the static state feedback's from above (a
/// dynamic state feedback on noisy data is no better than one on exact data, and for state
/// feedback the best static gain is as good as any dynamic one, D₁₁ ≠ 0 included) and tends
/// to it as ε → 0. Measured on quarter cars: the same γ to 1e-8 for ε from 1e-2 to 1e-8,
/// and a static gain found by a local search within 1e-6 of it.
pub fn full_state(g: &GeneralizedPlant, epsilon: f64) -> OutputFeedbackPlant {
    let (n, nw, nz) = (g.nstates(), g.b1().ncols(), g.c1().nrows());
    let mut b1 = DMatrix::zeros(n, nw + n);
    b1.columns_mut(0, nw).copy_from(g.b1());
    let mut d11 = DMatrix::zeros(nz, nw + n);
    d11.columns_mut(0, nw).copy_from(g.d11());
    let mut d21 = DMatrix::zeros(n, nw + n);
    d21.columns_mut(nw, n)
        .copy_from(&(DMatrix::<f64>::identity(n, n) * epsilon));
    let plant = GeneralizedPlant::new(
        g.a().clone(),
        b1,
        g.b2().clone(),
        g.c1().clone(),
        d11,
        g.d12().clone(),
    )
    .expect("dimensions");
    OutputFeedbackPlant::new(
        plant,
        DMatrix::identity(n, n),
        d21,
        DMatrix::zeros(n, g.b2().ncols()),
    )
    .expect("dimensions")
}

/// The LMI route (`MethodChoice::Lmi`) of both designs: verified, and its optimum within 1 %
/// of the Riccati optimum. (The comparisons are negated so that a NaN fails.)
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn lmi_route(
    name: &str,
    p: &OutputFeedbackPlant,
    references: &RiccatiOptima,
) -> Result<(), String> {
    let mut sf_opts = StateFeedbackOptions::default();
    sf_opts.solver.accept_almost_solved = true;
    let (sf, _) = realizable_state_feedback(p.plant(), &sf_opts, MethodChoice::Lmi)
        .map_err(|e| format!("{name}: LMI state feedback: {e}"))?;
    let sf_norm = hinf_norm(&p.plant().closed_loop(&sf.k).unwrap())
        .map_err(|e| format!("{name}: LMI SF: {e}"))?;
    if !(sf_norm.upper <= sf.gamma) {
        return Err(format!(
            "{name}: LMI SF ‖T_zw‖∞ ≤ {:e} > γ {:e}",
            sf_norm.upper, sf.gamma
        ));
    }
    let mut of_opts = OutputFeedbackOptions::default();
    of_opts.solver.accept_almost_solved = true;
    let (of, _) = realizable_output_feedback(p, &of_opts, MethodChoice::Lmi)
        .map_err(|e| format!("{name}: LMI output feedback: {e}"))?;
    let of_norm = hinf_norm(&p.closed_loop(&of.ac, &of.bc, &of.cc, &of.dc).unwrap())
        .map_err(|e| format!("{name}: LMI OF: {e}"))?;
    if !(of_norm.upper <= of.gamma) {
        return Err(format!(
            "{name}: LMI OF ‖T_zw‖∞ ≤ {:e} > γ {:e}",
            of_norm.upper, of.gamma
        ));
    }
    for (what, reached, reference) in [
        ("SF", sf.gamma_reached, Some(&references.state_feedback)),
        ("OF", of.gamma_reached, references.output_feedback.as_ref()),
    ] {
        let Some(reference) = reference else { continue };
        // Above an upper bound by more than 1 %, or (the optimum itself) below it by more.
        let above = reached > reference.gamma * (1.0 + OPTIMUM_TOLERANCE);
        let below = reference.exact && reached < reference.gamma * (1.0 - OPTIMUM_TOLERANCE);
        if above || below {
            return Err(format!(
                "{name}: LMI {what} optimum {reached:e} is not within 1 % of γ* = {:e} by {}",
                reference.gamma, reference.how
            ));
        }
    }
    Ok(())
}

/// Per-class counts and times, printed by the corpus tests (`--nocapture` shows them).
#[derive(Default)]
pub struct Timings {
    rows: Vec<(String, usize, usize, usize, Duration, Duration)>,
}

impl Timings {
    /// Records the checks of a class: plants, compared with Riccati, LMI cross-checks, total
    /// and slowest time.
    pub fn record(&mut self, class: &str, results: &[Checked]) {
        let total = results.iter().map(|c| c.time).sum();
        let slowest = results.iter().map(|c| c.time).max().unwrap_or_default();
        self.rows.push((
            class.to_string(),
            results.len(),
            results.iter().filter(|c| c.compared_with_riccati).count(),
            results.iter().filter(|c| c.lmi_cross_checked).count(),
            total,
            slowest,
        ));
    }

    /// The table.
    pub fn print(&self) {
        println!("class | plants | vs Riccati | LMI route | total (s) | slowest (s)");
        for (class, n, riccati, lmi, total, slowest) in &self.rows {
            println!(
                "{class} | {n} | {riccati} | {lmi} | {:.1} | {:.2}",
                total.as_secs_f64(),
                slowest.as_secs_f64()
            );
        }
    }
}

/// Runs the checks on every plant but the `known` failures (issue 10's findings, run by their
/// own ignored tests), collecting the failures (one does not hide the others), and fails
/// naming each.
pub fn check_all(class: &str, plants: &[Plant], lmi_every: usize, known: &[&str]) -> Vec<Checked> {
    let mut results = Vec::new();
    let mut failures = Vec::new();
    let mut skipped = 0;
    let mut unconstrained = 0;
    for plant in plants {
        // Every `lmi_every`-th plant without LMI-only requirements (where the route is compared
        // with the Riccati optimum) is cross-checked; counted over every plant, the known
        // failures included, so that the list does not move the cross-checks to other plants.
        let cross_check = !plant.constrained() && {
            unconstrained += 1;
            lmi_every > 0 && (unconstrained - 1) % lmi_every == 0
        };
        if known.contains(&plant.name.as_str()) {
            skipped += 1;
            continue;
        }
        match check(plant, cross_check) {
            Ok(c) => results.push(c),
            Err(e) => failures.push(e),
        }
    }
    let mut timings = Timings::default();
    timings.record(class, &results);
    timings.print();
    println!("{class}: {skipped} known failures skipped");
    assert!(
        failures.is_empty(),
        "{} of {} {class} plants failed:\n{}",
        failures.len(),
        plants.len(),
        failures.join("\n")
    );
    results
}
