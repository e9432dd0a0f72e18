//! A corpus of random, well-posed plants (quarter cars with random parameters over realistic
//! ranges, tyre damping or none, a tyre-deflection output with road feedthrough or none,
//! random control weights and sensor noise): the realizable state and output feedback must
//! succeed on every one and verify (‖T_zw‖∞ ≤ γ with no tolerance, stable), and on a tenth of
//! them the LMI route must agree with the Riccati optimum.

use std::path::Path;

use ridegen::control::{
    DesignMethod, MethodChoice, OutputFeedbackOptions, SynthesisOptions, hinf_norm,
    realizable_output_feedback, realizable_state_feedback,
};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::{Formulation, SynthOptions, synthesize_with};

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

/// A random quarter car: `specs/quarter_car.toml` with its parameters drawn from realistic
/// ranges and a random `[synthesis]`.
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
    let spec = std::fs::read_to_string("specs/quarter_car.toml").unwrap();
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

fn derive(text: &str) -> Derivation {
    let spec = ridegen::spec::from_str(Path::new("corpus.toml"), text).unwrap();
    Derivation::from_spec(&spec).unwrap()
}

const PLANTS: u64 = 200;

#[test]
fn every_plant_of_the_corpus_synthesizes_and_verifies() {
    let mut compared = 0;
    for seed in 0..PLANTS {
        let text = random_quarter_car(seed);
        let d = derive(&text);
        let s = synthesize_with(
            &d,
            Formulation::Realizable,
            &d.synthesis,
            &SynthOptions::default(),
        )
        .unwrap_or_else(|e| panic!("seed {seed}: {e}\n{text}"));
        let p = &s.plant.plant;
        let sf = s
            .state_feedback
            .as_ref()
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let of = s
            .output_feedback
            .as_ref()
            .unwrap()
            .as_ref()
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        // Verified independently, without a tolerance, and recomputed here.
        for (gamma, norm, cl) in [
            (
                sf.design.gamma,
                sf.design.closed_loop_norm,
                p.plant().closed_loop(&sf.design.k).unwrap(),
            ),
            (
                of.design.gamma,
                of.design.closed_loop_norm,
                p.closed_loop(&of.design.ac, &of.design.bc, &of.design.cc, &of.design.dc)
                    .unwrap(),
            ),
        ] {
            assert!(norm <= gamma, "seed {seed}: {norm} > {gamma}");
            let again = hinf_norm(&cl).unwrap().value;
            assert!((again - norm).abs() <= 1e-9 * norm, "seed {seed}");
        }
        // Without feedthrough, output feedback cannot beat (static) state feedback. (With
        // D₁₁ ≠ 0 a static gain is not optimal among dynamic state feedbacks, and the output
        // feedback's loop-shifted central controller has been seen below it.) 1e-4: both
        // optima are brackets of Riccati tests that decide feasibility near γ* with numerical
        // margins (X ⪰ 0, a Hurwitz loop), so either may sit a little above the true optimum.
        let feedthrough = p.plant().d11().iter().any(|&v| v != 0.0);
        assert!(
            feedthrough || of.design.gamma_reached >= sf.design.gamma_reached * (1.0 - 1e-4),
            "seed {seed}: OF {} ({}) < SF {} ({})",
            of.design.gamma_reached,
            of.method,
            sf.design.gamma_reached,
            sf.method
        );
        // The LMIs against the Riccati optimum, on a tenth of the corpus (the LMI solves are
        // the slow part), with the options `ridegen synth` uses (Clarabel's `AlmostSolved`
        // accepted: every design is verified). Both characterize the same optimum; 1e-3
        // covers the solver's accuracy at a flat optimum. With D₁₁ ≠ 0 the state-feedback
        // LMI's minimum comes out above the optimum (seen: 2.5 % on seed 10 and 6.4 % on seed
        // 90, with Clarabel reporting `Solved`, scaled or not, with or without the margin),
        // and its controller 0.01–1.2 % above it: a known defect of the LMI route (README),
        // which the realizable design no longer takes for such plants. There the LMI must
        // only not undercut the Riccati optimum and verify.
        if seed % 10 == 0 {
            let mut sf_opts = SynthesisOptions::default();
            sf_opts.solver.accept_almost_solved = true;
            let (lmi_sf, _) = realizable_state_feedback(p.plant(), &sf_opts, MethodChoice::Lmi)
                .unwrap_or_else(|e| panic!("seed {seed}: LMI state feedback: {e}"));
            let optimum = sf.design.gamma_reached;
            let rel = (lmi_sf.gamma_reached - optimum).abs() / optimum;
            let achieved = (lmi_sf.closed_loop_norm - optimum) / optimum;
            assert!(
                if feedthrough {
                    achieved >= -1e-3 && lmi_sf.gamma_reached >= optimum * (1.0 - 1e-3)
                } else {
                    rel < 1e-3
                },
                "seed {seed}: SF LMI {} (its controller {}) vs {optimum}",
                lmi_sf.gamma_reached,
                lmi_sf.closed_loop_norm
            );
            assert!(lmi_sf.closed_loop_norm <= lmi_sf.gamma, "seed {seed}");
            let mut of_opts = OutputFeedbackOptions::default();
            of_opts.solver.accept_almost_solved = true;
            let (lmi_of, _) = realizable_output_feedback(p, &of_opts, MethodChoice::Lmi)
                .unwrap_or_else(|e| panic!("seed {seed}: LMI output feedback: {e}"));
            let rel =
                (lmi_of.gamma_reached - of.design.gamma_reached).abs() / of.design.gamma_reached;
            assert!(
                rel < 1e-3,
                "seed {seed}: OF LMI {} vs {}",
                lmi_of.gamma_reached,
                of.design.gamma_reached
            );
            assert!(lmi_of.closed_loop_norm <= lmi_of.gamma, "seed {seed}");
            compared += 1;
        }
    }
    assert_eq!(compared, PLANTS / 10);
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
    use ridegen::control::{GeneralizedPlant, OutputFeedbackPlant, StateSpace};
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
    for seed in (0..PLANTS).step_by(4) {
        let d = derive(&random_quarter_car(seed));
        let s = synthesize_with(
            &d,
            Formulation::Realizable,
            &d.synthesis,
            &SynthOptions::default(),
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
