//! Random upright pendulums on a cart: a cart (optionally on a spring to a wall, with
//! friction) driven by a force, carrying a rod with a bob, the angle θ measured from upright
//! so that the equilibrium search, which starts at q = 0, finds the upright position. Open-loop
//! unstable (the pendulum falls); disturbed by a force on the cart and by a horizontal push
//! at the bob (wind), measured by the cart's position and the rod's angle (and maybe rates).
//!
//! The bob at (x + l sin θ, l cos θ) is two `[[masses]]` entries (one per direction), its
//! weight a `[[gravity]]` entry at height l cos θ: the exact geometry, linearized by the
//! library about θ = 0.

use super::spec::{Rng, SpecText};

/// A random pendulum on a cart.
pub fn random_pendulum(r: &mut Rng) -> SpecText {
    let mut s = SpecText::new("cart_pendulum");
    s.parameter("M", r.between(0.5, 5.0));
    s.parameter("m", r.between(0.1, 1.0));
    s.parameter("l", r.between(0.2, 1.0));
    s.parameter("g", 9.81);
    s.coordinate("x");
    s.coordinate("th");
    s.control("F");
    s.disturbance("fd");
    s.disturbance("wind");
    s.definition("bob_x", "x + l*sin(th)");
    s.definition("bob_y", "l*cos(th)");
    s.mass("M", "x");
    s.mass("m", "bob_x");
    s.mass("m", "bob_y");
    s.element("gravity", &[("mass", "m"), ("height", "bob_y")]);
    if r.chance(0.5) {
        // The rod's own inertia about the pivot.
        s.parameter("J_rod", r.between(1e-3, 5e-2));
        s.element("inertias", &[("inertia", "J_rod"), ("angle", "th")]);
    }
    if r.chance(0.3) {
        s.parameter("k_wall", r.between(1.0, 50.0));
        s.element("springs", &[("stiffness", "k_wall"), ("extension", "x")]);
    }
    if r.chance(0.7) {
        s.parameter("c_cart", r.between(0.05, 5.0));
        s.element("dampers", &[("damping", "c_cart"), ("extension", "x")]);
    }
    if r.chance(0.5) {
        s.parameter("c_pivot", r.between(1e-4, 0.05));
        s.element("dampers", &[("damping", "c_pivot"), ("extension", "th")]);
    }
    s.actuator("F", "x");
    s.actuator("fd", "x");
    s.actuator("wind", "bob_x");
    s.control_weight("F", r.between(1e-3, 1.0));
    // The cart's position is always weighted: without a wall spring it is a pure integrator,
    // which a performance output must see for the problem to be regular.
    s.performance("cart", "x", r.between(0.3, 10.0));
    s.performance("angle", "th", r.between(0.3, 10.0));
    if r.chance(0.5) {
        s.performance("bob", "bob_x", r.between(0.3, 10.0));
    }
    s.measured("cart_pos", "x", r.between(1e-4, 1e-2));
    s.measured("angle", "th", r.between(1e-4, 1e-2));
    if r.chance(0.3) {
        s.measured("angle_rate", "der(th)", r.between(1e-3, 0.1));
    }
    s
}
