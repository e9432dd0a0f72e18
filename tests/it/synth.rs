//! H∞ synthesis from specs: the realizable and the paper's designs on the 8-DOF car (verified,
//! cross-checked against the Riccati γ-iteration, simulated on the paper's speed bump), the
//! ordering of output- and state-feedback γ, clear errors on bad problems, and the CLI.

use crate::support::bump;
use crate::support::derive_file;
use crate::support::spec_fixtures;

use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

use ridegen::control::{
    GammaIterationOptions, OutputFeedbackOptions, StateFeedbackOptions, hinf_output_feedback_lmi,
    hinf_state_feedback_lmi, hinf_state_feedback_optimal,
};
use ridegen::mechanics::Derivation;
use ridegen::synthesis::{
    Formulation, PlantError, Synthesis, SynthesisError, SynthesisOptions, generalized_plant,
    synthesize, synthesize_with,
};
use serde_json::Value;

fn derive_text(text: &str) -> Result<Derivation, String> {
    let spec = ridegen::spec::from_str(Path::new("test.toml"), text).map_err(|e| e.to_string())?;
    Derivation::from_spec(&spec).map_err(|e| e.to_string())
}

/// The 8-DOF car (a `Derivation` holds `Rc`s, so each test derives its own).
fn car() -> Derivation {
    derive_file("specs/full_car_8dof_seat.toml")
}

/// The realizable designs of the car, computed once for all tests of this file.
fn realizable() -> &'static Synthesis {
    static S: OnceLock<Synthesis> = OnceLock::new();
    S.get_or_init(|| synthesize(&car(), Formulation::Realizable).expect("realizable synthesis"))
}

fn paper() -> &'static Synthesis {
    static S: OnceLock<Synthesis> = OnceLock::new();
    S.get_or_init(|| synthesize(&car(), Formulation::Paper).expect("paper synthesis"))
}

fn parameter(d: &Derivation, name: &str) -> f64 {
    d.model
        .parameters
        .iter()
        .find(|p| p.name == name)
        .map(|p| p.value)
        .unwrap()
}

/// Every reported design satisfies what the report claims of it.
fn check_verified(s: &Synthesis) {
    let sf = &s.state_feedback.as_ref().unwrap().design;
    assert!(sf.closed_loop_max_real < 0.0);
    assert!(
        sf.closed_loop_norm <= sf.gamma * (1.0 + 1e-4),
        "SF: {} > γ = {}",
        sf.closed_loop_norm,
        sf.gamma
    );
    assert!(sf.gamma >= sf.gamma_reached * (1.0 - 1e-12));
    // The reported gain is the one closed around the plant.
    let p = s.plant.plant.plant();
    let cl = p.closed_loop(&sf.k).unwrap();
    let norm = ridegen::control::hinf_norm(&cl).unwrap().value;
    assert!((norm - sf.closed_loop_norm).abs() <= 1e-6 * norm);
    if let Some(Ok(of)) = &s.output_feedback {
        let d = &of.design;
        assert!(d.closed_loop_max_real < 0.0);
        assert!(
            d.closed_loop_norm <= d.gamma * (1.0 + 1e-4),
            "OF: {} > γ = {}",
            d.closed_loop_norm,
            d.gamma
        );
        let cl = s
            .plant
            .plant
            .closed_loop(&d.ac, &d.bc, &d.cc, &d.dc)
            .unwrap();
        let norm = ridegen::control::hinf_norm(&cl).unwrap().value;
        assert!((norm - d.closed_loop_norm).abs() <= 1e-6 * norm);
    }
}

#[test]
fn realizable_designs_of_the_car_are_verified_and_respect_the_spec() {
    let s = realizable();
    check_verified(s);
    let sf = s.state_feedback.as_ref().unwrap();
    let of = s
        .output_feedback
        .as_ref()
        .expect("output feedback designed")
        .as_ref()
        .unwrap();
    // The spec's gain bound and decay rate hold.
    assert_eq!(sf.gain_bound, Some(1e5));
    assert!(sf.design.gain_norm <= 1e5 * (1.0 + 1e-6));
    assert!(sf.design.closed_loop_max_real <= -0.5 + 1e-6);
    assert!(of.design.closed_loop_max_real <= -0.5 + 1e-6);
    // Control helps on the weighted plant, and γ is below the passive norm.
    assert!(
        sf.design.gamma < 0.8 * s.open_loop_hinf,
        "{}",
        sf.design.gamma
    );
    assert!(
        of.design.gamma < 0.8 * s.open_loop_hinf,
        "{}",
        of.design.gamma
    );
    // Sizes: 16 states; w = 4 roads + 8 noise channels; z = 8 outputs + 5 efforts.
    let p = &s.plant.plant;
    assert_eq!(p.plant().nstates(), 16);
    assert_eq!(p.plant().ndisturbances(), 12);
    assert_eq!(p.plant().nperformance(), 13);
    assert_eq!(p.nmeasured(), 8);
    assert_eq!(of.design.ac.shape(), (16, 16));
    assert_eq!(of.design.bc.shape(), (16, 8));
    assert_eq!(of.design.cc.shape(), (5, 16));
    assert!(
        s.notes.iter().all(|n| !n.contains("singular")),
        "{:?}",
        s.notes
    );
}

/// The state-feedback γ of the LMI (without the spec's gain bound and decay rate, which the
/// Riccati equation does not know) against the DGKF Riccati γ-iteration on the same plant.
#[test]
fn realizable_state_feedback_gamma_matches_the_riccati_iteration() {
    let d = &car();
    let plant = generalized_plant(d, Formulation::Realizable, &d.synthesis).unwrap();
    let p = plant.plant.plant();
    assert!(p.d11().iter().all(|&v| v == 0.0));
    let lmi = hinf_state_feedback_lmi(p, &StateFeedbackOptions::default()).unwrap();
    let ric = hinf_state_feedback_optimal(p, &GammaIterationOptions::default()).unwrap();
    let rel = (lmi.gamma - ric.gamma).abs() / ric.gamma;
    assert!(
        rel < 1e-2,
        "LMI γ = {} vs Riccati γ = {}",
        lmi.gamma,
        ric.gamma
    );
    // No controller beats the optimum: the verified norms are above the Riccati bracket.
    assert!(lmi.closed_loop_norm >= ric.gamma_lower * (1.0 - 1e-6));
    let s = realizable();
    let of = s.output_feedback.as_ref().unwrap().as_ref().unwrap();
    assert!(of.design.closed_loop_norm >= ric.gamma_lower * (1.0 - 1e-6));
    assert!(
        s.state_feedback.as_ref().unwrap().design.closed_loop_norm
            >= ric.gamma_lower * (1.0 - 1e-6)
    );
}

/// The speed bump of the paper's Fig. 2: the designs carry forces of a few kN at most, and
/// make the driver's seat much calmer than the passive car without using more rattle space.
#[test]
fn realizable_designs_on_the_speed_bump() {
    let d = &car();
    let s = realizable();
    let wheelbase = parameter(d, "L1") + parameter(d, "L2");
    // The bump is over after about 0.6 s; 4 s leave the slowest closed-loop mode (Re λ ≈ −1.5
    // for the output feedback of the elimination form) time to settle.
    let (t_end, dt) = (4.0, 5e-4);
    let passive = bump::simulate(d, None, wheelbase, t_end, dt);
    let names = &d.state_space.performance.names;
    let index = |n: &str| names.iter().position(|m| m == n).unwrap();
    let seat = index("seat_acc");
    let travel: Vec<usize> = ["travel_RL", "travel_RR", "travel_FL", "travel_FR"]
        .iter()
        .map(|n| index(n))
        .collect();
    for (name, controller) in [
        ("state feedback", s.state_feedback_controller().unwrap()),
        ("output feedback", s.output_feedback_controller().unwrap()),
    ] {
        let r = bump::simulate(d, Some(&controller), wheelbase, t_end, dt);
        let force = r.peak_force.iter().copied().fold(0.0, f64::max);
        println!(
            "{name}: peak forces {:?} N, seat acc {:.3} (passive {:.3}) m/s², travel {:?}",
            r.peak_force, r.peak_output[seat], passive.peak_output[seat], r.peak_output
        );
        assert!(
            (200.0..=5000.0).contains(&force),
            "{name}: peak force {force} N is not a few kN"
        );
        assert!(
            r.peak_output[seat] < 0.3 * passive.peak_output[seat],
            "{name}: seat {} vs passive {}",
            r.peak_output[seat],
            passive.peak_output[seat]
        );
        for &i in &travel {
            assert!(
                r.peak_output[i] <= 1.25 * passive.peak_output[i],
                "{name}: {i}"
            );
        }
        assert!(
            r.final_state_norm < 1e-2 * passive.peak_output[travel[0]],
            "{name}: |x({t_end} s)| = {}",
            r.final_state_norm
        );
    }
}

/// The paper's Theorems 1 and 2 on the car: they run, each reported γ is verified, and the
/// report shows what they cost: huge gains, and accelerations (with the actuators' own
/// contribution) far above the passive car's.
#[test]
fn paper_designs_run_and_are_verified() {
    let s = paper();
    check_verified(s);
    let p = s.plant.plant.plant();
    assert_eq!(s.plant.performance, ["seat_acc", "pitch_acc", "roll_acc"]);
    assert!(p.d12().iter().all(|&v| v == 0.0) && p.d11().iter().all(|&v| v == 0.0));
    assert_eq!(p.ndisturbances(), 4);
    let sf = s.state_feedback.as_ref().unwrap();
    assert!(sf.design.gamma < 1e-2 * s.open_loop_hinf);
    assert!(sf.max_abs_gain > 1e6, "{}", sf.max_abs_gain);
    assert!(sf.physical_hinf > s.physical_open_loop_hinf);
    assert!(
        s.notes.iter().any(|n| n.contains("singular problem")),
        "{:?}",
        s.notes
    );
    // Theorem 2 as printed is singular (D₁₂ = 0, D₂₁ = 0): with some BLAS kernels Clarabel
    // ends its minimizing solve in a numerical failure. That design then fails on its own,
    // with the solver's status, and the state feedback above stands; where it solves, its
    // controller verifies.
    // Both closed loops keep the decay-rate floor of the paper's designs (a tenth of the open
    // loop's slowest decay rate, 0.065 1/s), far from the accuracy of the eigenvalues
    // (~1e-4), so that whether they count as stable does not depend on the BLAS kernel.
    let floor = ridegen::control::backoff_decay_rate(p.a()).unwrap();
    assert!((0.06..0.07).contains(&floor), "{floor}");
    assert!(
        sf.design.closed_loop_max_real <= -floor,
        "{}",
        sf.design.closed_loop_max_real
    );
    match s.output_feedback.as_ref().unwrap() {
        Ok(of) => {
            assert!(
                of.design.closed_loop_max_real <= -floor,
                "{}",
                of.design.closed_loop_max_real
            );
            assert!(of.design.gamma < s.open_loop_hinf);
            // Built from the solution at (1 + δ)γ₀ or the next level, √10·γ₀ (the γ of a
            // solution at a level may end below γ₀, which does not bound a singular problem).
            assert!(
                of.design.gamma <= of.design.gamma_reached * 1.01 * 10f64.sqrt(),
                "γ {} from γ₀ {}",
                of.design.gamma,
                of.design.gamma_reached
            );
            assert!(of.design.closed_loop_norm <= of.design.gamma);
            assert!(
                of.design.dc.iter().all(|&v| v == 0.0),
                "Theorem 2 has u = Cc xc"
            );
        }
        Err(e) => {
            let text = e.to_string();
            assert!(
                text.contains("Theorem 2") && text.contains("Clarabel"),
                "{text}"
            );
        }
    }
}

/// Theorem 1 with a gain bound: γ grows as the bound tightens (Remark 1's trade-off).
#[test]
fn paper_gamma_rises_as_the_gain_bound_falls() {
    let d = &car();
    let bounds = [5e6, 5e5, 5e4];
    let points = ridegen::synthesis::gain_sweep(
        d,
        Formulation::Paper,
        &d.synthesis,
        &StateFeedbackOptions::default(),
        &bounds,
    )
    .unwrap();
    let gammas: Vec<f64> = points
        .iter()
        .map(|p| p.outcome.as_ref().expect("bounded designs solve").gamma)
        .collect();
    for (p, g) in points.iter().zip(&gammas) {
        let v = p.outcome.as_ref().unwrap();
        assert!(v.gain_norm <= p.bound * (1.0 + 1e-6));
        assert!(v.verified_hinf <= g * (1.0 + 1e-4));
    }
    assert!(gammas[0] < gammas[1] && gammas[1] < gammas[2], "{gammas:?}");
}

/// The realizable state feedback with a binding gain bound (the LMI route; the Riccati gain
/// has ‖K‖₂ = 4.48e4): each bound met, γ rising as the bound tightens. With the bound's LMI
/// unweighted only, the minimizing point at 1e4 broke the bound (‖K‖₂ = 1.57e4, γ* = 131.1
/// below the bounded optimum 137.5) and the solve at the back-off level failed (Clarabel's
/// `InsufficientProgress` or `NumericalError`, by OpenBLAS kernel).
#[test]
fn realizable_gamma_rises_as_the_gain_bound_falls() {
    let d = &car();
    let bounds = [2e4, 1e4, 3e3];
    let points = ridegen::synthesis::gain_sweep(
        d,
        Formulation::Realizable,
        &d.synthesis,
        &StateFeedbackOptions::default(),
        &bounds,
    )
    .unwrap();
    let mut gammas = Vec::new();
    for p in &points {
        let v = p.outcome.as_ref().expect("bounded designs solve");
        assert!(v.gain_norm <= p.bound, "{} > {}", v.gain_norm, p.bound);
        assert!(v.verified_hinf <= v.gamma);
        gammas.push(v.gamma);
    }
    assert!(gammas[0] < gammas[1] && gammas[1] < gammas[2], "{gammas:?}");
}

const QUARTER_SYNTHESIS: &str = r#"
[synthesis]
[synthesis.output_weights]
tyre_defl = 0
[synthesis.control_weights]
f = 1e-3
[synthesis.sensor_noise]
susp_defl = 0.01
body_vel = 0.01
"#;

fn quarter_car_text(synthesis: &str) -> String {
    let text = spec_fixtures::quarter_car_without_synthesis();
    format!("{text}\n{synthesis}")
}

/// Without gain bound and decay rate, output feedback cannot do better than state feedback,
/// whose LMI γ matches the Riccati optimum.
#[test]
fn output_feedback_gamma_is_at_least_the_state_feedback_gamma() {
    let d = derive_text(&quarter_car_text(QUARTER_SYNTHESIS)).unwrap();
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    check_verified(&s);
    let sf = s.state_feedback.as_ref().unwrap().design.gamma;
    let of = s
        .output_feedback
        .as_ref()
        .unwrap()
        .as_ref()
        .unwrap()
        .design
        .gamma;
    assert!(of >= sf * (1.0 - 1e-4), "OF γ = {of} < SF γ = {sf}");
    let p = s.plant.plant.plant();
    let ric = hinf_state_feedback_optimal(p, &GammaIterationOptions::default()).unwrap();
    assert!(
        (sf - ric.gamma).abs() < 1e-2 * ric.gamma,
        "{sf} vs {}",
        ric.gamma
    );
    // Noisier sensors make output feedback worse, never better.
    let noisy = QUARTER_SYNTHESIS
        .replace("susp_defl = 0.01", "susp_defl = 0.1")
        .replace("body_vel = 0.01", "body_vel = 0.1");
    let d2 = derive_text(&quarter_car_text(&noisy)).unwrap();
    let s2 = synthesize(&d2, Formulation::Realizable).unwrap();
    let of2 = s2
        .output_feedback
        .as_ref()
        .unwrap()
        .as_ref()
        .unwrap()
        .design
        .gamma;
    assert!(of2 >= of * (1.0 - 1e-4), "{of2} < {of}");
}

#[test]
fn d22_is_handled_by_the_output_feedback() {
    // Measure the body acceleration, which depends on the actuator force (D22 ≠ 0).
    let text = quarter_car_text(QUARTER_SYNTHESIS).replace(
        "[[measured_outputs]]\nname = \"body_vel\"\nexpr = \"der(z_s)\"",
        "[[measured_outputs]]\nname = \"body_vel\"\nexpr = \"der(z_s, 2)\"",
    );
    let d = derive_text(&text).unwrap();
    assert!(d.state_space.measured.d_u.iter().any(|&v| v != 0.0));
    let plant = generalized_plant(&d, Formulation::Realizable, &d.synthesis).unwrap();
    let design = hinf_output_feedback_lmi(&plant.plant, &OutputFeedbackOptions::default()).unwrap();
    let cl = plant
        .plant
        .closed_loop(&design.ac, &design.bc, &design.cc, &design.dc)
        .unwrap();
    let norm = ridegen::control::hinf_norm(&cl).unwrap().value;
    assert!(norm <= design.gamma * (1.0 + 1e-4));
    assert!((norm - design.closed_loop_norm).abs() <= 1e-6 * norm);
}

const OSCILLATORS: &str = r#"
[model]
name = "two_oscillators"

[parameters]
m = { value = 1.0, positive = true }
k = { value = 4.0, positive = true }
c = { value = 0.5, positive = true }

[[coordinates]]
name = "x1"
[[coordinates]]
name = "x2"
[[controls]]
name = "f"
[[disturbances]]
name = "d"

[[masses]]
mass = "m"
position = "x1"
[[masses]]
mass = "m"
position = "x2"
[[springs]]
stiffness = "k"
extension = "x1 - d"
[[springs]]
stiffness = "k"
extension = "x2 - d"
[[dampers]]
damping = "c"
extension = "x1"
[[actuators]]
force = "f"
along = "x1"

[[performance_outputs]]
name = "p1"
expr = "x1"
[[performance_outputs]]
name = "p2"
expr = "x2"
[[measured_outputs]]
name = "y1"
expr = "x1"

[synthesis.control_weights]
f = 0.1
"#;

#[test]
fn an_unreachable_undamped_mode_is_explained_before_any_solve() {
    // x2 is an undamped oscillator (λ = ±2j) that no actuator reaches.
    let d = derive_text(OSCILLATORS).unwrap();
    for f in [Formulation::Realizable, Formulation::Paper] {
        let e = synthesize(&d, f).unwrap_err();
        assert!(matches!(e, SynthesisError::NotStabilizable { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("not stabilizable"), "{text}");
        assert!(text.contains("x2"), "{text}");
        assert!(text.contains("2.0000e0j"), "{text}");
        assert!(e.is_input_error());
    }
}

#[test]
fn an_unseen_mode_is_explained_before_any_solve() {
    // The actuator now pushes on both masses, so x2 is reachable, but the only sensor sees x1
    // and nothing couples the two: x2's undamped oscillation stays unseen.
    let text = OSCILLATORS.replace(
        "[[actuators]]\nforce = \"f\"\nalong = \"x1\"",
        "[[actuators]]\nforce = \"f\"\nalong = \"x1 + x2\"",
    );
    let d = derive_text(&text).unwrap();
    // The output feedback fails on its own, before any solve; the state feedback is designed.
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    assert!(s.state_feedback.is_ok());
    let e = s.output_feedback.clone().unwrap().unwrap_err();
    assert!(matches!(e, SynthesisError::NotDetectable { .. }), "{e}");
    assert!(e.to_string().contains("x2"), "{e}");
    // State feedback alone is possible.
    let opts = SynthesisOptions {
        with_output_feedback: false,
        ..SynthesisOptions::default()
    };
    let s = synthesize_with(&d, Formulation::Realizable, &d.synthesis, &opts).unwrap();
    assert!(
        s.state_feedback
            .as_ref()
            .unwrap()
            .design
            .closed_loop_max_real
            < 0.0
    );
}

#[test]
fn an_unreachable_decay_rate_is_explained_before_any_solve() {
    // Damp x2 a little (Re λ = −0.05): stabilizable, but no actuator can make it decay at
    // 1/s.
    let text = OSCILLATORS.replace(
        "[[actuators]]",
        "[[dampers]]\ndamping = \"0.1\"\nextension = \"x2\"\n\n[[actuators]]",
    );
    let d = derive_text(&text).unwrap();
    let opts = SynthesisOptions {
        with_output_feedback: false,
        ..SynthesisOptions::default()
    };
    let s = synthesize_with(&d, Formulation::Realizable, &d.synthesis, &opts).unwrap();
    assert!(
        s.state_feedback
            .as_ref()
            .unwrap()
            .design
            .closed_loop_max_real
            > -0.06
    );
    let d = derive_text(&text.replace(
        "[synthesis.control_weights]",
        "[synthesis]\ndecay_rate = 1.0\n[synthesis.control_weights]",
    ))
    .unwrap();
    let e = synthesize(&d, Formulation::Realizable).unwrap_err();
    assert!(
        matches!(e, SynthesisError::NotStabilizable { decay_rate, .. } if decay_rate == 1.0),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains("decay rate 1/s") && text.contains("x2"),
        "{text}"
    );
    assert!(e.is_input_error());
}

/// A gain bound and a decay rate the actuator cannot meet together: Clarabel does not prove
/// infeasibility here, so the error says what it reports and what usually causes it.
#[test]
fn an_unattainable_bound_and_rate_fail_with_a_hint() {
    let text = quarter_car_text(QUARTER_SYNTHESIS).replace(
        "[synthesis]\n",
        "[synthesis]\ngain_bound = 1.0\ndecay_rate = 5.0\n",
    );
    let d = derive_text(&text).unwrap();
    // The state feedback (bound and rate together) fails on its own; the output feedback,
    // which has no gain bound, is designed.
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    assert!(s.output_feedback.as_ref().unwrap().is_ok());
    let e = s.state_feedback.clone().unwrap_err();
    assert!(matches!(&e, SynthesisError::StateFeedback { .. }), "{e}");
    // Clarabel proves the infeasibility, or (with other BLAS kernels or scalings) stops
    // without a certificate; either way the message says what usually causes it.
    let text = e.to_string();
    assert!(text.contains("Clarabel"), "{text}");
    assert!(text.contains("larger bound or a smaller rate"), "{text}");
    assert!(
        e.is_input_error() || text.contains("may be infeasible"),
        "{text}"
    );
}

#[test]
fn the_realizable_formulation_needs_control_weights() {
    let d = derive_text(&spec_fixtures::quarter_car_without_synthesis()).unwrap();
    let e = synthesize(&d, Formulation::Realizable).unwrap_err();
    assert!(
        matches!(
            e,
            SynthesisError::Plant(PlantError::MissingControlWeight { .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("[synthesis.control_weights]"), "{e}");
    // The paper formulation needs none.
    let s = synthesize(&d, Formulation::Paper).unwrap();
    check_verified(&s);
}

#[test]
fn synthesis_settings_are_checked_where_they_are_written() {
    let bad = |from: &str, to: &str| {
        ridegen::spec::from_str(
            Path::new("t.toml"),
            &quarter_car_text(&QUARTER_SYNTHESIS.replace(from, to)),
        )
        .unwrap_err()
        .to_string()
    };
    let e = bad("tyre_defl = 0", "tyre_defll = 0");
    assert!(
        e.contains("`tyre_defll` in [synthesis.output_weights] is not a performance output"),
        "{e}"
    );
    assert!(e.contains("did you mean `tyre_defl`?"), "{e}");
    assert!(e.starts_with("t.toml:"), "{e}");
    let e = bad("f = 1e-3", "f = 0.0");
    assert!(
        e.contains("`f` in [synthesis.control_weights] is 0; expected a number in [1e-12, 1e12]"),
        "{e}"
    );
    let e = bad("f = 1e-3", "g = 1e-3");
    assert!(e.contains("is not a control"), "{e}");
    let e = bad("body_vel = 0.01", "body_vel = -0.01");
    assert!(e.contains("expected 0 or a number in [1e-12, 1e12]"), "{e}");
    // Beyond twelve decades the blocks cannot be balanced: a clear error, not a solver's.
    let e = bad("f = 1e-3", "f = 1e300");
    assert!(
        e.contains(
            "`f` in [synthesis.control_weights] is 1e300; expected a number in [1e-12, 1e12]"
        ),
        "{e}"
    );
    let e = bad("body_vel = 0.01", "body_vel = 1e-13");
    assert!(e.contains("is 1e-13; expected 0 or a number"), "{e}");
    let e = bad("[synthesis]\n", "[synthesis]\ngain_bound = -3\n");
    assert!(e.contains("`gain_bound` in [synthesis] is -3"), "{e}");
    let e = bad("[synthesis]\n", "[synthesis]\npaper_outputs = []\n");
    assert!(e.contains("empty `paper_outputs`"), "{e}");
    let e = bad(
        "[synthesis]\n",
        "[synthesis]\npaper_outputs = [\"body_acc\", \"body_acc\"]\n",
    );
    assert!(e.contains("declared twice"), "{e}");
    let e = bad("[synthesis]\n", "[synthesis]\ngain_limit = 3\n");
    assert!(e.contains("unknown key `gain_limit`"), "{e}");
}

/// A model whose disturbances enter nowhere, or that declares none, has nothing for an H∞
/// design to attenuate: a clear error naming them (exit code 2), not a solver's failure.
#[test]
fn a_model_without_disturbance_is_refused_with_a_clear_error() {
    let text = quarter_car_text(QUARTER_SYNTHESIS);
    // The road enters through the tyre's extension only.
    let unused = text.replace("\"z_u - zr\"", "\"z_u\"");
    assert_ne!(unused, text, "the quarter car's tyre extension changed");
    let at = unused.find("\n[[disturbances]]\n").expect("a disturbance") + 1;
    let end = at + unused[at..].find("\n\n").expect("a blank line after it");
    let undeclared = format!("{}{}", &unused[..at], &unused[end..]);
    for (text, declared, why) in [
        (
            &unused,
            vec!["zr".to_string()],
            "`zr` enters neither the equations of motion nor the outputs",
        ),
        (&undeclared, vec![], "it declares none"),
    ] {
        let d = derive_text(text).unwrap();
        for formulation in [Formulation::Realizable, Formulation::Paper] {
            match synthesize(&d, formulation) {
                Err(e @ SynthesisError::NoDisturbance { .. }) => {
                    assert!(e.is_input_error());
                    let message = e.to_string();
                    assert!(message.contains(why), "{message}");
                    assert!(
                        message.contains("declare one in [[disturbances]]"),
                        "{message}"
                    );
                    assert!(
                        matches!(e, SynthesisError::NoDisturbance { declared: ref names, .. } if *names == declared)
                    );
                }
                other => panic!("{formulation:?}: {:?}", other.map(|_| ())),
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("no_road.toml");
    std::fs::write(&spec, &undeclared).unwrap();
    let out = ridegen(&["synth", spec.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with(&format!(
            "error: {}: `quarter_car` has no disturbance",
            spec.display()
        )),
        "{stderr}"
    );
}

/// The JSON layout of the issue, on the car's realizable designs.
#[test]
fn json_of_the_car_has_the_documented_keys() {
    let s = realizable();
    let doc = ridegen::export::synthesis_json("full_car_8dof_seat", None, s);
    for key in [
        "model",
        "formulation",
        "names",
        "plant",
        "passive_hinf",
        "state_feedback",
        "output_feedback",
        "notes",
    ] {
        assert!(doc.get(key).is_some(), "missing {key}");
    }
    let plant = &doc["plant"];
    for (key, rows, cols) in [
        ("A", 16, 16),
        ("B1", 16, 12),
        ("B2", 16, 5),
        ("C1", 13, 16),
        ("D11", 13, 12),
        ("D12", 13, 5),
        ("C2", 8, 16),
        ("D21", 8, 12),
        ("D22", 8, 5),
    ] {
        let m = plant[key].as_array().unwrap_or_else(|| panic!("{key}"));
        assert_eq!(m.len(), rows, "{key}");
        assert_eq!(m[0].as_array().unwrap().len(), cols, "{key}");
    }
    // Row-major and unscaled: entry (i, j) is A[(i, j)].
    let a = s.plant.plant.plant().a();
    assert_eq!(plant["A"][8][0].as_f64().unwrap(), a[(8, 0)]);
    let sf = &doc["state_feedback"];
    for key in [
        "gamma",
        "K",
        "verified_hinf",
        "max_real_eig",
        "max_abs_gain",
        "solver",
    ] {
        assert!(sf.get(key).is_some(), "state_feedback.{key}");
    }
    assert_eq!(sf["K"].as_array().unwrap().len(), 5);
    assert_eq!(sf["solver"]["status"], "Solved");
    let of = &doc["output_feedback"];
    for key in [
        "gamma",
        "Ac",
        "Bc",
        "Cc",
        "Dc",
        "verified_hinf",
        "max_real_eig",
        "solver",
    ] {
        assert!(of.get(key).is_some(), "output_feedback.{key}");
    }
    // The car's output feedback is the Riccati central controller: γ-iteration tests, no
    // LMI solver time.
    assert!(of["solver"]["iterations"].as_u64().unwrap() > 0);
    assert_eq!(of["method"], "Riccati central controller (DGKF)");
}

fn ridegen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ridegen"))
        .args(args)
        .output()
        .expect("ridegen runs")
}

#[test]
fn cli_synth_writes_json_and_fails_cleanly() {
    let dir = std::env::temp_dir().join(format!("ridegen-synth-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("quarter.toml");
    std::fs::write(&spec, quarter_car_text(QUARTER_SYNTHESIS)).unwrap();
    let spec = spec.to_str().unwrap();
    for formulation in ["realizable", "paper"] {
        let json = dir.join(format!("{formulation}.json"));
        let out = ridegen(&[
            "synth",
            spec,
            "--formulation",
            formulation,
            "--json",
            json.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("verified ‖T_zw‖∞"), "{stdout}");
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(doc["formulation"], formulation);
        assert!(doc["state_feedback"]["K"].is_array());
        assert!(doc["output_feedback"]["Ac"].is_array());
        assert_eq!(doc["plant"]["A"].as_array().unwrap().len(), 4);
    }
    // The sweep prints a table of γ against the bound.
    let out = ridegen(&["synth", spec, "--sweep"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(stdout.contains("γ against a bound ‖K‖₂ ≤ κ"), "{stdout}");
    assert_eq!(
        stdout
            .lines()
            .filter(|l| l.trim_start().starts_with(char::is_numeric))
            .count(),
        9,
        "{stdout}"
    );
    // A user error: exit code 2, a message, no JSON.
    let json = dir.join("none.json");
    let passive = dir.join("passive.toml");
    std::fs::write(&passive, spec_fixtures::quarter_car_without_synthesis()).unwrap();
    let out = ridegen(&[
        "synth",
        passive.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with(&format!(
            "error: {}: the realizable formulation needs a control weight",
            passive.display()
        )),
        "{stderr}"
    );
    assert!(!json.exists());
    // A failed state feedback (bound and rate that cannot be met): non-zero exit naming it,
    // and the JSON holds the output feedback that worked and the reason for the other.
    let infeasible = dir.join("infeasible.toml");
    std::fs::write(
        &infeasible,
        quarter_car_text(QUARTER_SYNTHESIS).replace(
            "[synthesis]\n",
            "[synthesis]\ngain_bound = 1.0\ndecay_rate = 5.0\n",
        ),
    )
    .unwrap();
    let out = ridegen(&[
        "synth",
        infeasible.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("larger bound or a smaller rate"),
        "{stderr}"
    );
    assert!(stderr.contains("state feedback"), "{stderr}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        doc["state_feedback"]["error"]
            .as_str()
            .unwrap()
            .contains("gain_bound")
    );
    assert!(doc["output_feedback"]["Ac"].is_array());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The road → body acceleration response of a closed loop at `omega` (rad/s): C (jωI − A)⁻¹ b + d
/// for the first output and the first disturbance, evaluated here, apart from the library.
fn response_at(cl: &ridegen::control::StateSpace, omega: f64) -> f64 {
    use nalgebra::Complex;
    let n = cl.nstates();
    let complex = |m: &nalgebra::DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let resolvent = nalgebra::DMatrix::<Complex<f64>>::identity(n, n) * Complex::new(0.0, omega)
        - complex(cl.a());
    let x = resolvent
        .lu()
        .solve(&complex(&cl.b().columns(0, 1).into_owned()))
        .expect("no pole at the tyre-hop frequency");
    let g = complex(&cl.c().rows(0, 1).into_owned()) * x
        + complex(&cl.d().view((0, 0), (1, 1)).into_owned());
    g[(0, 0)].norm()
}

/// The quarter car's invariant point: at the tyre-hop frequency ω = √(k_t/m_u) (no tyre
/// damping) the wheel's equation leaves m_s z̈_s = k_t z_r whatever force acts between body and
/// wheel, so no suspension controller changes the body acceleration there, and no γ on the road
/// → body acceleration channel can be below k_t/m_s. A physical check of the designs, apart
/// from every solver: on quarter cars over a range of masses and tyres, each closed loop (state
/// and output feedback) has |T(jω)| = k_t/m_s, and each γ and verified norm is at least that.
#[test]
fn no_design_beats_the_quarter_cars_invariant_point() {
    let base = spec_fixtures::quarter_car_without_synthesis();
    for (m_s, m_u, k_t) in [
        (300.0, 40.0, 190_000.0),
        (250.0, 30.0, 150_000.0),
        (450.0, 60.0, 250_000.0),
    ] {
        let text = base
            .replace("m_s = { value = 300,", &format!("m_s = {{ value = {m_s},"))
            .replace("m_u = { value = 40,", &format!("m_u = {{ value = {m_u},"))
            .replace(
                "k_t = { value = 190000,",
                &format!("k_t = {{ value = {k_t},"),
            );
        let d = derive_text(&format!("{text}\n{QUARTER_SYNTHESIS}")).unwrap();
        assert_eq!(
            parameter(&d, "m_s"),
            m_s,
            "the fixture's parameter lines changed"
        );
        assert_eq!(parameter(&d, "m_u"), m_u);
        assert_eq!(parameter(&d, "k_t"), k_t);
        let s = synthesize(&d, Formulation::Realizable).unwrap();
        check_verified(&s);
        let (invariant, omega) = (k_t / m_s, (k_t / m_u).sqrt());
        let p = s.plant.plant.plant();
        // The first performance output is the body acceleration at weight 1, the first
        // disturbance the road height.
        assert_eq!(s.plant.performance[0], "body_acc");
        assert_eq!(s.plant.performance_weights[0], 1.0);
        let passive = response_at(&p.open_loop(), omega);
        let sf = &s.state_feedback.as_ref().unwrap().design;
        let of = &s.output_feedback.as_ref().unwrap().as_ref().unwrap().design;
        let closed = [
            ("passive", passive),
            (
                "state feedback",
                response_at(&p.closed_loop(&sf.k).unwrap(), omega),
            ),
            (
                "output feedback",
                response_at(
                    &s.plant
                        .plant
                        .closed_loop(&of.ac, &of.bc, &of.cc, &of.dc)
                        .unwrap(),
                    omega,
                ),
            ),
        ];
        for (what, value) in closed {
            // The identity is exact; the response is evaluated through a 4- to 8-state resolvent
            // near a lightly damped mode, so 1e-8 relative is rounding with room to spare.
            assert!(
                (value - invariant).abs() <= 1e-8 * invariant,
                "{what} at m_s = {m_s}, m_u = {m_u}, k_t = {k_t}: |T(jω)| = {value}, k_t/m_s = {invariant}"
            );
        }
        for (what, gamma, verified) in [
            ("state feedback", sf.gamma, sf.closed_loop_norm),
            ("output feedback", of.gamma, of.closed_loop_norm),
        ] {
            assert!(
                verified >= invariant * (1.0 - 1e-9) && gamma >= verified,
                "{what}: γ = {gamma}, verified {verified} against the invariant point {invariant}"
            );
        }
    }
}
