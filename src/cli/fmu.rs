//! `ridegen fmu SPEC --out DIR`: the plant and its closed loops as FMI 2.0 FMUs
//! (`DIR/MODEL_plant.fmu`, `DIR/MODEL_state_feedback.fmu`, …; see [`crate::fmu`]).
//!
//! The controllers are those `ridegen generate` embeds: read from the record
//! `DESIGNS/designs/MODEL.toml` of `--designs DESIGNS` while it matches the spec (so the FMUs
//! carry exactly the committed designs), else synthesized. The robust state feedback of
//! `[synthesis.robust]` gets its loops where the spec declares one; a robust design that
//! cannot be exported (e.g. on `road = "velocity"`), whose routines cannot be generated
//! (e.g. a sample time at which its Tustin step is singular) or whose gain in the record does
//! not fit the model (located there) is a failure of those loops only: the others are
//! written. Another controller of the record that does not fit is the command's error,
//! located as `generate` locates it.

use super::derive::derive_at;
use super::generate::{
    ControllerSource, DEFAULT_SAMPLE_TIME, GenerationControllers, check_sample_time, codegen_error,
    designs_controllers, generation_designs, path_text, record_shape_errors,
};
use super::{CliError, escape, print_err};
use crate::codegen::CodegenError;
use crate::fmu::{self, Compiler, FmuError};
use crate::mechanics::Derivation;
use crate::sim::scenario::BUMP_DURATION;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `ridegen fmu`.
#[derive(Debug, Args)]
pub struct FmuArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// The output directory (gets one MODEL_LOOP.fmu per loop).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Where `ridegen generate` wrote the code and the designs record (DIR/designs/MODEL.toml),
    /// whose controllers the closed loops use while it matches the spec; without it, or when
    /// it is stale, they are synthesized.
    #[arg(long, value_name = "DIR")]
    pub designs: Option<PathBuf>,
    /// The plant's FMU only, without controllers.
    #[arg(long)]
    pub no_controllers: bool,
    /// Sample time (s) of the sampled controllers: the output feedback and a robust state
    /// feedback with filter states (their FMUs' fixed step).
    #[arg(long, value_name = "T")]
    pub sample_time: Option<f64>,
    /// Longest Runge-Kutta sub-step of a co-simulation step (s), and the default experiment's
    /// step.
    #[arg(long, value_name = "H", default_value_t = DEFAULT_STEP)]
    pub step: f64,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear model
    /// is used; default: `[synthesis] operating_point`, else the first.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
}

/// Default longest co-simulation sub-step, s: the time step of `ridegen simulate`.
pub(crate) const DEFAULT_STEP: f64 = 1e-3;

/// The command that regenerates the FMUs.
fn command(args: &FmuArgs) -> String {
    let mut command = format!(
        "ridegen fmu {} --out {}",
        escape::shell_word(&path_text(&args.spec)),
        escape::shell_word(&path_text(&args.out))
    );
    if let Some(designs) = &args.designs {
        command.push_str(&format!(
            " --designs {}",
            escape::shell_word(&path_text(designs))
        ));
    }
    if args.no_controllers {
        command.push_str(" --no-controllers");
    }
    if let Some(t) = args.sample_time {
        command.push_str(&format!(" --sample-time {t}"));
    }
    if args.step != DEFAULT_STEP {
        command.push_str(&format!(" --step {}", args.step));
    }
    if let Some(point) = &args.operating_point {
        command.push_str(&format!(" --operating-point {}", escape::shell_word(point)));
    }
    command
}

/// The controllers of the FMUs' loops: those `generate` embeds
/// ([`super::generate::generation_controllers`]),
/// where a controller of the record under `out` that does not fit the model is refused
/// located in the record, the robust state feedback's as a failure of its loop alone, any
/// other as the command's error.
fn fmu_controllers(
    derivation: &Derivation,
    spec: &Path,
    out: &Path,
    source: ControllerSource,
) -> Result<GenerationControllers, CliError> {
    let designs = generation_designs(derivation, spec, out, source)?;
    let [state_feedback, output_feedback, robust] = match &designs {
        Some(designs) => record_shape_errors(derivation, out, designs)?,
        None => [None, None, None],
    };
    if let Some(mismatch) = state_feedback.or(output_feedback) {
        return Err(CliError::Input(mismatch.to_string()));
    }
    let mut controllers = designs_controllers(derivation, out, &designs)?;
    if let Some(mismatch) = robust {
        controllers.robust = None;
        controllers
            .failures
            .push(format!("robust state feedback: {mismatch}"));
    }
    Ok(controllers)
}

/// The FMUs `ridegen fmu` writes, with the designs that failed (named with the reason).
pub fn fmus(args: &FmuArgs) -> Result<(Vec<fmu::Fmu>, Vec<String>), CliError> {
    if let Some(t) = args.sample_time {
        check_sample_time(t)?;
    }
    if !(args.step.is_finite() && args.step > 0.0) {
        return Err(CliError::Input(format!(
            "--step must be a positive number of seconds; got {}",
            args.step
        )));
    }
    let derivation = derive_at(&args.spec, args.operating_point.as_deref())?;
    let (source, designs_dir) = match (&args.designs, args.no_controllers) {
        (_, true) => (ControllerSource::None, args.out.clone()),
        (Some(dir), false) => (ControllerSource::Record, dir.clone()),
        (None, false) => (ControllerSource::Resynthesize, args.out.clone()),
    };
    let GenerationControllers {
        state_feedback,
        output_feedback,
        robust,
        mut failures,
    } = fmu_controllers(&derivation, &args.spec, &designs_dir, source)?;
    // A discretized dynamic controller needs a sample time: 1 ms unless given (as `generate`).
    let dynamic = output_feedback.is_some() || robust.as_ref().is_some_and(|c| c.order() > 0);
    let sample_time = args.sample_time.or(dynamic.then_some(DEFAULT_SAMPLE_TIME));
    let controllers = crate::codegen::Controllers {
        state_feedback: state_feedback.as_ref(),
        output_feedback: output_feedback.as_ref(),
        robust: robust.as_ref(),
    };
    let options = fmu::FmuOptions {
        spec: path_text(&args.spec),
        command: command(args),
        sample_time,
        max_step: args.step,
        stop_time: BUMP_DURATION,
        compiler: Compiler::from_env(),
    };
    let fmus = match fmu::build(&derivation, &controllers, &options) {
        Ok(fmus) => fmus,
        Err(FmuError::Codegen(e)) if controllers.robust.is_some() => {
            // Without the robust controller: if the rest builds, the robust routines were
            // what failed (a failure of its loops only); else that is the error.
            let without_robust = crate::codegen::Controllers {
                robust: None,
                ..controllers
            };
            let fmus = fmu::build(&derivation, &without_robust, &options).map_err(fmu_error)?;
            // The plan's messages about this controller name it already.
            failures.push(match e {
                CodegenError::Controller(why) => why,
                other => format!("robust state feedback: {other}"),
            });
            fmus
        }
        Err(e) => return Err(fmu_error(e)),
    };
    Ok((fmus, failures))
}

fn fmu_error(e: FmuError) -> CliError {
    match e {
        FmuError::Codegen(e) => codegen_error(e),
        FmuError::Setting(_) => CliError::Input(e.to_string()),
        FmuError::Package(_) => CliError::Internal(e.to_string()),
    }
}

/// Runs `ridegen fmu`: writes every FMU (atomically), then reports the designs that failed
/// (exit code 1: the plant's FMU and the other loops are written).
pub(crate) fn run(args: &FmuArgs) -> Result<(), CliError> {
    crate::export::write::prepare_dir(&args.out)?;
    let (fmus, failures) = fmus(args)?;
    for fmu in &fmus {
        let path = args.out.join(fmu.file_name());
        crate::export::write_file(&path, &fmu.bytes)?;
        print_err(&format!("wrote {}", path.display()));
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(CliError::Internal(format!(
            "{}: the FMUs are written, without the loops of these controllers:\n  {}",
            args.spec.display(),
            failures.join("\n  ")
        )))
    }
}
