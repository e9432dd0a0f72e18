//! A spec file's FMUs, as `ridegen fmu SPEC --out DIR` writes them (`DIR/MODEL_plant.fmu`,
//! `DIR/MODEL_state_feedback.fmu`, …).
//!
//! The controllers are those the generated code embeds
//! ([`embedded_controllers`](crate::codegen::embedded_controllers)): read from the record
//! `DESIGNS/designs/MODEL.toml` of [`SpecFmuOptions::designs`] while it matches the spec (so the
//! FMUs carry exactly the committed designs), else synthesized. The robust state feedback of
//! `[synthesis.robust]` gets its loops where the spec declares one; a robust design that
//! cannot be exported (e.g. on `road = "velocity"`), whose routines cannot be generated
//! (e.g. a sample time at which its Tustin step is singular) or whose gain in the record does
//! not fit the model (located there) is a failure of those loops only: the others are
//! built. Another controller of the record that does not fit is the error, located as the
//! code generation locates it.

use super::{Compiler, Fmu, FmuError, FmuOptions, build};
use crate::codegen::from_spec::{check_sample_time, controllers_for_loops, derive_at, path_text};
use crate::codegen::{CodegenError, ControllerSource, Controllers};
use crate::escape;
use crate::sim::scenario::BUMP_DURATION;
use std::path::PathBuf;

/// Default longest Co-Simulation sub-step, s: the time step of `ridegen simulate`.
pub const DEFAULT_STEP: f64 = 1e-3;

/// What [`build_from_spec`] builds: the options of `ridegen fmu`.
#[derive(Clone, Debug)]
pub struct SpecFmuOptions {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// The output directory the FMUs are meant for (named in the command of their banners).
    pub out: PathBuf,
    /// Where the code generation wrote the designs record (`DESIGNS/designs/MODEL.toml`),
    /// whose controllers the closed loops use while it matches the spec; without it, or when
    /// it is stale, they are synthesized.
    pub designs: Option<PathBuf>,
    /// The plant's FMU only, without controllers.
    pub no_controllers: bool,
    /// Sample time of the sampled controllers, s: the output feedback and a robust state
    /// feedback with filter states (their FMUs' fixed step); default
    /// [`DEFAULT_SAMPLE_TIME`](crate::codegen::DEFAULT_SAMPLE_TIME) where one is sampled.
    pub sample_time: Option<f64>,
    /// Longest RK4 sub-step of a Co-Simulation step, s, and the default experiment's step.
    pub step: f64,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear model
    /// is used; `None`: `[synthesis] operating_point`, else the first.
    pub operating_point: Option<String>,
}

impl SpecFmuOptions {
    /// The command that builds the FMUs again (paths quoted for a POSIX shell where needed).
    pub fn command(&self) -> String {
        let mut command = format!(
            "ridegen fmu {} --out {}",
            escape::shell_word(&path_text(&self.spec)),
            escape::shell_word(&path_text(&self.out))
        );
        if let Some(designs) = &self.designs {
            command.push_str(&format!(
                " --designs {}",
                escape::shell_word(&path_text(designs))
            ));
        }
        if self.no_controllers {
            command.push_str(" --no-controllers");
        }
        if let Some(t) = self.sample_time {
            command.push_str(&format!(" --sample-time {t}"));
        }
        if self.step != DEFAULT_STEP {
            command.push_str(&format!(" --step {}", self.step));
        }
        if let Some(point) = &self.operating_point {
            command.push_str(&format!(" --operating-point {}", escape::shell_word(point)));
        }
        command
    }
}

/// The FMUs of the spec `options.spec` (the plant's, and one per loop its controllers allow),
/// with the designs that failed, named with the reason (their loops are missing).
pub fn build_from_spec(options: &SpecFmuOptions) -> Result<(Vec<Fmu>, Vec<String>), FmuError> {
    if let Some(t) = options.sample_time {
        check_sample_time(t)?;
    }
    if !(options.step.is_finite() && options.step > 0.0) {
        return Err(FmuError::Step(options.step));
    }
    let derivation = derive_at(&options.spec, options.operating_point.as_deref())?;
    let (source, designs_dir) = match (&options.designs, options.no_controllers) {
        (_, true) => (ControllerSource::None, options.out.clone()),
        (Some(dir), false) => (ControllerSource::Record, dir.clone()),
        (None, false) => (ControllerSource::Resynthesize, options.out.clone()),
    };
    let embedded = controllers_for_loops(&derivation, &options.spec, &designs_dir, source)?;
    let controllers = embedded.borrowed();
    let mut failures = embedded.failures.clone();
    let build_options = FmuOptions {
        spec: path_text(&options.spec),
        command: options.command(),
        sample_time: embedded.sample_time(options.sample_time),
        max_step: options.step,
        stop_time: BUMP_DURATION,
        compiler: Compiler::from_env(),
    };
    let fmus = match build(&derivation, &controllers, &build_options) {
        Ok(fmus) => fmus,
        Err(FmuError::Codegen(e)) if controllers.robust.is_some() => {
            // Without the robust controller: if the rest builds, the robust routines were
            // what failed (a failure of its loops only); else that is the error.
            let without_robust = Controllers {
                robust: None,
                ..controllers
            };
            let fmus = build(&derivation, &without_robust, &build_options)?;
            // The plan's messages about this controller name it already.
            failures.push(match e {
                CodegenError::Controller(why) => why,
                other => format!("robust state feedback: {other}"),
            });
            fmus
        }
        Err(e) => return Err(e),
    };
    Ok((fmus, failures))
}
