//! `ridegen build SPEC --out DIR`: the whole pipeline in one command, with progress on the
//! terminal — derive, audit (when the spec names a reference), synthesize (realizable and
//! paper formulations), simulate the spec's road scenario, generate code — ending in
//! `DIR/report.html`.
//!
//! What lands in DIR: `model.json`, `model.md`, `model.tex` (the derivation), `audit.json`,
//! `synth_realizable.json`, `synth_paper.json`, with `[synthesis.robust]` `synth_robust.json`
//! (the robust design as `synth --json` has it under `"robust"`), `metrics.json` (with the
//! robust design's worst case over its vertices under `"robust_worst_case"`), the figures (SVG
//! and PNG), `code/{c,rust,matlab}/` and `report.html`. A design that cannot be computed (the paper's
//! formulation is singular and may fail to verify) is reported as such and the build goes on;
//! an error in the spec stops it with exit code 2.
//!
//! `DIR/ridegen-build.json` lists what the last build wrote (`files`, paths relative to DIR)
//! and its `status`. A complete build removes the files an earlier build listed that it did
//! not write this time (e.g. `synth_paper.json` once the paper's design fails), so DIR then
//! holds exactly this build's outputs. A build that fails, or is killed, after it started
//! writing removes nothing: its manifest says `"failed"` (or still `"running"`) and lists the
//! files left from earlier builds under `stale`, which the next complete build removes.
//!
//! Two builds into one DIR at the same time take turns: each holds a lock (`flock` on
//! `DIR/.ridegen-build.lock`) from reading the earlier manifest to writing its own, and the
//! second waits for the first (saying so), so the manifest always describes one complete
//! build. The kernel drops the lock of a killed build.

use super::generate::{check_sample_time, codegen_error};
use super::simulate::write_outputs;
use super::synth::{located_synthesis_error, robust_failure};
use super::{CliError, print_err, print_out};
use crate::audit::{self, render};
use crate::codegen;
use crate::codegen::DEFAULT_SAMPLE_TIME;
use crate::codegen::from_spec::path_text;
use crate::control::Controller;
use crate::export::{self, write::refuse_input};
use crate::mechanics::Derivation;
use crate::report::DesignSummary;
use crate::sim::metrics::{self, MetricsTable};
use crate::sim::{Integrator, ScenarioSettings};
use crate::spec;
use crate::synthesis::robust::RobustSynthesis;
use crate::synthesis::{Formulation, Synthesis, SynthesisError, SynthesisProblem, robust_analysis};
use crate::wording::count;
use clap::Args;
use std::path::{Path, PathBuf};

/// Options of `ridegen build`.
#[derive(Debug, Args)]
pub struct BuildArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// The output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Sample time (s) of the discretized output-feedback controller in the generated code.
    #[arg(long, value_name = "T", default_value_t = DEFAULT_SAMPLE_TIME)]
    pub sample_time: f64,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear model
    /// is used; default: `[synthesis] operating_point`, else the first.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
}

/// The robust design's name in the report, the table and the loops.
const ROBUST: &str = "robust state feedback";

/// Prints one step of progress.
fn step(n: usize, what: &str) {
    print_err(&format!("[{n}/6] {what}"));
}

/// Runs the command.
pub(super) fn run(args: &BuildArgs) -> Result<(), CliError> {
    check_sample_time(args.sample_time)?;
    let dir = &args.out;
    export::write::prepare_dir(dir)?;

    step(1, &format!("derive {}", args.spec.display()));
    let loaded = spec::load(&args.spec)?;
    let derivation = Derivation::at_operating_point(&loaded, args.operating_point.as_deref())?;
    let mut outputs = Outputs::start(dir, &path_text(&args.spec))?;
    let result = run_stages(args, &loaded, &derivation, &mut outputs);
    outputs.finish(result.as_ref().err())?;
    result
}

/// The name of the manifest under the output directory.
pub(super) const MANIFEST: &str = "ridegen-build.json";

/// The lock file under the output directory (hidden: never taken for an output).
pub(super) const LOCK: &str = ".ridegen-build.lock";

/// The files a build writes, for its manifest.
struct Outputs<'a> {
    dir: &'a Path,
    /// Held while the build runs: the lock on [`LOCK`], which other builds into `dir` wait for.
    _lock: std::fs::File,
    spec: String,
    /// Paths relative to `dir`, in the order written.
    written: Vec<String>,
    /// What earlier builds wrote (their `files` and `stale`).
    earlier: Vec<String>,
}

impl<'a> Outputs<'a> {
    /// Takes the folder's lock (waiting for another build into it), reads the earlier
    /// manifest and marks the build as running.
    fn start(dir: &'a Path, spec: &str) -> Result<Outputs<'a>, CliError> {
        let lock = lock_folder(dir)?;
        let earlier = std::fs::read_to_string(dir.join(MANIFEST))
            .map(|text| export::manifest::manifest_files(&text))
            .unwrap_or_default();
        let outputs = Outputs {
            dir,
            _lock: lock,
            spec: spec.to_string(),
            written: Vec::new(),
            earlier,
        };
        outputs.write_manifest("running", None)?;
        Ok(outputs)
    }

    /// Writes a file of the build.
    fn file(&mut self, name: &str, bytes: &[u8]) -> Result<(), CliError> {
        export::write_file(&self.dir.join(name), bytes)?;
        self.written.push(name.to_string());
        Ok(())
    }

    /// Writes a JSON document of the build.
    fn json(&mut self, name: &str, value: &serde_json::Value) -> Result<(), CliError> {
        export::write_document(&self.dir.join(name), value)?;
        self.written.push(name.to_string());
        Ok(())
    }

    /// Records files written by someone else (the generated code, the report), relative to
    /// the output directory.
    fn record(&mut self, paths: impl IntoIterator<Item = PathBuf>) {
        for path in paths {
            let relative = path.strip_prefix(self.dir).unwrap_or(&path);
            self.written
                .push(relative.to_string_lossy().replace('\\', "/"));
        }
    }

    /// The files of earlier builds that this one did not write.
    fn stale(&self) -> Vec<String> {
        let mut stale: Vec<String> = self
            .earlier
            .iter()
            .filter(|f| !self.written.contains(f))
            .cloned()
            .collect();
        stale.sort();
        stale.dedup();
        stale
    }

    fn write_manifest(&self, status: &str, error: Option<&str>) -> Result<(), CliError> {
        let manifest = export::manifest::manifest_json(
            &self.spec,
            status,
            &self.written,
            &self.stale(),
            error,
        );
        Ok(export::write_document(&self.dir.join(MANIFEST), &manifest)?)
    }

    /// After a complete build, removes the stale files; writes the final manifest.
    fn finish(&mut self, error: Option<&CliError>) -> Result<(), CliError> {
        if error.is_none() {
            for name in self.stale() {
                // Only plain relative paths inside the directory, only regular files (a
                // manifest edited by hand cannot make the build remove anything else).
                let relative = Path::new(&name);
                let inside = relative
                    .components()
                    .all(|c| matches!(c, std::path::Component::Normal(_)));
                let path = self.dir.join(relative);
                if inside && std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_file())
                {
                    std::fs::remove_file(&path).map_err(|e| {
                        CliError::Internal(format!("cannot remove `{}`: {e}", path.display()))
                    })?;
                    print_err(&format!(
                        "      removed {} (not produced by this build)",
                        path.display()
                    ));
                }
            }
            self.earlier.clear();
        }
        let message = error.map(CliError::report);
        let status = if error.is_none() {
            "complete"
        } else {
            "failed"
        };
        self.write_manifest(status, message.as_deref())
    }
}

/// The build lock of `dir`, once no other build holds it.
fn lock_folder(dir: &Path) -> Result<std::fs::File, CliError> {
    let path = dir.join(LOCK);
    let failed =
        |e: std::io::Error| CliError::Internal(format!("cannot lock `{}`: {e}", path.display()));
    // A symbolic link planted at the name is refused, not followed.
    let file = crate::export::atomic::no_follow(
        std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true),
    )
    .open(&path)
    .map_err(failed)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            print_err(&format!(
                "      waiting for another build into {} to finish",
                dir.display()
            ));
            file.lock().map_err(failed)?;
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(failed(e)),
    }
    Ok(file)
}

/// Every stage of the build after the derivation, writing through `outputs`.
///
/// The paper's formulation (its Theorem 2 takes most of the build's CPU time) is solved on a
/// thread of its own from the start, beside the model's files, the audit and the realizable
/// designs. What reads the derivation stays on this thread (it is not `Sync`; the prepared
/// problem is plain numbers), each solver runs on one thread and the results are reported in
/// the order of the steps, so the output is that of running the steps one after the other.
fn run_stages(
    args: &BuildArgs,
    loaded: &spec::Spec,
    derivation: &Derivation,
    outputs: &mut Outputs<'_>,
) -> Result<(), CliError> {
    let paper = crate::synthesis::prepare(derivation, Formulation::Paper);
    std::thread::scope(|scope| {
        let paper = scope.spawn(move || paper.and_then(SynthesisProblem::solve));
        let paper = move || {
            paper
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        };
        run_stages_beside(args, loaded, derivation, outputs, paper)
    })
}

/// The stages of [`run_stages`], with `paper` waiting for the paper's synthesis.
fn run_stages_beside(
    args: &BuildArgs,
    loaded: &spec::Spec,
    derivation: &Derivation,
    outputs: &mut Outputs<'_>,
    paper: impl FnOnce() -> Result<Synthesis, SynthesisError>,
) -> Result<(), CliError> {
    let dir = &args.out;
    outputs.json(
        "model.json",
        &export::derivation::derivation_json(derivation),
    )?;
    outputs.file(
        "model.md",
        render::derivation_markdown(derivation).as_bytes(),
    )?;
    outputs.file("model.tex", render::derivation_latex(derivation).as_bytes())?;
    print_err(&format!(
        "      {}, {}, {}",
        count(derivation.model.coordinates.len(), "coordinate"),
        count(derivation.model.controls.len(), "control"),
        count(
            derivation.state_space.disturbance_names.len(),
            "disturbance input"
        )
    ));

    step(2, "audit against the published equations");
    match loaded.reference_path() {
        Some(path) => {
            export::write::add_input(&path);
            let (source, reference) = spec::load_reference(&path)?;
            loaded.check_reference(&source, &reference)?;
            let result = audit::audit(derivation, &source, &reference)?;
            outputs.json("audit.json", &export::audit::audit_json(&result))?;
            let (matches, scaled, differs) = result.counts();
            print_err(&format!(
                "      {matches} match, {scaled} scaled, {differs} differ (see audit.json)"
            ));
        }
        None => print_err("      skipped: the spec names no reference"),
    }

    step(
        3,
        "H∞ synthesis (realizable, and the paper's Theorems 1 and 2 beside it)",
    );
    let model = derivation.model.name.clone();
    let mut designs: Vec<DesignSummary> = Vec::new();
    let mut loops: Vec<(String, Controller)> = Vec::new();
    let mut realizable: Option<Synthesis> = None;
    // The paper's formulation beside the realizable one (since the start), reported in order.
    let formulations = [Formulation::Realizable, Formulation::Paper];
    let results = [
        crate::synthesis::synthesize(derivation, Formulation::Realizable),
        paper(),
    ];
    for (formulation, result) in formulations.into_iter().zip(results) {
        let label = formulation.name();
        match result {
            Ok(result) => {
                outputs.json(
                    &format!("synth_{label}.json"),
                    &export::synthesis::synthesis_json(
                        &model,
                        derivation.declared_point_name(),
                        &result,
                    ),
                )?;
                // Each design: a line on stderr, a row of the report, a loop to simulate.
                let mut add = |kind: &str,
                               description: &str,
                               controller: Controller,
                               gamma: f64,
                               verified: f64,
                               extra: String| {
                    print_err(&format!(
                        "      {label} {kind}: γ = {gamma:.4e}, verified {verified:.4e}{extra}"
                    ));
                    let name = format!("{kind} ({label})");
                    designs.push(DesignSummary::of_controller(
                        &name,
                        &format!("{description}, {label} formulation"),
                        &controller,
                        gamma,
                        Some(verified),
                    ));
                    loops.push((name, controller));
                };
                let (sf, of) = result.successful();
                if let Some(sf) = sf {
                    add(
                        "state feedback",
                        "state feedback",
                        sf.controller(),
                        sf.design.gamma,
                        sf.design.closed_loop_norm,
                        format!(", max |K| = {:.3e}", sf.max_abs_gain),
                    );
                }
                for e in result.failures() {
                    let e = located_synthesis_error(&args.spec, derivation, e);
                    print_err(&format!("      {label}: no design: {e}"));
                }
                if let Some(of) = of {
                    add(
                        "output feedback",
                        "dynamic output feedback",
                        of.controller(),
                        of.design.gamma,
                        of.design.closed_loop_norm,
                        String::new(),
                    );
                }
                if formulation == Formulation::Realizable {
                    realizable = Some(result);
                }
            }
            Err(e) if e.is_input_error() && formulation == Formulation::Realizable => {
                let e = located_synthesis_error(&args.spec, derivation, &e);
                return Err(CliError::Input(e));
            }
            Err(e) => print_err(&format!("      {label}: no design: {e}")),
        }
    }

    // The robust design of [synthesis.robust], on the realizable formulation's plant: its
    // promises not kept are errors (as in `synth`); its nominal loop is simulated with the
    // others.
    let robust = match derivation.synthesis.robust {
        Some(_) => Some(robust_stage(
            args,
            loaded,
            derivation,
            realizable
                .as_ref()
                .and_then(|r| r.output_feedback_controller()),
            outputs,
            &mut designs,
            &mut loops,
        )?),
        None => None,
    };

    step(4, "simulate the road scenario");
    let settings = ScenarioSettings::from_spec(loaded, &derivation.model)?;
    let simulation = crate::sim::run_with(derivation, &settings, &loops, Integrator::Linear)?;
    let loop_metrics = metrics::evaluate(derivation, &simulation)?;
    let mut table = MetricsTable::new(&loop_metrics);
    let mut robust_summary = None;
    if let Some((result, controller, analysis)) = &robust {
        let vertices = robust_analysis::vertex_models(loaded, derivation, result)
            .map_err(|e| robust_failure(&args.spec, derivation, &e))?;
        let (worst, _) = robust_analysis::worst_case_metrics(&vertices, controller, &settings)
            .map_err(|e| robust_failure(&args.spec, derivation, &e))?;
        print_err(&format!(
            "      robust state feedback at its {}: the worst case of each metric",
            count(vertices.len(), "vertex")
        ));
        let pairs: Vec<(f64, f64)> = worst.iter().map(|w| (w.passive, w.robust)).collect();
        table = table.with_worst_case(ROBUST, &pairs);
        robust_summary = Some(crate::report::RobustSummary {
            result: result.clone(),
            order: controller.order(),
            worst,
            output_feedback: analysis.clone(),
        });
    }
    let document = match robust_summary.as_ref().map(|s| &s.worst) {
        Some(worst) => export::metrics::metrics_with_worst_case_json(
            derivation,
            &simulation,
            &table,
            &loop_metrics,
            worst,
        ),
        None => export::metrics::metrics_json(derivation, &simulation, &table, &loop_metrics),
    };
    outputs.json("metrics.json", &document)?;
    print_err(&format!("      {}", simulation.excitation.describe()));

    step(5, "generate C, Rust and MATLAB code");
    let code_dir = dir.join("code");
    let state_feedback = realizable
        .as_ref()
        .and_then(|r| r.state_feedback_controller());
    let output_feedback = realizable
        .as_ref()
        .and_then(|r| r.output_feedback_controller());
    let controllers = codegen::Controllers {
        state_feedback: state_feedback.as_ref(),
        output_feedback: output_feedback.as_ref(),
        robust: robust.as_ref().map(|(_, c, _)| c),
    };
    let mut options = codegen::GenerateOptions::new(path_text(&args.spec), path_text(&code_dir));
    options.sample_time = Some(args.sample_time);
    options.operating_point = args.operating_point.clone();
    let files = codegen::generate(derivation, &controllers, &options).map_err(codegen_error)?;
    for file in &files {
        refuse_input(&code_dir.join(&file.path))?;
    }
    let written = codegen::update_dir(&code_dir, &files, &model).map_err(codegen_error)?;
    outputs.record(files.iter().map(|f| code_dir.join(&f.path)));
    print_err(&format!(
        "      {} in {} ({} changed)",
        count(files.len(), "file"),
        code_dir.display(),
        written.len()
    ));

    step(6, "report");
    let mut text = table.text();
    if let Some(summary) = &robust_summary {
        text.push_str(&format!(
            "\nworst case of the {ROBUST} over its vertices, at:\n"
        ));
        for w in &summary.worst {
            text.push_str(&format!("  {}: {}\n", w.metric, w.vertex));
        }
    }
    print_out(&text)?;
    let report = write_outputs(dir, derivation, &simulation, table, designs, robust_summary)?;
    outputs.record(report);
    print_err(&format!("      {}", dir.join("report.html").display()));
    Ok(())
}

/// Designs and verifies the robust state feedback of `[synthesis.robust]`; adds its line, its
/// row of the designs and its nominal loop; returns it with its exported controller. A
/// promise it does not keep ends the build (exit 2 when the spec explains it).
fn robust_stage(
    args: &BuildArgs,
    loaded: &spec::Spec,
    derivation: &Derivation,
    output_feedback: Option<Controller>,
    outputs: &mut Outputs<'_>,
    designs: &mut Vec<DesignSummary>,
    loops: &mut Vec<(String, Controller)>,
) -> Result<RobustStage, CliError> {
    let failed = |e: &crate::synthesis::RobustError| robust_failure(&args.spec, derivation, e);
    let result = crate::synthesis::robust_design(loaded, derivation).map_err(|e| failed(&e))?;
    // The nominal output feedback over the box: a finding, never an error of the build.
    let analysis = output_feedback.map(|of| {
        robust_analysis::output_feedback_over_box(loaded, derivation, &of, result.energy)
    });
    if let Some(analysis) = &analysis {
        match analysis {
            Ok(a) => print_err(&format!(
                "      output feedback over the box (analysis): {} plants, {}{}",
                a.points.len(),
                if a.stable_everywhere() {
                    "stable at every one"
                } else {
                    "UNSTABLE at some"
                },
                a.worst_norm().map_or(String::new(), |(n, at)| format!(
                    ", largest ‖T_zw‖∞ {n:.4e} at {at}"
                ))
            )),
            Err(e) => print_err(&format!(
                "      output feedback over the box: analysis failed: {e}"
            )),
        }
    }
    outputs.json(
        "synth_robust.json",
        &export::synthesis::robust_document(&result, analysis.as_ref()),
    )?;
    let controller =
        crate::synthesis::robust_controller(derivation, &result).map_err(|e| failed(&e))?;
    let largest = result
        .vertices
        .iter()
        .map(|v| v.closed_loop_norm)
        .fold(0.0f64, f64::max);
    print_err(&format!(
        "      {ROBUST}: γ = {:.4e} at all {}, largest vertex norm {largest:.4e}",
        result.design.gamma,
        count(result.vertices.len(), "vertex")
    ));
    if let Some(raised) = result.design.limits_raised {
        print_err(&format!(
            "        limits verified per vertex (limits_proof = \"per_vertex\"); the common \
             Lyapunov matrix proves them only raised by {raised:.4}"
        ));
    }
    let limits = result.vertices.first().map_or(0, |v| v.limits.len());
    for i in 0..limits {
        let worst = result
            .vertices
            .iter()
            .map(|v| &v.limits[i])
            .max_by(|a, b| a.guaranteed.total_cmp(&b.guaranteed));
        if let Some(l) = worst {
            let all_pass = result
                .vertices
                .iter()
                .all(|v| v.limits[i].passes(result.energy, result.bump_energy));
            print_err(&format!(
                "        {} ≤ {}: guaranteed ≤ {:.4e}{}, {}",
                l.name,
                l.limit,
                l.guaranteed,
                result
                    .vertices
                    .iter()
                    .filter_map(|v| v.limits[i].bump_peak)
                    .reduce(f64::max)
                    .map_or(String::new(), |p| format!(", bump {p:.4e}")),
                if all_pass { "pass" } else { "FAIL" }
            ));
        }
    }
    for c in &result.comfort {
        if let Some(worst) = c.worst() {
            print_err(&format!(
                "        comfort: W_k RMS of {}, scenario {}: {:+.1} % against passive at worst \
                 ({}){}",
                c.output,
                c.scenario,
                -100.0 * worst.reduction(),
                worst.vertex,
                c.required.map_or(String::new(), |r| format!(
                    ", promised ≥ {:.1} % below: {}",
                    100.0 * r,
                    if c.passes(worst) { "pass" } else { "FAIL" }
                ))
            ));
        }
    }
    let mut summary = DesignSummary::of_controller(
        ROBUST,
        &format!(
            "robust state feedback over {} ([synthesis.robust], realizable plant)",
            count(result.vertices.len(), "vertex")
        ),
        &controller,
        result.design.gamma,
        Some(largest),
    );
    summary.notes = format!(
        "verified at every vertex (largest ‖T_zw‖∞ shown); see \"Robust design\"{}",
        if controller.order() > 0 {
            "; the controller runs the weights' filters"
        } else {
            ""
        }
    );
    designs.push(summary);
    loops.push((ROBUST.to_string(), controller.clone()));
    Ok((result, controller, analysis.and_then(Result::ok)))
}

/// The robust design, its exported controller and the nominal output feedback's analysis.
type RobustStage = (
    RobustSynthesis,
    Controller,
    Option<robust_analysis::OutputFeedbackAnalysis>,
);
