//! The `ridegen` command line: argument parsing, running a command, exit codes.
//!
//! Exit codes: 0 success; 2 a problem with the user's input (spec, reference file, arguments;
//! the message names the file, line and column); 1 an internal error (a failed write, or a
//! bug — a panic is caught and reported as one, never shown raw).

mod output;
pub mod synth;

use crate::audit::{self, render};
use crate::control::{self, Formulation, SynthError, SynthOptions};
use crate::mechanics::{Derivation, ModelError};
use crate::spec::{self, SpecError};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

/// From a TOML spec of a lumped mechanical system to audited equations of motion and
/// state-space models.
#[derive(Debug, Parser)]
#[command(name = "ridegen", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Derive the equations of motion and the state-space model of a spec and print them.
    Derive {
        /// The spec file (TOML).
        spec: PathBuf,
        /// Also write the machine-readable model (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Also write a standalone LaTeX document to this file.
        #[arg(long, value_name = "FILE")]
        latex: Option<PathBuf>,
        /// Also write a Markdown document to this file.
        #[arg(long, value_name = "FILE")]
        markdown: Option<PathBuf>,
        /// Do not print the report on the terminal.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Compare the derived equations with published ones, term by term.
    Audit {
        /// The spec file (TOML).
        spec: PathBuf,
        /// The published equations (TOML); defaults to the spec's `[model] reference`.
        #[arg(long, value_name = "FILE")]
        against: Option<PathBuf>,
        /// Also write the result (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Design H∞ controllers (state feedback, dynamic output feedback) by LMIs, verify them
    /// independently and print them.
    Synth {
        /// The spec file (TOML).
        spec: PathBuf,
        /// `paper`: Theorems 1 and 2 of the paper as printed (z = C_z x, no control
        /// weighting); `realizable`: weighted outputs with feedthrough, control effort and
        /// sensor noise from the spec's [synthesis].
        #[arg(long, value_enum, default_value_t = FormulationArg::Realizable)]
        formulation: FormulationArg,
        /// Also write the designs (JSON) to this file.
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// Instead of the designs, print the state-feedback γ against a bound on ‖K‖₂.
        #[arg(long)]
        sweep: bool,
    },
}

/// `--formulation` of `synth`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormulationArg {
    /// Theorems 1 and 2 of the paper, exactly.
    Paper,
    /// Weighted outputs with feedthrough, control effort, sensor noise.
    Realizable,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Self {
        match f {
            FormulationArg::Paper => Formulation::Paper,
            FormulationArg::Realizable => Formulation::Realizable,
        }
    }
}

/// Errors of a command, split by who can act on them.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input is wrong (exit code 2).
    #[error("{0}")]
    Input(String),
    /// Something failed that the input does not explain (exit code 1).
    #[error("error: {0}")]
    Internal(String),
}

impl From<SpecError> for CliError {
    fn from(e: SpecError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<ModelError> for CliError {
    fn from(e: ModelError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    std::panic::set_hook(Box::new(|info| {
        eprintln!("error: internal error (a bug in ridegen; please report it): {info}");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => 0,
        Ok(Err(e)) => {
            eprintln!("{e}");
            e.exit_code()
        }
        Err(_) => 1,
    }
}

/// Runs one parsed command.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Derive {
            spec,
            json,
            latex,
            markdown,
            quiet,
        } => {
            let derivation = derive(&spec)?;
            if !quiet {
                print!("{}", render::derivation_text(&derivation));
            }
            if let Some(path) = json {
                output::write_json(&path, &audit::export::derivation_json(&derivation))?;
            }
            if let Some(path) = latex {
                output::write_atomic(&path, render::derivation_latex(&derivation).as_bytes())?;
            }
            if let Some(path) = markdown {
                output::write_atomic(&path, render::derivation_markdown(&derivation).as_bytes())?;
            }
            Ok(())
        }
        Command::Audit {
            spec,
            against,
            json,
        } => {
            let loaded = spec::load(&spec)?;
            let reference_path = against.or_else(|| loaded.reference_path()).ok_or_else(|| {
                CliError::Input(format!(
                    "error: {}: no published equations to audit against; expected `--against FILE` \
                     or `reference = \"...\"` in [model]",
                    spec.display()
                ))
            })?;
            let (source, reference) = spec::load_reference(&reference_path)?;
            loaded.check_reference(&source, &reference)?;
            let derivation = Derivation::from_spec(&loaded)?;
            let result = audit::audit(&derivation, &source, &reference)?;
            print!("{}", render::audit_text(&result));
            if let Some(path) = json {
                output::write_json(&path, &audit::export::audit_json(&result))?;
            }
            Ok(())
        }
        Command::Synth {
            spec,
            formulation,
            json,
            sweep,
        } => {
            let derivation = derive(&spec)?;
            let formulation = Formulation::from(formulation);
            let failed = |e: SynthError| {
                let message = format!("error: {}: {e}", spec.display());
                if e.is_input_error() {
                    CliError::Input(message)
                } else {
                    CliError::Internal(message.trim_start_matches("error: ").to_string())
                }
            };
            let model = derivation.model.name.clone();
            if sweep {
                let (header, points) =
                    run_sweep(&derivation, formulation, &model).map_err(failed)?;
                print!("{}", synth::sweep_text(&header, &points));
                if let Some(path) = json {
                    output::write_json(&path, &synth::sweep_json(&header, &points))?;
                }
                return Ok(());
            }
            let result = control::synthesize(&derivation, formulation).map_err(failed)?;
            print!("{}", synth::synthesis_text(&model, &result));
            if let Some(path) = json {
                output::write_json(&path, &synth::synthesis_json(&model, &result))?;
            }
            Ok(())
        }
    }
}

/// The state-feedback design without a gain bound, then γ for bounds from its ‖K‖₂ down to
/// 10⁻⁴ of it (two points per decade).
fn run_sweep<'a>(
    d: &Derivation,
    formulation: Formulation,
    model: &'a str,
) -> Result<(synth::SweepHeader<'a>, Vec<control::SweepPoint>), SynthError> {
    let mut settings = d.synthesis.clone();
    settings.gain_bound = None;
    let opts = SynthOptions {
        with_output_feedback: false,
        ..SynthOptions::default()
    };
    let free = control::synthesize_with(d, formulation, &settings, &opts)?;
    let sf = &free.state_feedback;
    let bounds = control::sweep_bounds(sf.design.gain_norm, 1e4, 9);
    let points = control::gain_sweep(d, formulation, &settings, &opts.state_feedback, &bounds)?;
    let header = synth::SweepHeader {
        model,
        formulation: formulation.name(),
        passive: free.open_loop_hinf,
        gamma: sf.design.gamma,
        verified: sf.design.closed_loop_norm,
        gain_norm: sf.design.gain_norm,
        max_abs_gain: sf.max_abs_gain,
    };
    Ok((header, points))
}

/// Loads a spec and runs every mechanics phase.
pub fn derive(path: &Path) -> Result<Derivation, CliError> {
    let loaded = spec::load(path)?;
    Ok(Derivation::from_spec(&loaded)?)
}
