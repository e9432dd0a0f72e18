//! Spec text written by the generators: a builder that keeps each TOML section apart (a table
//! such as `[parameters]` may be opened only once) and joins them in the order of the spec
//! format, and the seeded random stream every draw comes from.

use std::fmt::Write;

/// A deterministic stream (64-bit LCG, the top 53 bits): the same corpus on every machine.
pub struct Rng(u64);

impl Rng {
    /// The stream of `seed` for the generator `stream` (a different stream per plant class,
    /// so that adding a class does not change the others' plants).
    pub fn new(stream: u64, seed: u64) -> Rng {
        Rng((seed ^ stream.rotate_left(32)).wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Log-uniform in [lo, hi] (0 < lo ≤ hi): the scale of a physical parameter.
    pub fn between(&mut self, lo: f64, hi: f64) -> f64 {
        lo * (hi / lo).powf(self.unit())
    }

    /// Uniform in [lo, hi]: a signed length.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// An integer in lo..=hi.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        (lo + (self.unit() * (hi - lo + 1) as f64) as usize).min(hi)
    }
}

/// The sections of a spec, filled in any order, written in the order of the format.
#[derive(Default)]
pub struct SpecText {
    name: String,
    parameters: String,
    coordinates: String,
    inputs: String,
    definitions: String,
    elements: String,
    outputs: String,
    synthesis: String,
    output_weights: String,
    control_weights: String,
    sensor_noise: String,
}

impl SpecText {
    /// An empty spec of the model `name`.
    pub fn new(name: &str) -> SpecText {
        SpecText {
            name: name.to_string(),
            ..SpecText::default()
        }
    }

    /// A parameter with its value (written in full precision, `positive` when > 0).
    pub fn parameter(&mut self, name: &str, value: f64) {
        let positive = if value > 0.0 { ", positive = true" } else { "" };
        writeln!(
            self.parameters,
            "{name} = {{ value = {value:e}{positive} }}"
        )
        .unwrap();
    }

    /// Coordinates, in state order.
    pub fn coordinate(&mut self, name: &str) {
        writeln!(self.coordinates, "[[coordinates]]\nname = \"{name}\"").unwrap();
    }

    /// A control input.
    pub fn control(&mut self, name: &str) {
        writeln!(self.inputs, "[[controls]]\nname = \"{name}\"").unwrap();
    }

    /// A disturbance input.
    pub fn disturbance(&mut self, name: &str) {
        writeln!(self.inputs, "[[disturbances]]\nname = \"{name}\"").unwrap();
    }

    /// A named expression.
    pub fn definition(&mut self, name: &str, expr: &str) {
        writeln!(self.definitions, "{name} = \"{expr}\"").unwrap();
    }

    /// An element table: `kind` is `masses`, `springs`, …; `fields` its keys and expressions.
    pub fn element(&mut self, kind: &str, fields: &[(&str, &str)]) {
        writeln!(self.elements, "[[{kind}]]").unwrap();
        for (key, value) in fields {
            writeln!(self.elements, "{key} = \"{value}\"").unwrap();
        }
    }

    /// A mass at `position`.
    pub fn mass(&mut self, mass: &str, position: &str) {
        self.element("masses", &[("mass", mass), ("position", position)]);
    }

    /// A spring and, if `damping` is given, a damper on the same extension.
    pub fn spring_damper(&mut self, stiffness: &str, damping: Option<&str>, extension: &str) {
        self.element(
            "springs",
            &[("stiffness", stiffness), ("extension", extension)],
        );
        if let Some(c) = damping {
            self.element("dampers", &[("damping", c), ("extension", extension)]);
        }
    }

    /// A force (a control or a disturbance) doing work along `along`.
    pub fn actuator(&mut self, force: &str, along: &str) {
        self.element("actuators", &[("force", force), ("along", along)]);
    }

    /// A performance output with its weight (0 leaves it out of the design).
    pub fn performance(&mut self, name: &str, expr: &str, weight: f64) {
        writeln!(
            self.outputs,
            "[[performance_outputs]]\nname = \"{name}\"\nexpr = \"{expr}\""
        )
        .unwrap();
        writeln!(self.output_weights, "{name} = {weight:e}").unwrap();
    }

    /// A measured output with its sensor-noise level (0: noise-free).
    pub fn measured(&mut self, name: &str, expr: &str, noise: f64) {
        writeln!(
            self.outputs,
            "[[measured_outputs]]\nname = \"{name}\"\nexpr = \"{expr}\""
        )
        .unwrap();
        writeln!(self.sensor_noise, "{name} = {noise:e}").unwrap();
    }

    /// The weight ρ of a control's effort output.
    pub fn control_weight(&mut self, control: &str, weight: f64) {
        writeln!(self.control_weights, "{control} = {weight:e}").unwrap();
    }

    /// `[synthesis] decay_rate`.
    pub fn decay_rate(&mut self, alpha: f64) {
        writeln!(self.synthesis, "decay_rate = {alpha:e}").unwrap();
    }

    /// `[synthesis] gain_bound`.
    pub fn gain_bound(&mut self, kappa: f64) {
        writeln!(self.synthesis, "gain_bound = {kappa:e}").unwrap();
    }

    /// The spec file.
    pub fn text(&self) -> String {
        format!(
            "[model]\nname = \"{}\"\n\n[parameters]\n{}\n{}\n{}\n[definitions]\n{}\n{}\n{}\n\
             [synthesis]\n{}[synthesis.output_weights]\n{}[synthesis.control_weights]\n{}\
             [synthesis.sensor_noise]\n{}",
            self.name,
            self.parameters,
            self.coordinates,
            self.inputs,
            self.definitions,
            self.elements,
            self.outputs,
            self.synthesis,
            self.output_weights,
            self.control_weights,
            self.sensor_noise
        )
    }
}
