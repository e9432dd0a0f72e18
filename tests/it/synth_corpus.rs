//! The synthesis corpus (issue 10, "a corpus, not one example"): well-posed plants from random
//! mechanical specs — chains of 2–20 masses, quarter, half and full cars with and without a
//! seat, upright pendulums on a cart — on each of which the realizable state and output
//! feedback must succeed and verify, and, where no LMI-only requirement is set, land within
//! 1 % (and the back-off) of the Riccati optimum; on a fraction the LMI route is
//! cross-checked against it too. See `corpus/mod.rs` for the checks.
//!
//! `cargo test --release` checks 220 plants (big chains rare); `RIDEGEN_CORPUS=long` checks
//! the longer run the README documents (565 plants, chains of every size). Run with
//! `--nocapture` for the per-class timings.
//!
//! The plants on which a check fails today are findings of issue 10, listed below by name
//! with what fails: the corpus tests skip them (every other plant must pass every check, so a
//! new failure fails the suite), and an ignored test per plant, named after it, reproduces
//! each (`cargo test --release --test it -- synth_corpus:: --ignored`).

use crate::support::derive_text;
use crate::support::spec_fixtures;

use crate::support::corpus;

use crate::support::corpus::cars::{Car, random_car};
use crate::support::corpus::chain::random_chain;
use crate::support::corpus::pendulum::random_pendulum;
use crate::support::corpus::spec::Rng;
use crate::support::corpus::{Plant, check, check_all, finish};

/// Whether the long run was asked for (`RIDEGEN_CORPUS=long`).
fn long_run() -> bool {
    std::env::var("RIDEGEN_CORPUS").is_ok_and(|v| v == "long")
}

/// Plants per class: the suite's count, or the long run's.
fn count(suite: u64, long: u64) -> u64 {
    if long_run() { long } else { suite }
}

/// The random streams of the classes (each class draws from its own).
const CAR_STREAM: u64 = 1;
const CHAIN_STREAM: u64 = 2;
const PENDULUM_STREAM: u64 = 3;

/// The car of a kind with or without a seat, seed `seed`.
fn car(kind: Car, seat: bool, seed: u64) -> Plant {
    let class = match (kind, seat) {
        (Car::Quarter, _) => "quarter_car",
        (Car::Half, false) => "half_car",
        (Car::Half, true) => "half_car_seat",
        (Car::Full, false) => "full_car",
        (Car::Full, true) => "full_car_seat",
    };
    let stream = CAR_STREAM * 16 + kind as u64 * 2 + u64::from(seat);
    let mut r = Rng::new(stream, seed);
    let spec = random_car(kind, seat, &mut r);
    finish(format!("{class}(seed = {seed})"), spec, &mut r)
}

/// The chain of `n` masses, seed `seed`.
fn chain(n: usize, seed: u64) -> Plant {
    let mut r = Rng::new(CHAIN_STREAM * 64 + n as u64, seed);
    let spec = random_chain(n, &mut r);
    finish(format!("chain(n = {n}, seed = {seed})"), spec, &mut r)
}

/// The pendulum on a cart, seed `seed`.
fn pendulum(seed: u64) -> Plant {
    let mut r = Rng::new(PENDULUM_STREAM, seed);
    let spec = random_pendulum(&mut r);
    finish(format!("pendulum(seed = {seed})"), spec, &mut r)
}

#[test]
fn every_quarter_car_synthesizes_and_verifies() {
    let plants: Vec<Plant> = (0..count(60, 200))
        .map(|s| car(Car::Quarter, false, s))
        .collect();
    check_all("quarter_car", &plants, 6, &known());
}

#[test]
fn every_half_car_synthesizes_and_verifies() {
    let plants: Vec<Plant> = (0..count(25, 60))
        .flat_map(|s| [car(Car::Half, false, s), car(Car::Half, true, s)])
        .collect();
    check_all("half_car", &plants, 10, &known());
}

#[test]
fn every_full_car_synthesizes_and_verifies() {
    let plants: Vec<Plant> = (0..count(15, 25))
        .flat_map(|s| [car(Car::Full, false, s), car(Car::Full, true, s)])
        .collect();
    check_all("full_car", &plants, 8, &known());
}

/// Chains of 2–10 masses in the suite and one of 12 (a 20-mass chain takes 30–60 s, mostly
/// in the LMI state feedback: `tests/it/synth_plant_classes.rs` has one); 2–20 in the long run.
#[test]
fn every_chain_synthesizes_and_verifies() {
    let mut plants: Vec<Plant> = if long_run() {
        (0..95).map(|s| chain(2 + (s % 19) as usize, s)).collect()
    } else {
        (0..49).map(|s| chain(2 + (s % 9) as usize, s)).collect()
    };
    if !long_run() {
        plants.push(chain(12, 0));
    }
    check_all("chain", &plants, 8, &known());
}

#[test]
fn every_pendulum_synthesizes_and_verifies() {
    let plants: Vec<Plant> = (0..count(30, 100)).map(pendulum).collect();
    check_all("pendulum", &plants, 6, &known());
}

/// The plants of a finding: the list the corpus tests skip, and an ignored test per plant
/// that runs every check on it (the LMI route too), named after the plant.
macro_rules! findings {
    ($(#[$doc:meta])* $list:ident, $why:literal, { $($test:ident => $name:literal,)* }) => {
        $(#[$doc])*
        const $list: &[&str] = &[$($name),*];
        $(
            #[test]
            #[ignore = $why]
            fn $test() {
                reproduce($name);
            }
        )*
    };
}

// Once findings, now checked by the corpus itself: the LMI route's state feedback (D₁₁ ≠ 0)
// ended 1.4–10 % above the optimum (`quarter_car(seed = 20)`: 412.7 against 375.0, Clarabel
// `Solved`; `chain(n = 3, seed = 1)`, `chain(n = 6, seed = 22)`, `chain(n = 7, seed = 32)`),
// its output feedback in Clarabel's `NumericalError` on `full_car(seed = 0)` and
// `full_car(seed = 5)`. Causes: Clarabel's chordal decomposition of the LMIs (now off), γ*
// from the joint LMI in (Q, Y), whose minimum is approached only as the gain grows without
// bound (now from the LMI with Y eliminated, unscaled first), and rounding dust of 10⁻³⁰
// from the projections (now dropped at assembly). The same fixes settled the long run's
// five quarter cars whose LMI state feedback with D₁₁ ≠ 0 ended 1.2–29 % above the bound
// (seeds 64, 121, 132, 140, 174) and the `NumericalError` of the LMI output feedback on
// `half_car(seed = 52)`, and the LMI state feedback's 2407 against 436.76 on
// `full_car_seat(seed = 17)`.

/// Once a finding (long run): `decay_rate` = 1.978/s and `gain_bound` = 4.81e5, which K = 0
/// meets; the LMI state feedback ended in `NumericalError`, its gain-bound LMIs giving their
/// common variable coefficients κ² = 2e11 apart (now the congruent form with Ŷ/κ).
#[test]
fn lmi_state_feedback_with_a_loose_gain_bound_full_car_seat_seed21() {
    reproduce("full_car_seat(seed = 21)");
}

/// Once a finding: the DGKF test failed at an isolated level above the optimum, so that the
/// bisection, which assumes the achievable levels an interval, ended above it (478.93 achieved
/// against 479.64). The margins now look below the bracket when none vanishes at it.
#[test]
fn riccati_bisection_past_an_isolated_failure_chain_n7_seed41() {
    reproduce("chain(n = 7, seed = 41)");
}

/// Once a finding: on this plant the Hamiltonian of the state-feedback test has eigenvalues on
/// the imaginary axis over 5 % below the optimum (two pairs near ±8.9j), where the sign
/// iteration wandered and sometimes ended, rounding having pushed those eigenvalues off the
/// axis into A − GX (Re λ = −4e-12 with ‖A − GX‖₁ = 9e5): the test passed at random there, γ*
/// came out as 0.56258 and no back-off level above it had a gain ("A − GX is not Hurwitz"), so
/// the design fell back to the LMIs. The CARE now accepts a solution only if A − GX is Hurwitz
/// by more than the eigenvalues' rounding (`stability_tolerance`). The references were found
/// apart from ridegen (scipy/numpy, by hand): the state feedback's by bisection on the
/// Hamiltonian's eigenvalues (none within 1e-8 relative of the axis) and an ordered Schur
/// form (X ⪰ 0, A + B₂K Hurwitz), 0.5911261548; the output feedback's by SLICOT's SB10AD
/// (python-control's slycot, γ-iteration to 1e-10), 1.1413223780.
#[test]
fn riccati_test_rejects_imaginary_hamiltonian_eigenvalues_chain_n12_seed10() {
    fixed_finding(
        "chain(n = 12, seed = 10)",
        0.591_126_154_8,
        Some(1.141_322_378_0),
    );
}

/// Once a finding: the bisection ended above the optimum (4.8690 against 4.8629), the test
/// failing at levels above it at random; with the certified CARE (see
/// `riccati_test_rejects_imaginary_hamiltonian_eigenvalues_chain_n12_seed10`) every one of 400
/// levels from 1e-8 to 10 relative above γ* passes and every one below fails, for both tests.
/// The reference, found as for chain(n = 12, seed = 10): 4.8628763673 (SB10AD is unreliable
/// on this plant, its X∞ equation has a reciprocal condition number of 1e-17, so the output
/// feedback is checked against the state feedback's optimum, which it cannot beat).
#[test]
fn riccati_bisection_without_random_verdicts_chain_n18_seed73() {
    fixed_finding("chain(n = 18, seed = 73)", 4.862_876_367_3, None);
}

/// Once a finding of the LMI cross-check (2.8 % above the Riccati optimum), which hid one of the
/// Riccati test: with D₁₂ = 4.8e-6 (control almost free: G = B₂R⁻¹B₂ᵀ of 2e6) the relative
/// Riccati residual cannot fall below 1e-8 within 0.15 % above the optimum (4e-8 there, an
/// ordered Schur solution's too, at the rounding level of the residual's own evaluation), so
/// the test failed there at random and γ* came out as 1.28223. The CARE now accepts a
/// residual at that rounding level (`at_rounding_level`). The references, found apart from
/// ridegen as for chain(n = 12, seed = 10): 1.2803014554 (state feedback), 1.5009245070
/// (SB10AD).
#[test]
fn riccati_residual_at_rounding_level_pendulum_seed54() {
    fixed_finding(
        "pendulum(seed = 54)",
        1.280_301_455_4,
        Some(1.500_924_507_0),
    );
}

/// How close the Riccati optima must be to the references found apart from ridegen: both
/// locate the optimum to about 1e-10 (they agree to 2e-13 and 1e-10); 1e-8 leaves room for
/// other BLAS kernels and is still ten thousand times below the corpus's own accuracy bound.
const REFERENCE_ACCURACY: f64 = 1e-8;

/// A plant fixed since it was a finding: every check of the corpus but the LMI route's (which
/// has findings of its own there), and its Riccati optima against the references given.
fn fixed_finding(name: &str, state_feedback: f64, output_feedback: Option<f64>) {
    use ridegen::control::{
        GammaIterationOptions, hinf_output_feedback_optimal, hinf_state_feedback_optimal,
    };
    use ridegen::synthesis::{Formulation, generalized_plant};
    let plant = plant_named(name);
    if let Err(e) = check(&plant, false) {
        panic!("{e}");
    }
    let d = corpus::derive(name, &plant.text).unwrap_or_else(|e| panic!("{e}"));
    let p = generalized_plant(&d, Formulation::Realizable, &d.synthesis).unwrap();
    let iteration = GammaIterationOptions {
        rel_tol: 1e-8,
        ..GammaIterationOptions::default()
    };
    let sf = hinf_state_feedback_optimal(p.plant.plant(), &iteration).unwrap();
    let of = hinf_output_feedback_optimal(&p.plant, &iteration).unwrap();
    for (what, found, reference) in [
        ("state feedback", sf.gamma_optimal, Some(state_feedback)),
        ("output feedback", of.gamma_optimal, output_feedback),
    ] {
        let Some(reference) = reference else { continue };
        assert!(
            (found - reference).abs() <= REFERENCE_ACCURACY * reference,
            "{name}: the Riccati {what} optimum {found} is not the reference {reference}"
        );
    }
}

findings!(
    /// Plants on which the LMI route (cross-checked; D₁₁ = 0) lands more than 1 % above the Riccati
    /// optimum, which independent solvers confirm (scipy's ordered Schur form and SLICOT's SB10AD,
    /// by hand; see the regression tests of the first three): on `chain(n = 18, seed = 73)`
    /// the state feedback (11.12 against 4.8629; since the LMI route's fixes 4.8629) and the
    /// output feedback (16.8 against 4.84, each solve about 105 s), `pendulum(seed = 54)` (1.3182 against
    /// 1.2803; since the fixes, Clarabel's `NumericalError`: control is almost free there,
    /// D₁₂ = 4.8e-6) and `pendulum(seed = 37)` (0.37834 against 0.37030; since, `InsufficientProgress`), the
    /// output feedback on `chain(n = 12, seed = 10)` (1.751 against
    /// 1.1413). All long run; the realizable designs take the Riccati route there and pass every
    /// other check.
    LMI_ROUTE_ABOVE_THE_OPTIMUM,
    "issue 10: the LMI route lands more than 1 % above the Riccati optimum (D11 = 0)",
    {
        lmi_sf_chain_n18_seed73 => "chain(n = 18, seed = 73)",
        lmi_sf_pendulum_seed54 => "pendulum(seed = 54)",
        lmi_sf_pendulum_seed37 => "pendulum(seed = 37)",
        lmi_of_chain_n12_seed10 => "chain(n = 12, seed = 10)",
    }
);

/// Every plant of a finding; none with `RIDEGEN_CORPUS_NO_SKIP` set (to find the failures
/// anew after a change of the designs).
fn known() -> Vec<&'static str> {
    if std::env::var_os("RIDEGEN_CORPUS_NO_SKIP").is_some() {
        return Vec::new();
    }
    LMI_ROUTE_ABOVE_THE_OPTIMUM.to_vec()
}

/// The plant of the corpus named `name` (as the corpus names them).
fn plant_named(name: &str) -> Plant {
    let seed = |s: &str| -> u64 {
        let at = s.find("seed = ").expect("a seed") + "seed = ".len();
        s[at..].trim_end_matches(')').parse().expect("a number")
    };
    let class = &name[..name.find('(').expect("a class")];
    match class {
        "quarter_car" => car(Car::Quarter, false, seed(name)),
        "half_car" => car(Car::Half, false, seed(name)),
        "half_car_seat" => car(Car::Half, true, seed(name)),
        "full_car" => car(Car::Full, false, seed(name)),
        "full_car_seat" => car(Car::Full, true, seed(name)),
        "chain" => {
            let at = name.find("n = ").expect("a size") + "n = ".len();
            let n = name[at..name.find(',').expect("a comma")]
                .parse()
                .expect("a size");
            chain(n, seed(name))
        }
        "pendulum" => pendulum(seed(name)),
        _ => panic!("no class {class}"),
    }
}

/// Runs every check (the LMI route too) on the plant named `name`.
fn reproduce(name: &str) {
    if let Err(e) = check(&plant_named(name), true) {
        panic!("{e}");
    }
}

/// The plant names the corpus gives are the names `plant_named` reads back.
#[test]
fn every_known_plant_is_named_as_the_corpus_names_it() {
    for name in known() {
        assert_eq!(plant_named(name).name, name);
    }
}

/// A deterministic stream in [0, 1) (64-bit LCG): the same corpus on every machine.
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The quarter cars of the sensitivity property (the corpus before the generators, kept so
/// that the property's measured bounds stay those of these plants): `specs/quarter_car.toml`
/// with its parameters drawn from realistic ranges and a random `[synthesis]`.
fn random_quarter_car(seed: u64) -> String {
    let mut r = lcg(seed);
    let mut between = |lo: f64, hi: f64| lo * (hi / lo).powf(r());
    let (ms, mu) = (between(200.0, 600.0), between(25.0, 70.0));
    let (ks, cs) = (between(1e4, 6e4), between(500.0, 5000.0));
    let kt = between(1.2e5, 3e5);
    let ct = if between(1.0, 2.0) < 1.5 {
        0.0
    } else {
        between(10.0, 500.0)
    };
    let weight = between(1e-4, 1e-2);
    let (n1, n2) = (between(1e-3, 0.1), between(1e-3, 0.1));
    let tyre = if between(1.0, 2.0) < 1.5 {
        0.0
    } else {
        between(1.0, 100.0)
    };
    let spec = spec_fixtures::quarter_car_without_synthesis();
    let mut out = String::new();
    for line in spec.lines() {
        let name = line.split('=').next().unwrap_or("").trim();
        let value = match name {
            "m_s" => Some(ms),
            "m_u" => Some(mu),
            "k_s" => Some(ks),
            "c_s" => Some(cs),
            "k_t" => Some(kt),
            "c_t" => Some(ct),
            _ => None,
        };
        match value {
            Some(v) if line.contains("value =") => {
                let start = line.find("value =").unwrap() + "value =".len();
                let end = start + line[start..].find(',').unwrap();
                out.push_str(&format!("{} {v:e}{}\n", &line[..start], &line[end..]));
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out.push_str(&format!(
        "\n[synthesis]\n[synthesis.output_weights]\ntyre_defl = {tyre:e}\n\
         [synthesis.control_weights]\nf = {weight:e}\n\
         [synthesis.sensor_noise]\nsusp_defl = {n1:e}\nbody_vel = {n2:e}\n"
    ));
    out
}

/// Perturbing the plant's data by 1e-12 relative (deterministic signs) moves the designs' γ
/// by less than 1e-9 relative and their closed loops' frequency responses by less than 1e-6
/// relative (the targets; measured: γ up to 3e-12, responses up to 9e-10). Every
/// plant here gets the Riccati designs (D₁₁ ≠ 0 included, by loop shifting), whose γ* is
/// located by the test's margins, a smooth function of the data ("γ_opt to rounding" in
/// `control::riccati`), and whose controller at (1 + δ)γ* is unique.
#[test]
fn designs_are_insensitive_to_tiny_perturbations_of_the_plant() {
    use nalgebra::{Complex, DMatrix};
    use ridegen::control::{
        DesignMethod, GeneralizedPlant, MethodChoice, OutputFeedbackPlant, StateSpace,
        realizable_output_feedback, realizable_state_feedback,
    };
    use ridegen::synthesis::{Formulation, SynthesisOptions, synthesize_with};
    let response = |g: &StateSpace, w: f64| {
        let n = g.nstates();
        let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        let resolvent = DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, w) - cx(g.a());
        cx(g.c()) * resolvent.lu().solve(&cx(g.b())).unwrap() + cx(g.d())
    };
    let max_rel = |a: &StateSpace, b: &StateSpace| {
        (0..12)
            .map(|i| {
                let w = 10f64.powf(-1.0 + 4.0 * f64::from(i) / 11.0);
                let (ga, gb) = (response(a, w), response(b, w));
                let scale = ga.iter().fold(0.0f64, |m, v| m.max(v.norm()));
                (&ga - &gb).iter().fold(0.0f64, |m, v| m.max(v.norm())) / scale
            })
            .fold(0.0, f64::max)
    };
    for seed in (0..200).step_by(4) {
        let d = derive_text(&random_quarter_car(seed));
        let s = synthesize_with(
            &d,
            Formulation::Realizable,
            &d.synthesis,
            &SynthesisOptions::default(),
        )
        .unwrap();
        let p = &s.plant.plant;
        let mut r = lcg(seed + 1000);
        let mut nudge = |m: &DMatrix<f64>| m.map(|v| v * (1.0 + 1e-12 * (2.0 * r() - 1.0)));
        let g = p.plant();
        let perturbed = OutputFeedbackPlant::new(
            GeneralizedPlant::new(
                nudge(g.a()),
                nudge(g.b1()),
                nudge(g.b2()),
                nudge(g.c1()),
                nudge(g.d11()),
                nudge(g.d12()),
            )
            .unwrap(),
            nudge(p.c2()),
            nudge(p.d21()),
            nudge(p.d22()),
        )
        .unwrap();
        let (sf, sf_method) =
            realizable_state_feedback(perturbed.plant(), &Default::default(), MethodChoice::Auto)
                .unwrap();
        let (of, of_method) =
            realizable_output_feedback(&perturbed, &Default::default(), MethodChoice::Auto)
                .unwrap();
        let sf0 = &s.state_feedback.as_ref().unwrap().design;
        let of0 = &s.output_feedback.as_ref().unwrap().as_ref().unwrap().design;
        assert_eq!(sf_method, DesignMethod::Riccati, "seed {seed}");
        assert_eq!(of_method, DesignMethod::Riccati, "seed {seed}");
        for (a, b, what) in [(sf0.gamma, sf.gamma, "SF γ"), (of0.gamma, of.gamma, "OF γ")] {
            assert!((a - b).abs() <= 1e-9 * a, "seed {seed}: {what} {a} vs {b}");
        }
        let sf_cl = max_rel(
            &p.plant().closed_loop(&sf0.k).unwrap(),
            &p.plant().closed_loop(&sf.k).unwrap(),
        );
        let of_cl = max_rel(
            &p.closed_loop(&of0.ac, &of0.bc, &of0.cc, &of0.dc).unwrap(),
            &p.closed_loop(&of.ac, &of.bc, &of.cc, &of.dc).unwrap(),
        );
        assert!(
            sf_cl < 1e-6 && of_cl < 1e-6,
            "seed {seed}: SF {sf_cl:.2e}, OF {of_cl:.2e}"
        );
    }
}
