//! `ridegen fmu SPEC --out DIR`: the plant and its closed loops as FMI 2.0 FMUs
//! (`DIR/MODEL_plant.fmu`, `DIR/MODEL_state_feedback.fmu`, …), built by
//! [`fmu::build_from_spec`] and written here.

use super::generate::codegen_error;
use super::{CliError, print_err};
use crate::fmu::{self, DEFAULT_STEP, FmuError, SpecFmuOptions};
use clap::Args;
use std::path::PathBuf;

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

impl FmuArgs {
    /// The library's options of the same meaning.
    fn options(&self) -> SpecFmuOptions {
        SpecFmuOptions {
            spec: self.spec.clone(),
            out: self.out.clone(),
            designs: self.designs.clone(),
            no_controllers: self.no_controllers,
            sample_time: self.sample_time,
            step: self.step,
            operating_point: self.operating_point.clone(),
        }
    }
}

/// An FMU export's error as the user reads it: the library's message, except where it names
/// an option (`--step`, `--sample-time`); exit code 2 when the input explains it.
fn fmu_error(e: FmuError) -> CliError {
    match e {
        FmuError::Codegen(e) => codegen_error(e),
        FmuError::Step(step) => CliError::Input(format!(
            "--step must be a positive number of seconds; got {step}"
        )),
        FmuError::Package(_) => CliError::Internal(e.to_string()),
    }
}

/// Runs `ridegen fmu`: writes every FMU (atomically), then reports the designs that failed
/// (exit code 1: the plant's FMU and the other loops are written).
pub(super) fn run(args: &FmuArgs) -> Result<(), CliError> {
    crate::export::write::prepare_dir(&args.out)?;
    let (fmus, failures) = fmu::build_from_spec(&args.options()).map_err(fmu_error)?;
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
