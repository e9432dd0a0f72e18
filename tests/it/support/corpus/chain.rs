//! Random chains of masses: a spring and a damper between neighbours and from the first mass
//! to a base, further springs and dampers from random masses to the fixed ground, one or more
//! actuators at random masses (to the ground or between neighbours), a disturbance entering
//! through the base's spring and damper (base motion: outputs that see it have feedthrough)
//! or as a force on a random mass, or both, performance outputs with and without
//! feedthrough, and one or more noisy sensors.
//!
//! Every link carries a damper, so the dissipation is positive definite in the velocities and
//! every open-loop mode is strictly stable: any actuator and sensor placement is stabilizable
//! and detectable.

use super::spec::{Rng, SpecText};

/// A random chain of `n` masses.
pub fn random_chain(n: usize, r: &mut Rng) -> SpecText {
    let mut s = SpecText::new("chain");
    let x = |i: usize| format!("x{i}");
    let base_motion = r.chance(0.7);
    let force_disturbance = !base_motion || r.chance(0.3);
    if base_motion {
        s.disturbance("zr");
    }
    for i in 1..=n {
        s.coordinate(&x(i));
        s.parameter(&format!("m{i}"), r.between(0.5, 5.0));
        s.parameter(&format!("k{i}"), r.between(500.0, 5000.0));
        s.parameter(&format!("c{i}"), r.between(2.0, 30.0));
        s.mass(&format!("m{i}"), &x(i));
        // Link i joins mass i to mass i − 1 (to the base for i = 1).
        let below = if i == 1 {
            if base_motion {
                "zr".to_string()
            } else {
                "0".to_string()
            }
        } else {
            x(i - 1)
        };
        let extension = if below == "0" {
            x(i)
        } else {
            format!("{} - {below}", x(i))
        };
        s.spring_damper(&format!("k{i}"), Some(&format!("c{i}")), &extension);
        if i > 1 && r.chance(0.25) {
            s.parameter(&format!("kg{i}"), r.between(200.0, 3000.0));
            let damper = r.chance(0.5).then(|| format!("cg{i}"));
            if let Some(c) = &damper {
                s.parameter(c, r.between(1.0, 20.0));
            }
            s.spring_damper(&format!("kg{i}"), damper.as_deref(), &x(i));
        }
    }
    if force_disturbance {
        let at = r.int(1, n);
        s.disturbance("fd");
        s.actuator("fd", &x(at));
    }
    // Actuators at distinct random masses, each to the ground or to the mass below.
    let actuators = r.int(1, n.min(3));
    let mut at: Vec<usize> = Vec::new();
    while at.len() < actuators {
        let i = r.int(1, n);
        if !at.contains(&i) {
            at.push(i);
        }
    }
    for (j, &i) in at.iter().enumerate() {
        let u = format!("u{}", j + 1);
        s.control(&u);
        let along = if i > 1 && r.chance(0.5) {
            format!("{} - {}", x(i), x(i - 1))
        } else {
            x(i)
        };
        s.actuator(&u, &along);
        s.control_weight(&u, r.between(1e-3, 1e-1));
    }
    // Performance outputs: accelerations (feedthrough from the forces on that mass, and from
    // the base on the first), positions relative to the base (feedthrough of zr) or absolute.
    let outputs = r.int(1, 3);
    for j in 1..=outputs {
        let i = r.int(1, n);
        let weight = r.between(0.1, 10.0);
        match r.int(0, 2) {
            0 => s.performance(&format!("acc{j}"), &format!("der({}, 2)", x(i)), weight),
            1 if base_motion => s.performance(
                &format!("rel{j}"),
                &format!("{} - zr", x(i)),
                100.0 * weight,
            ),
            _ => s.performance(&format!("pos{j}"), &x(i), 100.0 * weight),
        }
    }
    // Sensors: positions (relative to the base, which has feedthrough of zr, or absolute) and
    // velocities of random masses, each with noise.
    let sensors = r.int(1, 3);
    for j in 1..=sensors {
        let i = r.int(1, n);
        let noise = r.between(1e-3, 0.1);
        match r.int(0, 2) {
            0 => s.measured(&format!("vel{j}"), &format!("der({})", x(i)), noise),
            1 if base_motion => s.measured(&format!("gap{j}"), &format!("{} - zr", x(i)), noise),
            _ => s.measured(&format!("at{j}"), &x(i), noise),
        }
    }
    s
}
