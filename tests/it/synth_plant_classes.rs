//! The plant classes on which the synthesis used to fail (issue "Synthesis that works on every
//! well-posed plant"), as regression tests: each must give a verified state feedback and
//! output feedback, with γ ≥ the verified closed-loop norm.

use crate::support::derive_text;
use crate::support::spec_fixtures;

use ridegen::control::hinf_norm;
use ridegen::synthesis::{Formulation, Synthesis, synthesize};

/// Both designs succeeded, and each γ bounds its independently recomputed closed-loop norm.
fn check_both_verified(s: &Synthesis, what: &str) {
    let p = &s.plant.plant;
    let sf = s
        .state_feedback
        .as_ref()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let of = s
        .output_feedback
        .as_ref()
        .expect("measured outputs")
        .as_ref()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let sf_norm = hinf_norm(&p.plant().closed_loop(&sf.design.k).unwrap())
        .unwrap()
        .value;
    assert!(sf_norm <= sf.design.gamma, "{what}: SF {sf_norm} > γ");
    let d = &of.design;
    let of_norm = hinf_norm(&p.closed_loop(&d.ac, &d.bc, &d.cc, &d.dc).unwrap())
        .unwrap()
        .value;
    assert!(of_norm <= d.gamma, "{what}: OF {of_norm} > γ");
    assert!(sf.design.gamma >= sf.design.gamma_reached && d.gamma >= d.gamma_reached);
}

fn quarter_car(extra: &str) -> String {
    format!(
        "{}\n{extra}",
        spec_fixtures::quarter_car_without_synthesis()
    )
}

/// `specs/quarter_car.toml` with a control weight only: the tyre-deflection output gives road
/// feedthrough (D₁₁ ≠ 0) and the sensors are noise-free (D₂₁ = 0, a singular problem).
#[test]
fn a_quarter_car_with_feedthrough_and_noise_free_sensors() {
    let d = derive_text(&quarter_car("[synthesis.control_weights]\nf = 1e-3\n"));
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    assert!(s.plant.plant.plant().d11().iter().any(|&v| v != 0.0));
    check_both_verified(&s, "quarter car, D11 ≠ 0");
}

/// Performance outputs without feedthrough (suspension and tyre deflection, effort): the LMI
/// once claimed a γ below the verified norm; the design backs off and verifies.
#[test]
fn a_quarter_car_without_feedthrough() {
    let d = derive_text(&quarter_car(
        "[synthesis]\n[synthesis.output_weights]\nbody_acc = 0\n\
         [synthesis.control_weights]\nf = 1e-3\n\
         [synthesis.sensor_noise]\nsusp_defl = 0.01\nbody_vel = 0.01\n",
    ));
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    check_both_verified(&s, "quarter car, no feedthrough");
}

/// A pitch-plane half car with a driver's seat, tyre damping, a decay rate and six weighted
/// outputs.
#[test]
fn a_half_car_with_a_seat_tyre_damping_and_a_decay_rate() {
    let text = r#"
[model]
name = "half_car_seat"

[parameters]
m_s = { value = 700, positive = true }
I_y = { value = 1100, positive = true }
m_f = { value = 40, positive = true }
m_r = { value = 45, positive = true }
m_seat = { value = 80, positive = true }
L_f = { value = 1.2, positive = true }
L_r = { value = 1.4, positive = true }
L_seat = { value = 0.3 }
k_f = { value = 25000, positive = true }
k_r = { value = 22000, positive = true }
c_f = { value = 1500, positive = true }
c_r = { value = 1400, positive = true }
k_t = { value = 200000, positive = true }
c_t = { value = 150, positive = true }
k_seat = { value = 9000, positive = true }
c_seat = { value = 500, positive = true }

[[coordinates]]
name = "z_s"
[[coordinates]]
name = "theta"
[[coordinates]]
name = "z_f"
[[coordinates]]
name = "z_r"
[[coordinates]]
name = "z_seat"

[[controls]]
name = "f_f"
[[controls]]
name = "f_r"
[[controls]]
name = "f_seat"

[[disturbances]]
name = "zr_f"
[[disturbances]]
name = "zr_r"

[definitions]
d_f = "z_s - L_f*theta - z_f"
d_r = "z_s + L_r*theta - z_r"
d_seat = "z_seat - z_s + L_seat*theta"

[[masses]]
mass = "m_s"
position = "z_s"
[[inertias]]
inertia = "I_y"
angle = "theta"
[[masses]]
mass = "m_f"
position = "z_f"
[[masses]]
mass = "m_r"
position = "z_r"
[[masses]]
mass = "m_seat"
position = "z_seat"

[[springs]]
stiffness = "k_f"
extension = "d_f"
[[springs]]
stiffness = "k_r"
extension = "d_r"
[[springs]]
stiffness = "k_t"
extension = "z_f - zr_f"
[[springs]]
stiffness = "k_t"
extension = "z_r - zr_r"
[[springs]]
stiffness = "k_seat"
extension = "d_seat"

[[dampers]]
damping = "c_f"
extension = "d_f"
[[dampers]]
damping = "c_r"
extension = "d_r"
[[dampers]]
damping = "c_t"
extension = "z_f - zr_f"
[[dampers]]
damping = "c_t"
extension = "z_r - zr_r"
[[dampers]]
damping = "c_seat"
extension = "d_seat"

[[actuators]]
force = "f_f"
along = "d_f"
[[actuators]]
force = "f_r"
along = "d_r"
[[actuators]]
force = "f_seat"
along = "d_seat"

[[performance_outputs]]
name = "seat_acc"
expr = "der(z_seat, 2)"
[[performance_outputs]]
name = "pitch_acc"
expr = "der(theta, 2)"
[[performance_outputs]]
name = "travel_f"
expr = "d_f"
[[performance_outputs]]
name = "travel_r"
expr = "d_r"
[[performance_outputs]]
name = "seat_travel"
expr = "d_seat"
[[performance_outputs]]
name = "tyre_f"
expr = "z_f - zr_f"

[[measured_outputs]]
name = "defl_f"
expr = "d_f"
[[measured_outputs]]
name = "defl_r"
expr = "d_r"
[[measured_outputs]]
name = "seat_defl"
expr = "d_seat"
[[measured_outputs]]
name = "pitch_rate"
expr = "der(theta)"

[synthesis]
decay_rate = 0.5

[synthesis.output_weights]
seat_acc = 1.0
pitch_acc = 0.1
travel_f = 30
travel_r = 30
seat_travel = 30
tyre_f = 10

[synthesis.control_weights]
f_f = 1e-3
f_r = 1e-3
f_seat = 1e-3

[synthesis.sensor_noise]
defl_f = 0.05
defl_r = 0.05
seat_defl = 0.05
pitch_rate = 0.05
"#;
    let d = derive_text(text);
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    check_both_verified(&s, "half car with seat");
    let sf = s.state_feedback.as_ref().unwrap();
    let of = s.output_feedback.as_ref().unwrap().as_ref().unwrap();
    assert!(sf.design.closed_loop_max_real <= -0.5);
    assert!(of.design.closed_loop_max_real <= -0.5);
}

/// A chain of `n` masses on springs and dampers, excited by the ground under the first mass,
/// one actuator between the ground and the first mass, one measured output (the first
/// spring's deflection, with noise).
fn chain(n: usize) -> String {
    let mut t = String::from("[model]\nname = \"chain\"\n\n[parameters]\n");
    for i in 1..=n {
        let m = 1.0 + 0.1 * i as f64;
        let k = 1000.0 * (1.0 + 0.05 * i as f64);
        t.push_str(&format!(
            "m{i} = {{ value = {m}, positive = true }}\nk{i} = {{ value = {k}, positive = true }}\nc{i} = {{ value = 2.0, positive = true }}\n"
        ));
    }
    for i in 1..=n {
        t.push_str(&format!("\n[[coordinates]]\nname = \"x{i}\"\n"));
    }
    t.push_str("\n[[controls]]\nname = \"f\"\n\n[[disturbances]]\nname = \"zr\"\n");
    for i in 1..=n {
        let below = if i == 1 {
            "zr".to_string()
        } else {
            format!("x{}", i - 1)
        };
        t.push_str(&format!(
            "\n[[masses]]\nmass = \"m{i}\"\nposition = \"x{i}\"\n\
             [[springs]]\nstiffness = \"k{i}\"\nextension = \"x{i} - {below}\"\n\
             [[dampers]]\ndamping = \"c{i}\"\nextension = \"x{i} - {below}\"\n"
        ));
    }
    t.push_str(&format!(
        "\n[[actuators]]\nforce = \"f\"\nalong = \"x1\"\n\n\
         [[performance_outputs]]\nname = \"top_acc\"\nexpr = \"der(x{n}, 2)\"\n\
         [[performance_outputs]]\nname = \"top_pos\"\nexpr = \"x{n} - zr\"\n\n\
         [[measured_outputs]]\nname = \"defl\"\nexpr = \"x1 - zr\"\n\n\
         [synthesis]\n[synthesis.control_weights]\nf = 1e-2\n\
         [synthesis.sensor_noise]\ndefl = 0.01\n"
    ));
    t
}

/// A 20-mass spring–damper chain with one actuator and one measured output (40 states).
#[test]
fn a_twenty_mass_chain_with_one_actuator_and_one_sensor() {
    let d = derive_text(&chain(20));
    let s = synthesize(&d, Formulation::Realizable).unwrap();
    assert_eq!(s.plant.plant.plant().nstates(), 40);
    check_both_verified(&s, "20-mass chain");
}
