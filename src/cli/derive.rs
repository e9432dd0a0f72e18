//! `ridegen derive SPEC`: the equations of motion and the state-space model of a spec, printed
//! and written as JSON, LaTeX and Markdown.

use super::{CliError, print_out};
use crate::audit::render;
use crate::export;
use crate::mechanics::Derivation;
use crate::spec;
use clap::Args;
use std::path::PathBuf;

/// Options of `ridegen derive`.
#[derive(Debug, Args)]
pub struct DeriveArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// Also write the machine-readable model (JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write a standalone LaTeX document to this file.
    #[arg(long, value_name = "FILE")]
    pub latex: Option<PathBuf>,
    /// Also write a Markdown document to this file.
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<PathBuf>,
    /// Do not print the report on the terminal.
    #[arg(long, short)]
    pub quiet: bool,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
    /// model is printed and exported; default: `[synthesis] operating_point`, else the
    /// first. Every point's equilibrium and stability is reported either way.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
}

/// Runs the command.
pub(super) fn run(args: DeriveArgs) -> Result<(), CliError> {
    let DeriveArgs {
        spec,
        json,
        latex,
        markdown,
        quiet,
        operating_point,
    } = args;
    let loaded = spec::load(&spec)?;
    let derivation = Derivation::at_operating_point(&loaded, operating_point.as_deref())?;
    if !quiet {
        print_out(&render::derivation_text(&derivation))?;
    }
    if let Some(path) = json {
        export::write_document(&path, &export::derivation::derivation_json(&derivation))?;
    }
    if let Some(path) = latex {
        export::write_file(&path, render::derivation_latex(&derivation).as_bytes())?;
    }
    if let Some(path) = markdown {
        export::write_file(&path, render::derivation_markdown(&derivation).as_bytes())?;
    }
    Ok(())
}
