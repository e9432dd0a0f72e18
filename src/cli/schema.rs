//! `ridegen schema`: the JSON Schema of spec files (or of reference files), or the reference
//! page of every key (Markdown), printed or written with `--out FILE` (atomically). What is
//! generated and from what: [`crate::spec::json_schema`].

use super::{CliError, print_out};
use crate::spec::json_schema::GeneratedDoc;
use clap::Args;
use std::path::PathBuf;

/// Options of `ridegen schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// The schema of reference files (published equations) instead of spec files.
    #[arg(long, conflicts_with = "markdown")]
    pub reference: bool,
    /// The reference page of every key of both (Markdown, `docs/spec.md`) instead of a
    /// JSON Schema.
    #[arg(long)]
    pub markdown: bool,
    /// Write it to this file instead of printing it.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Runs `ridegen schema`.
pub(super) fn run(args: &SchemaArgs) -> Result<(), CliError> {
    let doc = if args.markdown {
        GeneratedDoc::Markdown
    } else if args.reference {
        GeneratedDoc::ReferenceSchema
    } else {
        GeneratedDoc::SpecSchema
    };
    let text = doc.text();
    match &args.out {
        Some(path) => Ok(crate::export::write_file(path, text.as_bytes())?),
        None => print_out(&text),
    }
}
