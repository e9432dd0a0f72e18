//! Random cars: quarter cars, pitch-plane half cars and full cars (heave, pitch, roll), each
//! half and full car with or without a driver's seat, with parameters drawn over the ranges
//! of passenger cars, tyre damping on or off, tyre-deflection outputs (the road's
//! feedthrough, D₁₁ ≠ 0) on or off, random output and control weights and sensor noise.

use super::spec::{Rng, SpecText};

/// Which car.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Car {
    /// Body and one wheel.
    Quarter,
    /// Body heave and pitch over a front and a rear wheel.
    Half,
    /// Body heave, pitch and roll over four wheels.
    Full,
}

/// One corner of a car: where it sits on the body (x forward, y left, both from the centre of
/// gravity) and its names.
struct Corner {
    tag: &'static str,
    x: f64,
    y: f64,
}

/// The body's vertical displacement at (x, y) for small angles (pitch θ nose up, roll φ left
/// side up), as an expression in the coordinates and the geometry parameters.
fn body_point(car: Car, x: &str, y: &str) -> String {
    match car {
        Car::Quarter => "z_s".to_string(),
        Car::Half => format!("z_s + {x}*theta"),
        Car::Full => format!("z_s + {x}*theta + {y}*phi"),
    }
}

/// A random car of the given kind; `seat` adds a driver's seat on its own spring, damper and
/// actuator (ignored for the quarter car).
pub fn random_car(car: Car, seat: bool, r: &mut Rng) -> SpecText {
    let seat = seat && car != Car::Quarter;
    let name = match (car, seat) {
        (Car::Quarter, _) => "quarter_car",
        (Car::Half, false) => "half_car",
        (Car::Half, true) => "half_car_seat",
        (Car::Full, false) => "full_car",
        (Car::Full, true) => "full_car_seat",
    };
    let mut s = SpecText::new(name);
    // The body's share of the car's mass and its inertias (a whole car: 900–2200 kg,
    // I_y 1200–4000 kg m², I_x 300–900 kg m²; half and quarter cars carry their share).
    let body = match car {
        Car::Quarter => r.between(200.0, 600.0),
        Car::Half => r.between(450.0, 1100.0),
        Car::Full => r.between(900.0, 2200.0),
    };
    s.parameter("m_s", body);
    s.parameter("g", 9.81);
    s.coordinate("z_s");
    let (front, rear) = (r.between(0.9, 1.7), r.between(1.0, 1.8));
    let (left, right) = (r.between(0.6, 0.9), r.between(0.6, 0.9));
    let corners: Vec<Corner> = match car {
        Car::Quarter => vec![Corner {
            tag: "",
            x: 0.0,
            y: 0.0,
        }],
        Car::Half => vec![
            Corner {
                tag: "_F",
                x: front,
                y: 0.0,
            },
            Corner {
                tag: "_R",
                x: -rear,
                y: 0.0,
            },
        ],
        Car::Full => vec![
            Corner {
                tag: "_FL",
                x: front,
                y: left,
            },
            Corner {
                tag: "_FR",
                x: front,
                y: -right,
            },
            Corner {
                tag: "_RL",
                x: -rear,
                y: left,
            },
            Corner {
                tag: "_RR",
                x: -rear,
                y: -right,
            },
        ],
    };
    if car != Car::Quarter {
        let i_y = match car {
            Car::Half => r.between(500.0, 2000.0),
            _ => r.between(1200.0, 4000.0),
        };
        s.parameter("I_y", i_y);
        s.coordinate("theta");
        s.element("inertias", &[("inertia", "I_y"), ("angle", "theta")]);
    }
    if car == Car::Full {
        s.parameter("I_x", r.between(300.0, 900.0));
        s.coordinate("phi");
        s.element("inertias", &[("inertia", "I_x"), ("angle", "phi")]);
    }
    s.mass("m_s", "z_s");
    s.element("gravity", &[("mass", "m_s"), ("height", "z_s")]);

    // Tyre damping on or off for the whole car, as a modelling choice.
    let tyre_damping = r.chance(0.5);
    // A weighted tyre deflection (road feedthrough) on or off for the whole car.
    let tyre_outputs = r.chance(0.5);
    let travel_weight = r.between(1.0, 100.0);
    for c in &corners {
        let t = c.tag;
        let (x, y) = (format!("x{t}"), format!("y{t}"));
        if car != Car::Quarter {
            s.parameter(&x, c.x);
        }
        if car == Car::Full {
            s.parameter(&y, c.y);
        }
        s.parameter(&format!("m_u{t}"), r.between(25.0, 70.0));
        s.parameter(&format!("k_s{t}"), r.between(1.2e4, 6e4));
        s.parameter(&format!("c_s{t}"), r.between(600.0, 5000.0));
        s.parameter(&format!("k_t{t}"), r.between(1.2e5, 3e5));
        s.coordinate(&format!("z_u{t}"));
        s.disturbance(&format!("zr{t}"));
        s.control(&format!("f{t}"));
        s.definition(
            &format!("d_s{t}"),
            &format!("{} - z_u{t}", body_point(car, &x, &y)),
        );
        s.definition(&format!("d_t{t}"), &format!("z_u{t} - zr{t}"));
        s.mass(&format!("m_u{t}"), &format!("z_u{t}"));
        s.element(
            "gravity",
            &[("mass", &format!("m_u{t}")), ("height", &format!("z_u{t}"))],
        );
        s.spring_damper(
            &format!("k_s{t}"),
            Some(&format!("c_s{t}")),
            &format!("d_s{t}"),
        );
        let tyre_c = format!("c_t{t}");
        if tyre_damping {
            s.parameter(&tyre_c, r.between(10.0, 500.0));
        }
        s.spring_damper(
            &format!("k_t{t}"),
            tyre_damping.then_some(tyre_c.as_str()),
            &format!("d_t{t}"),
        );
        s.actuator(&format!("f{t}"), &format!("d_s{t}"));
        s.control_weight(&format!("f{t}"), r.between(1e-4, 1e-2));
        s.performance(&format!("travel{t}"), &format!("d_s{t}"), travel_weight);
        let tyre_weight = if tyre_outputs {
            r.between(1.0, 100.0)
        } else {
            0.0
        };
        s.performance(&format!("tyre{t}"), &format!("d_t{t}"), tyre_weight);
        // Every corner's travel is measured (what suspension sensors give).
        s.measured(
            &format!("defl{t}"),
            &format!("d_s{t}"),
            r.between(1e-3, 0.1),
        );
    }
    s.performance("heave_acc", "der(z_s, 2)", r.between(0.3, 3.0));
    if r.chance(0.6) {
        s.measured("heave_vel", "der(z_s)", r.between(1e-3, 0.1));
    }
    if car != Car::Quarter {
        s.performance("pitch_acc", "der(theta, 2)", r.between(0.1, 3.0));
        if r.chance(0.6) {
            s.measured("pitch_rate", "der(theta)", r.between(1e-3, 0.1));
        }
    }
    if car == Car::Full {
        s.performance("roll_acc", "der(phi, 2)", r.between(0.1, 3.0));
        if r.chance(0.6) {
            s.measured("roll_rate", "der(phi)", r.between(1e-3, 0.1));
        }
    }
    if seat {
        // The seat sits on the body, a little behind to well ahead of the centre of gravity
        // (and on the left of a full car).
        s.parameter("x_seat", r.uniform(-0.3, 0.8));
        if car == Car::Full {
            s.parameter("y_seat", r.uniform(0.1, 0.5));
        }
        s.parameter("m_seat", r.between(50.0, 120.0));
        s.parameter("k_seat", r.between(4e3, 2.5e4));
        s.parameter("c_seat", r.between(200.0, 1500.0));
        s.coordinate("z_seat");
        s.control("f_seat");
        s.definition(
            "d_seat",
            &format!("z_seat - ({})", body_point(car, "x_seat", "y_seat")),
        );
        s.mass("m_seat", "z_seat");
        s.element("gravity", &[("mass", "m_seat"), ("height", "z_seat")]);
        s.spring_damper("k_seat", Some("c_seat"), "d_seat");
        s.actuator("f_seat", "d_seat");
        s.control_weight("f_seat", r.between(1e-4, 1e-2));
        s.performance("seat_acc", "der(z_seat, 2)", r.between(1.0, 10.0));
        s.performance("seat_travel", "d_seat", r.between(1.0, 100.0));
        s.measured("seat_defl", "d_seat", r.between(1e-3, 0.1));
    }
    s
}
