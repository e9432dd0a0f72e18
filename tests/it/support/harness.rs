//! Shared by the `codegen_*` tests: the models and controllers under test, the inputs every
//! harness feeds the generated code, and what the library computes for them.
//!
//! Each harness (C, Rust, Octave) prints lines `name v1 v2 …` (%.17g); [`parse`] reads them
//! and [`compare`] checks them against [`expected`].
#![allow(dead_code)]

use super::controllers::{lqr_gain, observer_controller};
use super::derive_text;
use nalgebra::{DMatrix, DVector};
use ridegen::codegen::{self, Controllers, GenerateOptions, GeneratedFile};
use ridegen::control::{Controller, tustin};
use ridegen::expr::{Atom, Expr, SymbolKind};
use ridegen::mechanics::{Derivation, NumericStateSpace};
use ridegen::sim::{ClosedLoop, Rk4};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// RK4 step of the closed-loop trajectories, s.
pub const STEP: f64 = 1e-3;
/// Number of closed-loop steps.
pub const STEPS: usize = 60;
/// Sample time of the discretized controller, s.
pub const SAMPLE_TIME: f64 = 2e-3;
/// Number of discrete controller samples.
pub const SAMPLES: usize = 20;

/// A double pendulum driven at its first joint: nonlinear, with a non-diagonal mass matrix.
pub const DOUBLE_PENDULUM: &str = r#"
[model]
name = "double_pendulum"
description = "Double pendulum with a torque at the first joint"
[parameters]
m1 = { value = 2.0, unit = "kg", description = "First mass" }
m2 = { value = 1.5, unit = "kg", description = "Second mass" }
L1 = { value = 0.7, unit = "m", description = "First rod" }
L2 = { value = 0.5, unit = "m", description = "Second rod" }
b = { value = 0.3, unit = "N m s/rad", description = "Joint damping" }
g = { value = 9.81, unit = "m/s^2", description = "Gravity" }
[[coordinates]]
name = "th1"
unit = "rad"
[[coordinates]]
name = "th2"
unit = "rad"
[[controls]]
name = "tau"
unit = "N m"
[[disturbances]]
name = "push"
unit = "N m"
[definitions]
x1 = "L1*sin(th1)"
y1 = "-L1*cos(th1)"
x2 = "x1 + L2*sin(th2)"
y2 = "y1 - L2*cos(th2)"
[[masses]]
mass = "m1"
position = "x1"
[[masses]]
mass = "m1"
position = "y1"
[[masses]]
mass = "m2"
position = "x2"
[[masses]]
mass = "m2"
position = "y2"
[[gravity]]
mass = "m1"
height = "y1"
[[gravity]]
mass = "m2"
height = "y2"
[[dampers]]
damping = "b"
extension = "th1"
[[dampers]]
damping = "b"
extension = "th2 - th1"
[generalized_forces]
th1 = "tau + push"
th2 = "push/2"
[[performance_outputs]]
name = "acc1"
expr = "der(th1, 2)"
[[performance_outputs]]
name = "tip_x"
expr = "x2"
[[measured_outputs]]
name = "angle1"
expr = "th1"
[[measured_outputs]]
name = "rate2"
expr = "der(th2)"
"#;

/// A cart (position `x`, which no force holds) carrying a mass on a progressive spring
/// (`y`, downwards): nonlinear, its equilibrium `y` moves with the parameters, and its operating point
/// fixes `x` without a trim input (the cart's static equation vanishes: nothing pushes it at
/// rest).
pub const CART_HANGING_MASS: &str = r#"
[model]
name = "cart_hanging"
description = "A mass on a progressive spring under a cart that rolls freely"
[parameters]
m_c = { value = 5.0, unit = "kg", description = "Cart" }
m = { value = 2.0, unit = "kg", description = "Hanging mass" }
k = { value = 400.0, unit = "N/m", description = "Spring" }
a = { value = 5.0, unit = "1/m", description = "Progression of the spring" }
c = { value = 8.0, unit = "N s/m", description = "Damper of the spring" }
c_x = { value = 3.0, unit = "N s/m", description = "Rolling resistance" }
g = { value = 9.81, unit = "m/s^2", description = "Gravity" }
[[coordinates]]
name = "x"
unit = "m"
[[coordinates]]
name = "y"
unit = "m"
[[controls]]
name = "f"
unit = "N"
[[controls]]
name = "f_y"
unit = "N"
[[disturbances]]
name = "push"
unit = "N"
[[masses]]
mass = "m_c + m"
position = "x"
[[masses]]
mass = "m"
position = "y"
[[springs]]
stiffness = "k"
extension = "y + a*y^2"
[[gravity]]
mass = "m"
height = "-y"
[[dampers]]
damping = "c"
extension = "y"
[[dampers]]
damping = "c_x"
extension = "x"
[generalized_forces]
x = "f"
y = "f_y + push"
[[performance_outputs]]
name = "acc_y"
expr = "der(y, 2)"
[[measured_outputs]]
name = "height"
expr = "y"
[[measured_outputs]]
name = "position"
expr = "x"
[operating_point]
name = "hanging"
fixed = { x = 0.0 }
"#;

/// A model under test, its generated files and its controllers.
pub struct Case {
    /// Short name (file and folder names).
    pub label: String,
    /// The spec text.
    pub text: String,
    /// The derivation.
    pub derivation: Derivation,
    /// The generated files, written under `dir`.
    pub files: Vec<GeneratedFile>,
    /// The output directory.
    pub dir: PathBuf,
    /// u = K x (LQR).
    pub state_feedback: Controller,
    /// An observer-based output feedback.
    pub output_feedback: Controller,
    /// A parameter the harnesses change, and its new value.
    pub changed: (String, f64),
    /// For a nonlinear model whose operating point depends on the parameters: a change that
    /// moves it, which the generated code must refuse (`check_equilibrium`, NaN matrices).
    pub rejected: Option<(String, f64)>,
    /// For a model whose generated code solves its operating point: a change at which the
    /// statics' Jacobian is singular, which the equilibrium solve must report as such (code
    /// 2, `Singular`, `ok` false with its reason; NaN matrices, or MATLAB's error).
    pub singular: Option<(String, f64)>,
    /// Length of w in the generated code.
    pub nd: usize,
    /// The robust state feedback of the spec's `[synthesis.robust]`, designed by the library
    /// (`Case::with_robust`): u = K x, or the dynamic state feedback of its filters.
    pub robust: Option<Controller>,
}

/// The spec files of `specs/`, by label.
pub fn spec_file(label: &str) -> String {
    std::fs::read_to_string(format!("specs/{label}.toml")).unwrap()
}

/// `text` with the value of parameter `name` set to `value`.
pub fn with_parameter(text: &str, name: &str, value: f64) -> String {
    let mut table: toml::Table = text.parse().unwrap();
    table
        .get_mut("parameters")
        .and_then(|v| v.as_table_mut())
        .and_then(|t| t.get_mut(name))
        .and_then(|v| v.as_table_mut())
        .unwrap_or_else(|| panic!("no parameter `{name}`"))
        .insert("value".into(), toml::Value::Float(value));
    toml::to_string(&table).unwrap()
}

/// Derives, designs the controllers and generates the code of a case into a fresh folder.
pub fn case(label: &str, text: &str, changed: (&str, f64), lqr_weight: f64) -> Case {
    let derivation = derive_text(text);
    let ss = &derivation.state_space;
    let (n, nu) = (ss.a.nrows(), ss.b.ncols());
    let k = lqr_gain(
        &ss.a,
        &ss.b,
        &DMatrix::identity(n, n),
        &(DMatrix::identity(nu, nu) * lqr_weight),
        &DMatrix::zeros(n, nu),
    );
    let output_feedback = observer_controller(
        &ss.a,
        &ss.b,
        &ss.measured.c,
        &ss.measured.d_u,
        &k,
        (1.0, 1e-4),
    );
    let state_feedback = Controller::StateFeedback { k };
    let dir = std::env::temp_dir().join(format!(
        "ridegen-codegen-{}-{label}-{}",
        std::process::id(),
        std::thread::current()
            .name()
            .unwrap_or("t")
            .replace("::", "-")
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let mut options = GenerateOptions::new(format!("{label}.toml"), "OUT");
    options.sample_time = Some(SAMPLE_TIME);
    let controllers = Controllers {
        state_feedback: Some(&state_feedback),
        output_feedback: Some(&output_feedback),
        robust: None,
    };
    let files =
        codegen::generate(&derivation, &controllers, &options).unwrap_or_else(|e| panic!("{e}"));
    codegen::update_dir(&dir, &files, &derivation.model.name).unwrap();
    let nd = derivation.model.disturbances.len()
        * if plan_includes_rates(&derivation, &controllers) {
            2
        } else {
            1
        };
    Case {
        label: label.to_string(),
        text: text.to_string(),
        derivation,
        files,
        dir,
        state_feedback,
        output_feedback,
        changed: (changed.0.to_string(), changed.1),
        rejected: None,
        singular: None,
        nd,
        robust: None,
    }
}

fn plan_includes_rates(d: &Derivation, controllers: &Controllers) -> bool {
    codegen::Plan::new(d, controllers, Some(SAMPLE_TIME))
        .unwrap()
        .includes_rates
}

impl Case {
    /// The case with the robust state feedback of its spec's `[synthesis.robust]` (designed
    /// and verified by the library, then exported as `generate` does) in its generated code.
    pub fn with_robust(mut self) -> Case {
        let spec = ridegen::spec::from_str(Path::new("test.toml"), &self.text).unwrap();
        let result = ridegen::synthesis::robust_design(&spec, &self.derivation)
            .unwrap_or_else(|e| panic!("{}: {e}", self.label));
        let robust = ridegen::synthesis::robust_controller(&self.derivation, &result)
            .unwrap_or_else(|e| panic!("{}: {e}", self.label));
        let mut options = GenerateOptions::new(format!("{}.toml", self.label), "OUT");
        options.sample_time = Some(SAMPLE_TIME);
        let controllers = Controllers {
            state_feedback: Some(&self.state_feedback),
            output_feedback: Some(&self.output_feedback),
            robust: Some(&robust),
        };
        self.files = codegen::generate(&self.derivation, &controllers, &options)
            .unwrap_or_else(|e| panic!("{e}"));
        let _ = std::fs::remove_dir_all(&self.dir);
        codegen::update_dir(&self.dir, &self.files, &self.derivation.model.name).unwrap();
        self.robust = Some(robust);
        self
    }

    /// The order of the robust state feedback (0: u = K x), if the case has one.
    pub fn robust_order(&self) -> Option<usize> {
        self.robust.as_ref().map(Controller::order)
    }

    /// The case with a parameter change its generated code must refuse.
    pub fn rejecting(mut self, name: &str, value: f64) -> Case {
        self.rejected = Some((name.to_string(), value));
        self
    }

    /// The case with a parameter change at which its generated equilibrium solve must find
    /// the statics' Jacobian singular.
    pub fn singular_at(mut self, name: &str, value: f64) -> Case {
        self.singular = Some((name.to_string(), value));
        self
    }

    /// Whether the generated code checks the operating point (`check_equilibrium`).
    pub fn checks_equilibrium(&self) -> bool {
        self.files
            .iter()
            .any(|f| f.contents.contains("check_equilibrium("))
    }

    pub fn name(&self) -> &str {
        &self.derivation.model.name
    }

    pub fn nx(&self) -> usize {
        self.derivation.state_space.a.nrows()
    }

    pub fn nu(&self) -> usize {
        self.derivation.state_space.b.ncols()
    }

    pub fn ny(&self) -> usize {
        self.derivation.state_space.measured.c.nrows()
    }

    pub fn order(&self) -> usize {
        self.output_feedback.order()
    }

    pub fn nonlinear(&self) -> bool {
        self.files
            .iter()
            .any(|f| f.contents.contains("nonlinear_dynamics("))
    }

    /// The test inputs.
    pub fn inputs(&self) -> Inputs {
        let (nx, nu, nd, ny) = (self.nx(), self.nu(), self.nd, self.ny());
        let sign = |i: usize| if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        Inputs {
            x0: (0..nx).map(|i| 0.01 * (i + 1) as f64 * sign(i)).collect(),
            u0: (0..nu)
                .map(|j| 10.0 * (j + 1) as f64 * sign(j + 1))
                .collect(),
            d0: (0..nd).map(|k| 0.002 * (k + 1) as f64).collect(),
            road: (0..STEPS)
                .map(|s| {
                    (0..nd)
                        .map(|k| 0.01 * (0.3 * s as f64 + k as f64).sin())
                        .collect()
                })
                .collect(),
            ys: (0..SAMPLES)
                .map(|s| {
                    (0..ny)
                        .map(|k| 0.001 * (0.5 * s as f64 + 2.0 * k as f64).cos())
                        .collect()
                })
                .collect(),
            absolute: self
                .derivation
                .linear
                .equilibrium
                .iter()
                .map(|q| q + 0.2)
                .chain((0..nx / 2).map(|i| 0.1 * (i + 1) as f64))
                .collect(),
            xs: (0..SAMPLES)
                .map(|s| {
                    (0..nx)
                        .map(|i| 0.001 * (0.4 * s as f64 + i as f64).sin())
                        .collect()
                })
                .collect(),
            xc0: (0..self.robust_order().unwrap_or(0))
                .map(|i| 0.003 * (i + 1) as f64 * sign(i + 1))
                .collect(),
        }
    }
}

/// One random evaluation of the nonlinear dynamics: parameter values and the state (in
/// `inputs.absolute`), controls (`u0`) and w (`d0`).
pub struct NonlinearSample {
    pub parameters: Vec<(String, f64)>,
    pub inputs: Inputs,
}

/// Samples of [`Case::nonlinear_samples`].
pub const NONLINEAR_SAMPLES: usize = 4;

impl Case {
    /// [`NONLINEAR_SAMPLES`] pseudo-random samples (a fixed linear congruential sequence, so
    /// every harness and the library see the same numbers): every parameter scaled by a factor
    /// in [0.8, 1.2], states in ±0.5 around the equilibrium (rates ±1), inputs ±10 and ±0.01.
    pub fn nonlinear_samples(&self) -> Vec<NonlinearSample> {
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let base = self.inputs();
        let n = self.nx() / 2;
        (0..NONLINEAR_SAMPLES)
            .map(|_| {
                let parameters = self
                    .derivation
                    .model
                    .parameters
                    .iter()
                    .map(|p| (p.name.clone(), p.value * (0.8 + 0.4 * next())))
                    .collect();
                let mut inputs = Inputs {
                    x0: base.x0.clone(),
                    u0: base.u0.iter().map(|_| 20.0 * next() - 10.0).collect(),
                    d0: base.d0.iter().map(|_| 0.02 * next() - 0.01).collect(),
                    road: Vec::new(),
                    ys: Vec::new(),
                    absolute: Vec::new(),
                    xs: Vec::new(),
                    xc0: Vec::new(),
                };
                inputs.absolute = (0..2 * n)
                    .map(|i| {
                        let around = if i < n {
                            self.derivation.linear.equilibrium[i]
                        } else {
                            0.0
                        };
                        around + (next() - 0.5) * if i < n { 1.0 } else { 2.0 }
                    })
                    .collect();
                NonlinearSample { parameters, inputs }
            })
            .collect()
    }
}

/// What every harness feeds the generated code.
pub struct Inputs {
    pub x0: Vec<f64>,
    pub u0: Vec<f64>,
    pub d0: Vec<f64>,
    /// w per closed-loop step.
    pub road: Vec<Vec<f64>>,
    /// y per controller sample.
    pub ys: Vec<Vec<f64>>,
    /// An absolute state for the nonlinear dynamics.
    pub absolute: Vec<f64>,
    /// x per sample of the discretized robust state feedback (which reads the states).
    pub xs: Vec<Vec<f64>>,
    /// A robust controller state for its continuous-time function.
    pub xc0: Vec<f64>,
}

/// `m` with zero columns appended up to `cols` (the library drops disturbance-rate columns
/// that vanish at the default values; the generated code keeps them).
fn padded(m: &DMatrix<f64>, cols: usize) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(m.nrows(), cols);
    out.columns_mut(0, m.ncols()).copy_from(m);
    out
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// The plant the generated code models: the library's state space with E and the
/// feedthroughs of w padded to the generated code's `nd` columns of w (zero columns for
/// disturbance rates the library's model leaves out).
fn generated_plant(ss: &NumericStateSpace, nd: usize) -> NumericStateSpace {
    let mut plant = ss.clone();
    plant.e = padded(&ss.e, nd);
    plant.measured.d_w = padded(&ss.measured.d_w, nd);
    plant.performance.d_w = padded(&ss.performance.d_w, nd);
    plant
}

/// The library's RK4 trajectory of the closed loop from (x0, controller state 0), one step of
/// [`STEP`] per road sample held over it: (x, xc) after each step, as the harnesses print it.
fn library_trajectory(
    plant: &NumericStateSpace,
    controller: &Controller,
    x0: &DVector<f64>,
    road: &[Vec<f64>],
) -> Vec<f64> {
    let lti = ClosedLoop::new(plant, Some(controller)).unwrap();
    let mut rk4 = Rk4::new(lti.states());
    // The loop's state is ξ = [x; xc].
    let mut xi = DVector::zeros(lti.states());
    xi.rows_mut(0, x0.len()).copy_from(x0);
    let mut trajectory = Vec::with_capacity(road.len() * lti.states());
    for w in road {
        lti.rk4_step(&mut rk4, &mut xi, &DVector::from_column_slice(w), STEP);
        trajectory.extend(xi.iter());
    }
    trajectory
}

/// The library's numbers for every line the harnesses print.
pub fn expected(case: &Case) -> BTreeMap<String, Vec<f64>> {
    let d = &case.derivation;
    let ss = &d.state_space;
    let nd = case.nd;
    let inputs = case.inputs();
    let mut out = BTreeMap::new();
    let e = padded(&ss.e, nd);
    out.insert("A".into(), row_major(&ss.a));
    out.insert("B".into(), row_major(&ss.b));
    out.insert("E".into(), row_major(&e));
    out.insert("Cz".into(), row_major(&ss.performance.c));
    out.insert("Dzu".into(), row_major(&ss.performance.d_u));
    out.insert("Dzw".into(), row_major(&padded(&ss.performance.d_w, nd)));
    out.insert("Cy".into(), row_major(&ss.measured.c));
    out.insert("Dyu".into(), row_major(&ss.measured.d_u));
    let dyw = padded(&ss.measured.d_w, nd);
    out.insert("Dyw".into(), row_major(&dyw));
    let (x0, u0, d0) = (
        DVector::from_vec(inputs.x0.clone()),
        DVector::from_vec(inputs.u0.clone()),
        DVector::from_vec(inputs.d0.clone()),
    );
    let xdot = &ss.a * &x0 + &ss.b * &u0 + &e * &d0;
    out.insert("xdot".into(), xdot.as_slice().to_vec());
    out.insert("model_xdot".into(), xdot.as_slice().to_vec());
    let y = &ss.measured.c * &x0 + &ss.measured.d_u * &u0 + &dyw * &d0;
    out.insert("y".into(), y.as_slice().to_vec());

    // The changed parameter: the state matrix of the spec with that value.
    let changed = derive_text(&with_parameter(&case.text, &case.changed.0, case.changed.1));
    out.insert("A_changed".into(), row_major(&changed.state_space.a));

    let plant = generated_plant(ss, nd);
    for (label, controller) in [("sf", &case.state_feedback), ("of", &case.output_feedback)] {
        let trajectory = library_trajectory(&plant, controller, &x0, &inputs.road);
        out.insert(format!("{label}_trajectory"), trajectory);
    }
    if let Controller::StateFeedback { k } = &case.state_feedback {
        out.insert("sf_u".into(), (k * &x0).as_slice().to_vec());
    }
    if let Some(robust) = &case.robust {
        robust_expected(robust, &plant, &inputs, &mut out);
    }
    let discrete = tustin(&case.output_feedback, SAMPLE_TIME).unwrap();
    let mut w = DVector::zeros(case.order());
    let mut us = Vec::new();
    for y in &inputs.ys {
        let y = DVector::from_vec(y.clone());
        let u = &discrete.cd * &w + &discrete.dd * &y;
        w = &discrete.ad * &w + &discrete.bd * &y;
        us.extend(u.iter());
    }
    out.insert("of_u".into(), us);
    if case.nonlinear() {
        out.insert("nl_xdot".into(), nonlinear_xdot(case, &inputs));
    }
    // At random states, inputs and parameters: the library derives the spec with the sample's
    // parameter values. Not for an operating point that is checked, not solved: the library
    // has none at other parameters (the generated matrices are NaN there), and the harnesses'
    // lines for the samples go unread.
    if case.nonlinear() && !case.checks_equilibrium() {
        let mut random = Vec::new();
        let mut linear = Vec::new();
        for sample in case.nonlinear_samples() {
            let mut text = case.text.clone();
            for (name, value) in &sample.parameters {
                text = with_parameter(&text, name, *value);
            }
            let at_sample = derive_text(&text);
            random.extend(nonlinear_xdot_of(&at_sample, case.nd, &sample.inputs));
            // The library re-derives the spec, and solves its statics, at these parameters.
            linear.extend(row_major(&at_sample.state_space.a));
            linear.extend(row_major(&at_sample.state_space.performance.c));
        }
        out.insert("nl_random".into(), random);
        out.insert("ss_random".into(), linear);
    }
    if case.checks_equilibrium() {
        out.insert("eq_default".into(), vec![0.0]);
    }
    if let Some((name, value)) = &case.rejected {
        assert!(
            case.checks_equilibrium(),
            "{}: no check generated",
            case.label
        );
        out.insert(
            "eq_rejected".into(),
            vec![first_unbalanced(case, name, *value) as f64],
        );
        out.insert("A_rejected".into(), vec![1.0]);
    }
    if let Some((name, value)) = &case.singular {
        // The library has no operating point there either (its spec check may refuse the
        // value before the statics do).
        let text = with_parameter(&case.text, name, *value);
        let derived = ridegen::spec::from_str(Path::new("test.toml"), &text)
            .ok()
            .and_then(|spec| ridegen::mechanics::Derivation::from_spec(&spec).ok());
        assert!(
            derived.is_none(),
            "{}: the library finds an operating point at {name} = {value}",
            case.label
        );
        out.insert("eq_singular".into(), vec![2.0]);
        out.insert("A_singular".into(), vec![1.0]);
    }
    out
}

/// The library's numbers for the robust state feedback's lines: `rsf_u` (u at x0, and for a
/// dynamic one at xc0 with `rsf_xc_dot`), `rsf_trajectory` (the closed loop stepped by the
/// library's RK4), and for a dynamic one `rsf_step_u` (its Tustin discretization on `xs`).
fn robust_expected(
    robust: &Controller,
    plant: &NumericStateSpace,
    inputs: &Inputs,
    out: &mut BTreeMap<String, Vec<f64>>,
) {
    let x0 = DVector::from_vec(inputs.x0.clone());
    let xc0 = DVector::from_vec(inputs.xc0.clone());
    let trajectory = library_trajectory(plant, robust, &x0, &inputs.road);
    out.insert("rsf_trajectory".into(), trajectory);
    match robust {
        Controller::StateFeedback { k } => {
            out.insert("rsf_u".into(), (k * &x0).as_slice().to_vec());
        }
        Controller::DynamicStateFeedback { ac, bc, cc, dc } => {
            out.insert("rsf_u".into(), (cc * &xc0 + dc * &x0).as_slice().to_vec());
            out.insert(
                "rsf_xc_dot".into(),
                (ac * &xc0 + bc * &x0).as_slice().to_vec(),
            );
            let discrete = tustin(robust, SAMPLE_TIME).unwrap();
            let mut w = DVector::zeros(robust.order());
            let mut us = Vec::new();
            for x in &inputs.xs {
                let x = DVector::from_vec(x.clone());
                let u = &discrete.cd * &w + &discrete.dd * &x;
                w = &discrete.ad * &w + &discrete.bd * &x;
                us.extend(u.iter());
            }
            out.insert("rsf_step_u".into(), us);
        }
        Controller::OutputFeedback { .. } => panic!("a robust controller reads the states"),
    }
}

/// 1 + the index of the first equation of motion that the parameter change `name = value`
/// leaves unbalanced at the case's operating point by more than the plan's tolerance: the
/// residuals of the spec with that value, evaluated by the library at the old point.
fn first_unbalanced(case: &Case, name: &str, value: f64) -> usize {
    let plan = codegen::Plan::new(&case.derivation, &Controllers::default(), None).unwrap();
    let tolerance = plan.equilibrium_check.as_ref().unwrap().tolerance;
    let changed = derive_text(&with_parameter(&case.text, name, value));
    let point = &case.derivation.linear.point;
    let model = &changed.model;
    let first = changed.equations.equations.iter().position(|e| {
        let r = model.evaluate(&e.residual(), &|a| point.value(model, a).unwrap_or(0.0));
        r.abs() > tolerance
    });
    1 + first.unwrap_or_else(|| panic!("{}: `{name} = {value}` keeps the equilibrium", case.label))
}

/// ẋ of the nonlinear equations at `inputs.absolute`, from the residuals: r is affine in q̈,
/// so r(q̈) = r(0) + M q̈ with the columns of M found by evaluating at unit accelerations.
fn nonlinear_xdot(case: &Case, inputs: &Inputs) -> Vec<f64> {
    nonlinear_xdot_of(&case.derivation, case.nd, inputs)
}

/// [`nonlinear_xdot`] of a derivation (e.g. at other parameter values); `nd` is the length of
/// w in the generated code.
fn nonlinear_xdot_of(d: &Derivation, nd_code: usize, inputs: &Inputs) -> Vec<f64> {
    let model = &d.model;
    let n = model.coordinates.len();
    let residuals: Vec<Expr> = d.equations.equations.iter().map(|e| e.residual()).collect();
    let value = |a: Atom, acceleration: &[f64]| -> f64 {
        let kind = model.table.kind(a.symbol);
        if let Some(i) = model.coordinate_index(a) {
            return match a.order {
                0 => inputs.absolute[i],
                1 => inputs.absolute[n + i],
                2 => acceleration[i],
                _ => 0.0,
            };
        }
        let position = |list: &[ridegen::mechanics::VariableInfo]| {
            list.iter().position(|v| v.symbol == a.symbol)
        };
        match kind {
            SymbolKind::Control => position(&model.controls).map_or(0.0, |j| inputs.u0[j]),
            SymbolKind::Disturbance => {
                let nd = model.disturbances.len();
                match (position(&model.disturbances), a.order) {
                    (Some(k), 0) => inputs.d0[k],
                    (Some(k), 1) if nd_code > nd => inputs.d0[nd + k],
                    _ => 0.0,
                }
            }
            _ => 0.0,
        }
    };
    let r_at = |acceleration: &[f64]| -> DVector<f64> {
        DVector::from_iterator(
            n,
            residuals
                .iter()
                .map(|r| model.evaluate(r, &|a| value(a, acceleration))),
        )
    };
    let r0 = r_at(&vec![0.0; n]);
    let mut m = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut unit = vec![0.0; n];
        unit[j] = 1.0;
        m.set_column(j, &(r_at(&unit) - &r0));
    }
    let qdd = m.lu().solve(&(-r0)).unwrap();
    inputs.absolute[n..]
        .iter()
        .copied()
        .chain(qdd.iter().copied())
        .collect()
}

/// Lines `name v1 v2 …` to a map; repeated names are concatenated.
pub fn parse(output: &str) -> BTreeMap<String, Vec<f64>> {
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for line in output.lines() {
        let mut words = line.split_whitespace();
        let Some(name) = words.next() else { continue };
        let values = out.entry(name.to_string()).or_default();
        for w in words {
            values.push(
                w.parse()
                    .unwrap_or_else(|_| panic!("`{w}` in line `{line}`")),
            );
        }
    }
    out
}

/// Every expected line is printed and matches within `tolerance` relative to the line's
/// largest magnitude.
pub fn compare(
    what: &str,
    actual: &BTreeMap<String, Vec<f64>>,
    expected: &BTreeMap<String, Vec<f64>>,
    tolerance: f64,
) {
    for (name, want) in expected {
        let got = actual
            .get(name)
            .unwrap_or_else(|| panic!("{what}: the harness printed no `{name}`"));
        assert_eq!(got.len(), want.len(), "{what}: length of `{name}`");
        let scale = want.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() <= tolerance * scale,
                "{what}: `{name}`[{i}] = {g:e}, the library gives {w:e} (scale {scale:e})"
            );
        }
    }
}

/// [`CART_HANGING_MASS`] (as model `cart_fixed`) with the mass fixed at its static equilibrium
/// y₀: k (y₀ + a y₀²)(1 + 2a y₀) = m g (the spec's values), found by bisection to the last bit.
pub fn cart_held_at_rest() -> String {
    let (m, g, k, a) = (2.0, 9.81, 400.0, 5.0);
    let unbalanced = |y: f64| k * (y + a * y * y) * (1.0 + 2.0 * a * y) - m * g;
    let (mut low, mut high) = (0.0f64, 1.0f64);
    while high - low > f64::EPSILON * high {
        let middle = 0.5 * (low + high);
        if unbalanced(middle) > 0.0 {
            high = middle;
        } else {
            low = middle;
        }
    }
    let text = CART_HANGING_MASS.replace("name = \"cart_hanging\"", "name = \"cart_fixed\"");
    assert!(text.contains("fixed = { x = 0.0 }"));
    text.replace(
        "fixed = { x = 0.0 }",
        &format!("fixed = {{ x = 0.0, y = {low:?} }}"),
    )
}

/// The cases: the three spec files, the double pendulum, a cart whose position is fixed
/// without a trim input (and the same cart with its mass fixed too, whose operating point is
/// checked, not solved) and two nonlinear variants whose equilibrium moves with the
/// parameters.
pub fn cases() -> Vec<Case> {
    vec![
        // With its robust state feedback: a plain u = K x (no frequency weights).
        case(
            "quarter_car",
            &spec_file("quarter_car"),
            ("k_s", 30000.0),
            1e-6,
        )
        .with_robust(),
        // Robust designs whose gain feeds back filter states: the exported controller is
        // dynamic (W_k's eight states; a 100 rad/s actuator's force).
        case(
            "quarter_car_wk",
            &robust_quarter_car("quarter_car_wk", "wk = [\"body_acc\"]"),
            ("k_s", 30000.0),
            1e-6,
        )
        .with_robust(),
        case(
            "quarter_car_actuator",
            &robust_quarter_car("quarter_car_actuator", "actuator_bandwidth = { f = 100.0 }"),
            ("k_s", 30000.0),
            1e-6,
        )
        .with_robust(),
        // On the velocity road: the gain does not use the road filter's state, and the
        // controller runs from the model's states as on the road heights.
        case(
            "quarter_car_velocity",
            &robust_quarter_car(
                "quarter_car_velocity",
                "road = \"velocity\"\ncutoff_wavenumber = 0.02",
            )
            .replacen("tyre_defl = 0", "tyre_defl = 10", 1)
            .replacen(
                "control = \"f\"\nlimit = 3000",
                "tyre_load = \"tyre\"\nlimit = 8.0",
                1,
            ),
            ("k_s", 30000.0),
            1e-6,
        )
        .with_robust(),
        case(
            "quarter_car_tyre_damping",
            &spec_file("quarter_car").replace("c_t = { value = 0,", "c_t = { value = 50,"),
            ("c_t", 80.0),
            1e-6,
        ),
        case(
            "half_car_pitch",
            &spec_file("half_car_pitch"),
            ("L_F", 1.1),
            1e-6,
        ),
        // A progressive suspension damper, c_s·(1 + 20·(z_s − z_u)): nonlinear, with linear
        // statics (the closed form of the equilibrium) and a damping matrix that depends on the
        // static deflection, which a stiffness change moves.
        case(
            "quarter_car_progressive",
            &spec_file("quarter_car")
                .replace(
                    "damping = \"c_s\"",
                    "damping = \"c_s*(1 + 20*(z_s - z_u))\"",
                )
                .replace(
                    "name = \"quarter_car\"",
                    "name = \"quarter_car_progressive\"",
                ),
            ("k_s", 30000.0),
            1e-6,
        )
        // Without the suspension spring the body's statics have no stiffness: the closed form
        // (one Newton step) meets a singular Jacobian.
        .singular_at("k_s", 0.0),
        case(
            "full_car_8dof_seat",
            &spec_file("full_car_8dof_seat"),
            ("k_s", 30000.0),
            1e-6,
        ),
        case("double_pendulum", DOUBLE_PENDULUM, ("L2", 0.6), 1e-2),
        // A fixed coordinate without a trim input: the generated code solves the statics of
        // the others (the cart's equation vanishes), as the library's Newton method does.
        // Without the spring, Newton's method meets a singular Jacobian at its first step.
        case("cart_hanging", CART_HANGING_MASS, ("k", 500.0), 1e-2).singular_at("k", 0.0),
        // The same cart with the mass held where it hangs at rest (`fixed`, no trim input): an
        // equation that no unknown solves, so the generated code checks the operating point
        // instead of solving for it; a damper change keeps it.
        case("cart_fixed", &cart_held_at_rest(), ("c", 9.0), 1e-2),
        // Exact pitch kinematics (sin θ): nonlinear, and its equilibrium pitch depends on the
        // parameters. A lever-arm change moves it: the generated code solves the statics again
        // and its A must be the library's about the new equilibrium.
        case(
            "half_car_pitch_sin",
            &spec_file("half_car_pitch")
                .replace("\"z_s + L_F*theta\"", "\"z_s + L_F*sin(theta)\"")
                .replace("\"z_s - L_R*theta\"", "\"z_s - L_R*sin(theta)\"")
                .replace("name = \"half_car_pitch\"", "name = \"pitch_sin\""),
            ("L_F", 1.1),
            1e-6,
        ),
    ]
}

/// The quarter car named `name` with `keys` added to its `[synthesis.robust]`.
pub fn robust_quarter_car(name: &str, keys: &str) -> String {
    spec_file("quarter_car")
        .replacen(
            "energy_from = \"bump\"",
            &format!("energy_from = \"bump\"\n{keys}"),
            1,
        )
        .replace("name = \"quarter_car\"", &format!("name = \"{name}\""))
}

/// The quarter car measuring its body acceleration: the measurement feeds through from the
/// control (D_yu ≠ 0), so the closed loop computes u before y.
pub fn accelerometer_quarter_car() -> String {
    format!(
        "{}\n[[measured_outputs]]\nname = \"body_acc\"\nexpr = \"der(z_s, 2)\"\nunit = \"m/s^2\"\n",
        spec_file("quarter_car")
    )
}

/// A double literal every harness language reads.
pub fn literal(v: f64) -> String {
    ridegen::expr::double_literal(v)
}

/// Runs a command; panics with its output when it fails.
pub fn run(command: &mut std::process::Command, what: &str) -> String {
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {:?}: {e}", command.get_program()));
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "{what} failed ({}):\n{stderr}\n{stdout}",
        output.status
    );
    stdout
}

/// The robust plant of a derivation as the module docs define it, built here from the
/// realizable plant by hand: the robust weight overrides, the road columns only, the failed
/// actuators' B₂ column and D₁₂ entries scaled except in the `effort_*` rows.
pub fn robust_plant(
    d: &Derivation,
    failed: &[usize],
    effectiveness: f64,
) -> ridegen::control::GeneralizedPlant {
    let mut settings = d.synthesis.clone();
    let robust = settings.robust.clone().unwrap();
    settings.output_weights.extend(robust.output_weights);
    let named = ridegen::synthesis::generalized_plant(
        d,
        ridegen::synthesis::Formulation::Realizable,
        &settings,
    )
    .unwrap();
    let p = named.plant.plant();
    let road = named.road_disturbances;
    let (mut b2, mut d12) = (p.b2().clone(), p.d12().clone());
    for &a in failed {
        b2.column_mut(a).scale_mut(effectiveness);
        for (row, name) in named.performance.iter().enumerate() {
            if !name.starts_with("effort_") {
                d12[(row, a)] *= effectiveness;
            }
        }
    }
    ridegen::control::GeneralizedPlant::new(
        p.a().clone(),
        p.b1().columns(0, road).into_owned(),
        b2,
        p.c1().clone(),
        p.d11().columns(0, road).into_owned(),
        d12,
    )
    .unwrap()
}
