//! FMU export: the generated C model wrapped into FMI 2.0 Functional Mock-up Units, the
//! standard container in which Simulink, Dymola, OpenModelica, Amesim or a HIL rig import a
//! model.
//!
//! One `.fmu` per [`Loop`]: the plant alone, and its closed loop with each controller the
//! code generation embeds (the robust state feedback of `[synthesis.robust]` only where the
//! spec declares one and its design is exported). Each is a zip of
//!
//! * `modelDescription.xml` — the variables (names, units and descriptions from the spec,
//!   every parameter tunable with its default), rendered from `templates/fmu/`;
//! * `sources/` — the model's C files exactly as `ridegen generate` writes them (the same
//!   plan, context and templates: not a second copy of the model), the FMI wrapper
//!   `fmi2-wrapper.c` (from `templates/fmu/fmi2.c`) and the FMI 2.0 headers;
//! * `binaries/linux64/IDENTIFIER.so` — those sources compiled by the system C compiler
//!   (`$CC`, else `cc`; `package.rs`, [`Compiler`]);
//! * `documentation/` — a page with the variables, and the headers' licence.
//!
//! The plant and the continuous loops support Model Exchange and Co-Simulation; the loops with
//! a sampled controller (the output feedback, and the robust state feedback where it runs
//! filters) are Co-Simulation only (the controller has discrete states).
//! Co-Simulation integrates by RK4 with the inputs held over the step, the method of the
//! library's [`crate::sim::Rk4`].
//!
//! [`build`] makes the FMUs of a derivation and given controllers; [`build_from_spec`] those of
//! a spec file with the controllers its generated code embeds, as `ridegen fmu` writes them.
//!
//! Everything is deterministic: the GUID is a digest of the rest of the content, the zip has
//! fixed timestamps, permissions and file order, so the same spec gives the same bytes.

mod from_spec;
mod package;
pub(crate) mod variables;

use crate::codegen::context::{self, Language};
use crate::codegen::{CodegenError, Controllers, Plan, render};
use crate::escape;
use crate::mechanics::Derivation;
use serde::Serialize;
use std::sync::OnceLock;

pub use from_spec::{DEFAULT_STEP, SpecFmuOptions, build_from_spec};
pub use package::{Compiler, PackageError};
pub use variables::Offsets;
pub use variables::{Kind, ScalarVariable, Table};

/// Errors of the FMU export.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// The model's code cannot be generated.
    #[error(transparent)]
    Codegen(#[from] CodegenError),
    /// Compiling or packing failed.
    #[error(transparent)]
    Package(#[from] PackageError),
    /// The longest Co-Simulation sub-step is not a positive number of seconds.
    #[error("the step is {0}; expected a positive number of seconds")]
    Step(f64),
}

/// Which system an FMU simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Loop {
    /// The plant alone: inputs are the controls and the disturbances.
    Plant,
    /// The plant with the state feedback u = K x.
    StateFeedback,
    /// The plant with the continuous output-feedback controller.
    OutputFeedback,
    /// The plant with the output-feedback controller sampled at its sample time (Tustin).
    OutputFeedbackDiscrete,
    /// The plant with the robust state feedback: u = K x, or the dynamic state feedback that
    /// runs the design's filters (their states are the FMU's `controller.x1…`).
    RobustStateFeedback,
    /// The plant with the dynamic robust state feedback sampled at its sample time (Tustin);
    /// only where it has filter states (a static u = K x has nothing to sample).
    RobustStateFeedbackDiscrete,
}

/// How the controller of a [`Loop`] runs, as the wrapper template distinguishes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Running {
    /// No controller: the controls are inputs.
    Open,
    /// u = K x.
    Static,
    /// A continuous dynamic controller, its states after the plant's.
    Continuous,
    /// A dynamic controller sampled with its controls held.
    Sampled,
}

impl Loop {
    /// Suffix of the model identifier (and of the file name).
    pub fn suffix(self) -> &'static str {
        match self {
            Loop::Plant => "plant",
            Loop::StateFeedback => "state_feedback",
            Loop::OutputFeedback => "output_feedback",
            Loop::OutputFeedbackDiscrete => "output_feedback_discrete",
            Loop::RobustStateFeedback => "robust_state_feedback",
            Loop::RobustStateFeedbackDiscrete => "robust_state_feedback_discrete",
        }
    }

    /// What the FMU simulates, in words.
    pub fn title(self) -> &'static str {
        match self {
            Loop::Plant => "the plant alone (inputs: the controls and the disturbances)",
            Loop::StateFeedback => "the closed loop with the H-infinity state feedback u = K x",
            Loop::OutputFeedback => {
                "the closed loop with the continuous H-infinity output-feedback controller"
            }
            Loop::OutputFeedbackDiscrete => {
                "the closed loop with the H-infinity output-feedback controller, sampled (Tustin)"
            }
            Loop::RobustStateFeedback => {
                "the closed loop with the robust H-infinity state feedback ([synthesis.robust])"
            }
            Loop::RobustStateFeedbackDiscrete => {
                "the closed loop with the robust H-infinity state feedback ([synthesis.robust]), \
                 sampled (Tustin)"
            }
        }
    }

    /// Whether the FMU also implements Model Exchange.
    pub fn model_exchange(self) -> bool {
        !self.sampled()
    }

    /// Whether the loop's controller is sampled (it has discrete states).
    pub fn sampled(self) -> bool {
        matches!(
            self,
            Loop::OutputFeedbackDiscrete | Loop::RobustStateFeedbackDiscrete
        )
    }

    /// The loops that `plan`'s controllers allow, plant first.
    pub fn all_of(plan: &Plan) -> Vec<Loop> {
        let mut loops = vec![Loop::Plant];
        if plan.state_feedback.is_some() {
            loops.push(Loop::StateFeedback);
        }
        if plan.output_feedback.is_some() {
            loops.extend([Loop::OutputFeedback, Loop::OutputFeedbackDiscrete]);
        }
        if let Some(robust) = &plan.robust {
            loops.push(Loop::RobustStateFeedback);
            if robust.discrete.is_some() {
                loops.push(Loop::RobustStateFeedbackDiscrete);
            }
        }
        loops
    }

    /// The order of the loop's continuous controller: its states among the FMU's
    /// (`controller.x1…`), after the plant's.
    pub fn controller_order(self, plan: &Plan) -> usize {
        match self {
            Loop::OutputFeedback => plan.output_feedback.as_ref().map_or(0, |of| of.order),
            Loop::RobustStateFeedback => plan.robust.as_ref().map_or(0, |r| r.order),
            _ => 0,
        }
    }

    /// The sample time of the loop's sampled controller, s.
    fn sample_time(self, plan: &Plan) -> Option<f64> {
        match self {
            Loop::OutputFeedbackDiscrete => plan.output_feedback.as_ref().map(|of| of.sample_time),
            Loop::RobustStateFeedbackDiscrete => plan
                .robust
                .as_ref()
                .and_then(|r| r.discrete.as_ref())
                .map(|(_, sample_time, _)| *sample_time),
            _ => None,
        }
    }

    /// The prefix of the controller's generated functions (`sf`, `of`, `rsf`; empty for the
    /// plant).
    fn prefix(self) -> &'static str {
        match self {
            Loop::Plant => "",
            Loop::StateFeedback => "sf",
            Loop::OutputFeedback | Loop::OutputFeedbackDiscrete => "of",
            Loop::RobustStateFeedback | Loop::RobustStateFeedbackDiscrete => "rsf",
        }
    }

    /// How the loop's controller runs.
    fn running(self, plan: &Plan) -> Running {
        match self {
            Loop::Plant => Running::Open,
            _ if self.sampled() => Running::Sampled,
            _ if self.controller_order(plan) > 0 => Running::Continuous,
            _ => Running::Static,
        }
    }
}

/// How the FMUs are made.
#[derive(Clone, Debug)]
pub struct FmuOptions {
    /// The spec path as the user gave it (for banners).
    pub spec: String,
    /// The command that regenerates the FMUs (for banners and the documentation).
    pub command: String,
    /// Sample time of the sampled output feedback, s (its fixed step).
    pub sample_time: Option<f64>,
    /// Longest RK4 sub-step of a Co-Simulation step, s (and the default experiment's step).
    pub max_step: f64,
    /// Stop time of the default experiment, s.
    pub stop_time: f64,
    /// The C compiler.
    pub compiler: Compiler,
}

/// One FMU.
#[derive(Clone, Debug)]
pub struct Fmu {
    /// Which loop.
    pub kind: Loop,
    /// The model identifier (`quarter_car_plant`): the binary's and the file's name.
    pub identifier: String,
    /// The variables.
    pub table: Table,
    /// The `.fmu` file's bytes.
    pub bytes: Vec<u8>,
}

impl Fmu {
    /// The file name, `IDENTIFIER.fmu`.
    pub fn file_name(&self) -> String {
        format!("{}.fmu", self.identifier)
    }
}

/// The templates, by name (compiled into the binary).
const TEMPLATES: &[(&str, &str)] = &[
    ("fmu/fmi2.c", include_str!("../../templates/fmu/fmi2.c")),
    (
        "fmu/modelDescription.xml",
        include_str!("../../templates/fmu/modelDescription.xml"),
    ),
    (
        "fmu/index.html",
        include_str!("../../templates/fmu/index.html"),
    ),
];

/// The FMI 2.0 headers (v2.0.5 of modelica/fmi-standard) and their licence.
const HEADERS: &[(&str, &str)] = &[
    (
        "fmi2Functions.h",
        include_str!("../../templates/fmu/include/fmi2Functions.h"),
    ),
    (
        "fmi2FunctionTypes.h",
        include_str!("../../templates/fmu/include/fmi2FunctionTypes.h"),
    ),
    (
        "fmi2TypesPlatform.h",
        include_str!("../../templates/fmu/include/fmi2TypesPlatform.h"),
    ),
];

/// The BSD-2 licence of the headers.
const HEADER_LICENCE: &str = include_str!("../../templates/fmu/include/LICENSE.txt");

/// The wrapper's file name under `sources/`: with a `-`, so no model's `NAME.c` is it.
pub const WRAPPER: &str = "fmi2-wrapper.c";

fn tera() -> Result<&'static tera::Tera, CodegenError> {
    static TERA: OnceLock<Result<tera::Tera, String>> = OnceLock::new();
    render::engine(&TERA, TEMPLATES, "templates/fmu/")
}

fn render_template(name: &str, context: &impl Serialize) -> Result<String, CodegenError> {
    let template_error = |e: tera::Error| CodegenError::Template {
        template: name.to_string(),
        message: render::error_chain(&e),
    };
    let context = tera::Context::from_serialize(context).map_err(template_error)?;
    let text = tera()?.render(name, &context).map_err(template_error)?;
    Ok(render::normalise(&text))
}

/// A variable for the XML and HTML templates: every text escaped for XML.
#[derive(Serialize)]
struct XmlVariable {
    index: usize,
    vr: usize,
    name: String,
    causality: &'static str,
    variability: &'static str,
    initial: Option<&'static str>,
    unit: String,
    description: String,
    start: String,
    derivative: Option<usize>,
}

/// The context of the XML, HTML and C templates of one FMU.
#[derive(Serialize)]
struct FmuContext<'a> {
    name: &'a str,
    identifier: String,
    model_name: String,
    description: String,
    title: &'static str,
    spec: String,
    command: String,
    spec_html: String,
    command_html: String,
    version: &'static str,
    guid: String,
    /// How the controller runs: "" (none), "static", "continuous" or "sampled".
    controller: &'static str,
    /// The controller's functions' prefix (`sf`, `of`, `rsf`).
    prefix: &'static str,
    /// Whether the controller reads the measured outputs y (the output feedback), not x.
    from_measured: bool,
    discrete: bool,
    model_exchange: bool,
    controls_first: bool,
    sample_time: String,
    max_step: String,
    stop_time: String,
    sources: Vec<String>,
    units: Vec<String>,
    variables: Vec<XmlVariable>,
    outputs: Vec<usize>,
    derivatives: Vec<usize>,
    initial_unknowns: Vec<usize>,
    parameters: Vec<String>,
    kinds: Vec<u8>,
    offsets: variables::Offsets,
    nv: usize,
    nx: usize,
    ns: usize,
    nu: usize,
    nd: usize,
    ny: usize,
    nz: usize,
    len: &'a std::collections::BTreeMap<&'static str, usize>,
}

/// The FMUs of every loop the controllers allow, for `derivation`; the output feedback is
/// sampled at `options.sample_time`.
pub fn build(
    derivation: &Derivation,
    controllers: &Controllers,
    options: &FmuOptions,
) -> Result<Vec<Fmu>, FmuError> {
    if !(options.max_step.is_finite() && options.max_step > 0.0) {
        return Err(FmuError::Step(options.max_step));
    }
    let plan = Plan::new(derivation, controllers, options.sample_time)?;
    let c = context::context(&plan, Language::C, &options.spec, &options.command)?;
    let model_files = render::render(Language::C, &c)?;
    Loop::all_of(&plan)
        .into_iter()
        .map(|kind| build_one(&plan, &c, &model_files, kind, options))
        .collect()
}

/// The FMU of one loop.
fn build_one(
    plan: &Plan,
    c: &context::Context,
    model_files: &[crate::codegen::GeneratedFile],
    kind: Loop,
    options: &FmuOptions,
) -> Result<Fmu, FmuError> {
    let table = variables::table(plan, kind);
    let identifier = format!("{}_{}", plan.name, kind.suffix());
    let xml = |text: &str| escape::html_text(text);
    let variables: Vec<XmlVariable> = table
        .variables
        .iter()
        .enumerate()
        .map(|(vr, v)| XmlVariable {
            index: vr + 1,
            vr,
            name: xml(&v.name),
            causality: v.causality(),
            variability: v.variability(),
            initial: v.initial(),
            unit: xml(v.unit.trim()),
            description: xml(&v.description),
            start: v.start.clone().unwrap_or_default(),
            derivative: v.derivative_of.map(|state| state + 1),
        })
        .collect();
    // Deduplicated as written into the XML: two units the escaping makes equal (a tab and a
    // space) are one definition.
    let units: Vec<String> = table
        .variables
        .iter()
        .map(|v| xml(v.unit.trim()))
        .filter(|u| !u.is_empty())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let indices = |wanted: &dyn Fn(&ScalarVariable) -> bool| -> Vec<usize> {
        table
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| wanted(v))
            .map(|(vr, _)| vr + 1)
            .collect()
    };
    let outputs = indices(&|v| v.kind == Kind::Output);
    let derivatives = indices(&|v| v.kind == Kind::Derivative);
    let initial_unknowns = indices(&|v| matches!(v.kind, Kind::Output | Kind::Derivative));
    let of = plan.output_feedback.as_ref();
    let sample_time = kind.sample_time(plan);
    let sources: Vec<String> = vec![WRAPPER.to_string(), format!("{}.c", plan.name)];
    let mut context = FmuContext {
        name: &plan.name,
        identifier: identifier.clone(),
        model_name: xml(&format!(
            "{} ({})",
            plan.name,
            kind.suffix().replace('_', " ")
        )),
        description: xml(&plan.description),
        title: kind.title(),
        spec: escape::c_comment(&options.spec),
        command: escape::c_comment(&options.command),
        spec_html: xml(&options.spec),
        command_html: xml(&options.command),
        version: env!("CARGO_PKG_VERSION"),
        guid: String::new(),
        controller: match kind.running(plan) {
            Running::Open => "",
            Running::Static => "static",
            Running::Continuous => "continuous",
            Running::Sampled => "sampled",
        },
        prefix: kind.prefix(),
        from_measured: kind.prefix() == "of",
        discrete: kind.sampled(),
        model_exchange: kind.model_exchange(),
        controls_first: kind.prefix() == "of" && of.is_some_and(|of| of.controls_first),
        sample_time: sample_time.map_or_else(String::new, double_literal),
        max_step: double_literal(sample_time.map_or(options.max_step, |t| t.min(options.max_step))),
        stop_time: double_literal(options.stop_time),
        sources,
        units,
        variables,
        outputs,
        derivatives,
        initial_unknowns,
        parameters: plan
            .parameters
            .iter()
            .map(|(n, _)| n.name.clone())
            .collect(),
        kinds: table.variables.iter().map(|v| v.kind as u8).collect(),
        offsets: table.offsets,
        nv: table.variables.len(),
        nx: plan.states.len(),
        ns: table.states,
        nu: plan.controls.len(),
        nd: plan.disturbances.len(),
        ny: plan.measured.len(),
        nz: plan.performance.len(),
        len: &c.len,
    };
    // The GUID: a digest of everything else (rendered with an empty GUID), so that any
    // change of the content changes it and the same content always has the same one.
    let mut content = Vec::new();
    for template in TEMPLATES {
        content.extend(render_template(template.0, &context)?.into_bytes());
    }
    for file in model_files {
        content.extend(file.contents.as_bytes());
    }
    context.guid = guid(&content);
    let wrapper = render_template("fmu/fmi2.c", &context)?;
    let description = render_template("fmu/modelDescription.xml", &context)?;
    let documentation = render_template("fmu/index.html", &context)?;
    let mut sources: Vec<(String, Vec<u8>)> = vec![(WRAPPER.to_string(), wrapper.into_bytes())];
    for file in model_files {
        let name = file
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        sources.push((name, file.contents.clone().into_bytes()));
    }
    for (name, text) in HEADERS {
        sources.push((name.to_string(), text.as_bytes().to_vec()));
    }
    let binary = package::compile(&options.compiler, &identifier, &sources)?;
    let mut entries: Vec<(String, Vec<u8>, bool)> = vec![
        (
            "modelDescription.xml".into(),
            description.into_bytes(),
            false,
        ),
        (format!("binaries/linux64/{identifier}.so"), binary, true),
    ];
    for (name, bytes) in sources {
        entries.push((format!("sources/{name}"), bytes, false));
    }
    entries.push((
        "sources/LICENSE-fmi2-headers.txt".into(),
        HEADER_LICENCE.as_bytes().to_vec(),
        false,
    ));
    entries.push((
        "documentation/index.html".into(),
        documentation.into_bytes(),
        false,
    ));
    entries.push((
        "documentation/licenses/fmi2-headers.txt".into(),
        HEADER_LICENCE.as_bytes().to_vec(),
        false,
    ));
    let bytes = package::zip(&entries)?;
    Ok(Fmu {
        kind,
        identifier,
        table,
        bytes,
    })
}

fn double_literal(value: f64) -> String {
    crate::expr::print::double_literal(value)
}

/// A GUID `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from two independent FNV-1a digests of
/// `content` (the seal's digest, salted twice to get 128 bits).
fn guid(content: &[u8]) -> String {
    let half = |salt: &[u8]| {
        let mut salted = salt.to_vec();
        salted.extend_from_slice(content);
        crate::codegen::designs::digest(&salted)
    };
    let hex = format!(
        "{}{}",
        half(b"ridegen-fmu-guid-1:"),
        half(b"ridegen-fmu-guid-2:")
    );
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guid_is_a_digest_of_the_content() {
        let a = guid(b"model a");
        assert_eq!(a, guid(b"model a"));
        assert_ne!(a, guid(b"model b"));
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
        assert_eq!(a.matches('-').count(), 4);
    }
}
