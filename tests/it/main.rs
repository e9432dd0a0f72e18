//! ridegen's integration tests, one binary: each module below is what was one test binary, and
//! [`support`] holds what they share. One binary links the library (and OpenBLAS) once instead
//! of once per file, which was most of a clean `cargo test`'s build time.
//!
//! Run one module with `cargo test --release --test it -- MODULE::`, e.g.
//! `cargo test --release --test it -- synth_corpus::`.

mod support;

mod build;
mod cli;
mod cli_simulate;
mod codegen_c;
mod codegen_cli;
mod codegen_generated;
mod codegen_octave;
mod codegen_rust;
mod controller_files;
mod export_documents;
mod expr_engine;
mod expr_properties;
mod fmu;
mod hostile_text;
mod lumped_properties;
mod mechanics;
mod output_files;
mod report;
mod reserved_names;
mod sim;
mod source_positions;
mod spec_loader;
mod spec_mutations;
mod spec_schema;
mod symbolic_state_space;
mod synth;
mod synth_corpus;
mod synth_plant_classes;
mod synth_robust;
mod synth_robust_comfort;
mod synth_robust_corpus;
mod synth_robust_warp;
