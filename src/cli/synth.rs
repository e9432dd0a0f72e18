//! `ridegen synth SPEC`: the H∞ designs of a spec, solved, verified and reported as text and
//! as JSON; and how a failed design is told to the user ([`located_synthesis_error`],
//! [`robust_failure`]), which `generate` and `build` share.
//!

use std::fmt::Write;

use super::{CliError, print_out};
use crate::control::DesignMethod;
use crate::export::{self, synthesis::SweepHeader};
use crate::mechanics::Derivation;
use crate::spec;
use crate::spec::Setting;
use crate::synthesis::{
    Formulation, GainSweepPoint, RobustError, RobustSynthesis, SolverInfo, Synthesis,
    SynthesisError, SynthesisOptions,
};
use crate::wording::count;
use clap::Args;
use std::path::{Path, PathBuf};

/// "  (backed off from γ* = …)" when the design is at a level above the optimal γ*.
fn backed_off(gamma: f64, reached: f64) -> String {
    if reached < gamma {
        format!(
            "   (optimum γ* = {reached:.4e}; the controller is built {:.2} % above it)",
            100.0 * (gamma / reached - 1.0)
        )
    } else {
        String::new()
    }
}

/// The lines of a design's report on its γ: the LMI's, the verified norm and the passive one.
fn write_gamma_lines(
    out: &mut String,
    s: &Synthesis,
    gamma: f64,
    gamma_reached: f64,
    verified: f64,
    margin: f64,
) {
    let _ = writeln!(
        out,
        "  γ (guaranteed)      {gamma:.4e}{}",
        backed_off(gamma, gamma_reached)
    );
    let _ = writeln!(
        out,
        "  verified ‖T_zw‖∞    {verified:.4e}   (margin {:.2} % below γ)",
        100.0 * margin
    );
    let _ = writeln!(out, "  passive ‖T_zw‖∞     {:.4e}", s.open_loop_hinf);
}

/// The last lines of a design's report: the road-to-physical-outputs norm and the solver.
fn write_road_and_solver(
    out: &mut String,
    s: &Synthesis,
    physical_outputs: &str,
    physical_hinf: f64,
    solver: &SolverInfo,
    method: DesignMethod,
) {
    let _ = writeln!(
        out,
        "  road → ({physical_outputs})  {physical_hinf:.4e}   (passive {:.4e})",
        s.physical_open_loop_hinf
    );
    if method == DesignMethod::Riccati {
        // No LMI solver ran: the iterations are the γ-iteration's Riccati tests.
        let _ = writeln!(
            out,
            "  Riccati γ-iteration {}",
            count(solver.iterations as usize, "test")
        );
    } else {
        let _ = writeln!(
            out,
            "  solver              {:?}, {}, {:.3} s",
            solver.status,
            count(solver.iterations as usize, "iteration"),
            solver.solve_time
        );
    }
}

/// The terminal report of a synthesis.
pub(crate) fn synthesis_text(model: &str, s: &Synthesis) -> String {
    let mut out = String::new();
    let p = &s.plant;
    let g = p.plant.plant();
    let _ = writeln!(
        out,
        "H∞ synthesis of {model}, formulation `{}`",
        s.formulation.name()
    );
    let _ = writeln!(
        out,
        "plant: {}, {} w, {} u, {} z, {} y",
        count(g.nstates(), "state"),
        count(g.ndisturbances(), "disturbance"),
        count(g.ncontrols(), "control"),
        count(g.nperformance(), "performance output"),
        count(p.plant.nmeasured(), "measured output")
    );
    let _ = writeln!(out, "  w = {}", p.disturbances.join(", "));
    let z: Vec<String> = p
        .performance
        .iter()
        .zip(&p.performance_weights)
        .map(|(n, w)| format!("{w}·{n}"))
        .collect();
    let _ = writeln!(out, "  z = {}", z.join(", "));
    let phys = s.physical_outputs.join(", ");
    let _ = writeln!(
        out,
        "passive (u = 0): ‖T_zw‖∞ = {:.4e}; road → ({phys}) with feedthrough: {:.4e}",
        s.open_loop_hinf, s.physical_open_loop_hinf
    );

    match &s.state_feedback {
        Err(e) => {
            let _ = writeln!(out, "\nstate feedback: FAILED: {e}");
        }
        Ok(sf) => {
            let d = &sf.design;
            let mut constraints = Vec::new();
            if let Some(k) = sf.gain_bound {
                constraints.push(format!("‖K‖₂ ≤ {k:.3e}"));
            }
            if sf.decay_rate > 0.0 {
                constraints.push(format!("Re λ ≤ −{}", sf.decay_rate));
            }
            let constraints = if constraints.is_empty() {
                String::new()
            } else {
                format!("; {}", constraints.join(", "))
            };
            let _ = writeln!(out, "\nstate feedback u = Kx ({}{constraints})", sf.method);
            write_gamma_lines(
                &mut out,
                s,
                d.gamma,
                d.gamma_reached,
                d.closed_loop_norm,
                sf.margin(),
            );
            let _ = writeln!(out, "  max Re λ            {:.4e}", d.closed_loop_max_real);
            let _ = writeln!(
                out,
                "  max |K_ij|          {:.4e}   ‖K‖₂ {:.4e}",
                sf.max_abs_gain, d.gain_norm
            );
            write_road_and_solver(
                &mut out,
                s,
                &phys,
                sf.physical_hinf,
                &sf.solver,
                sf.design_method,
            );
        }
    }

    match &s.output_feedback {
        Some(Err(e)) => {
            let _ = writeln!(out, "\noutput feedback: FAILED: {e}");
        }
        Some(Ok(o)) => {
            let od = &o.design;
            let decay = if o.decay_rate > 0.0 {
                format!("; Re λ ≤ −{}", o.decay_rate)
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "\noutput feedback ẋc = Ac xc + Bc y, u = Cc xc + Dc y, order {} ({}{decay})",
                od.ac.nrows(),
                o.method
            );
            write_gamma_lines(
                &mut out,
                s,
                od.gamma,
                od.gamma_reached,
                od.closed_loop_norm,
                o.margin(),
            );
            let _ = writeln!(
                out,
                "  max Re λ            {:.4e}   (controller alone: {:.4e})",
                od.closed_loop_max_real, od.controller_max_real
            );
            let _ = writeln!(
                out,
                "  max |entry|         Ac {:.3e}, Bc {:.3e}, Cc {:.3e}, Dc {:.3e}",
                o.max_abs_entries[0],
                o.max_abs_entries[1],
                o.max_abs_entries[2],
                o.max_abs_entries[3]
            );
            let _ = writeln!(out, "  cond(I − XY)        {:.3e}", od.coupling_condition);
            write_road_and_solver(
                &mut out,
                s,
                &phys,
                o.physical_hinf,
                &o.solver,
                o.design_method,
            );
        }
        None => {
            let _ = writeln!(out, "\noutput feedback: not designed");
        }
    }
    if !s.notes.is_empty() {
        let _ = writeln!(out, "\nnotes:");
        for n in &s.notes {
            let _ = writeln!(out, "  - {n}");
        }
    }
    out
}

/// The terminal table of a gain-bound sweep.
pub(crate) fn sweep_text(h: &SweepHeader<'_>, points: &[GainSweepPoint]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "γ against a bound ‖K‖₂ ≤ κ, state feedback of {}, formulation `{}`",
        h.model, h.formulation
    );
    let _ = writeln!(out, "passive ‖T_zw‖∞ = {:.4e}", h.passive);
    let _ = writeln!(
        out,
        "no bound: γ = {:.4e} (verified {:.4e}), ‖K‖₂ = {:.4e}, max |K_ij| = {:.4e}\n",
        h.gamma, h.verified, h.gain_norm, h.max_abs_gain
    );
    let _ = writeln!(
        out,
        "{:>12}  {:>12}  {:>12}  {:>9}  {:>12}  {:>12}",
        "κ", "γ (LMI)", "verified", "γ/γ_free", "‖K‖₂", "max |K_ij|"
    );
    for p in points {
        match &p.outcome {
            Ok(v) => {
                let _ = writeln!(
                    out,
                    "{:>12.4e}  {:>12.4e}  {:>12.4e}  {:>9.4}  {:>12.4e}  {:>12.4e}",
                    p.bound,
                    v.gamma,
                    v.verified_hinf,
                    v.gamma / h.gamma,
                    v.gain_norm,
                    v.max_abs_gain
                );
            }
            Err(e) => {
                let _ = writeln!(out, "{:>12.4e}  {e}", p.bound);
            }
        }
    }
    out
}

/// The terminal report of a robust design (or why it failed): γ at every vertex, each
/// limit's guaranteed and simulated peaks with pass/fail, and the check inside the box.
pub(crate) fn robust_text(result: &Result<RobustSynthesis, RobustError>) -> String {
    let mut out = String::new();
    let r = match result {
        Err(e) => {
            let _ = writeln!(out, "\nrobust state feedback: FAILED: {e}");
            return out;
        }
        Ok(r) => r,
    };
    let d = &r.design;
    let _ = writeln!(
        out,
        "\nrobust state feedback u = Kx ([synthesis.robust]: {}; K on {}, the model's and the \
         weights' filters')",
        count(r.vertices.len(), "vertex"),
        count(r.states.len(), "state")
    );
    let _ = writeln!(
        out,
        "  γ (guaranteed at every vertex)  {:.4e}{}",
        d.gamma,
        backed_off(d.gamma, d.gamma_reached)
    );
    let _ = writeln!(
        out,
        "  ‖K‖₂ {:.4e}, {}; solver {}, {:.3} s",
        d.gain_norm,
        match d.point {
            crate::control::LevelPoint::LeastEffort => "the point of least control effort",
            crate::control::LevelPoint::Feasibility =>
                "the level's feasibility point (the least-effort problem did not solve, or its \
                 point did not verify; not unique, so it may differ between machines)",
        },
        count(d.iterations as usize, "iteration"),
        r.solve_time
    );
    let _ = writeln!(
        out,
        "  disturbance energy E = {:.4e} ({}); the bump's w(t) has {}",
        r.energy,
        r.energy_source,
        r.bump_energy.map_or(
            "none (it drives no input of the model)".to_string(),
            |e| format!("{e:.4e}")
        )
    );
    if let Some(proof) = r.limits_proof() {
        let _ = writeln!(out, "  limits: {proof}");
    }
    if let Some(a) = r.road_pole {
        let _ = writeln!(
            out,
            "  w: the input (m/s) of the road filter ż_r = −a·z_r + w under each wheel, \
             a = {a:.4e} rad/s (road = \"velocity\")"
        );
    }
    let _ = writeln!(
        out,
        "  {:<44} {:>12} {:>12} {:>12}",
        "vertex", "‖T_zw‖∞", "passive", "max Re λ"
    );
    for v in &r.vertices {
        let _ = writeln!(
            out,
            "  {:<44} {:>12.4e} {:>12.4e} {:>12.4e}",
            v.name, v.closed_loop_norm, v.passive_norm, v.max_real
        );
    }
    let limits = r.vertices.first().map_or(0, |v| v.limits.len());
    if limits > 0 {
        let road = r
            .road
            .as_deref()
            .map_or(String::new(), |road| format!("  {road} (reported)"));
        let _ = writeln!(
            out,
            "  limits (guaranteed: worst case over ∫wᵀw ≤ E; simulated: the bump){road}"
        );
        for i in 0..limits {
            let first = &r.vertices[0].limits[i];
            let _ = writeln!(out, "    {}  ≤ {}", first.name, first.limit);
            for v in &r.vertices {
                let l = &v.limits[i];
                let pass = l.passes(r.energy, r.bump_energy);
                let road = l
                    .road_peak
                    .map_or(String::new(), |p| format!("   road {p:.4e}"));
                let _ = writeln!(
                    out,
                    "      {:<42} guaranteed {:.4e}   bump {}   {}{road}",
                    v.name,
                    l.guaranteed,
                    l.bump_peak.map_or("–".to_string(), |p| format!("{p:.4e}")),
                    if pass { "pass" } else { "FAIL" }
                );
            }
        }
        if r.bump_energy.is_some_and(|e| e > r.energy) {
            let _ = writeln!(
                out,
                "    (the bump's energy exceeds E: its peaks are outside the guarantee)"
            );
        }
    }
    out.push_str(&comfort_text(&r.comfort));
    let i = &r.interior;
    if i.plants > 0 {
        let _ = writeln!(
            out,
            "  inside the box: {} plants (3^k grid × fault modes), largest ‖T_zw‖∞ {}{}",
            i.plants,
            i.worst_norm
                .as_ref()
                .map_or(String::new(), |(n, at)| format!("{n:.4e} at {at}")),
            i.worst_limit_ratio
                .as_ref()
                .map_or(String::new(), |(q, at)| format!(
                    "; largest worst-case peak {:.1} % of its limit ({at})",
                    100.0 * q
                ))
        );
    }
    out
}

/// The comfort outputs of a robust design at every vertex: W_k-weighted RMS, passive and
/// robust, the reduction, and the promise's pass/FAIL where one is declared.
fn comfort_text(checks: &[crate::synthesis::robust_comfort::ComfortCheck]) -> String {
    let mut out = String::new();
    for c in checks {
        let promise = c.required.map_or("reported".to_string(), |r| {
            format!("promised ≥ {:.1} % below passive", 100.0 * r)
        });
        let _ = writeln!(
            out,
            "  comfort: W_k-weighted RMS of {} ({}), scenario {}, {promise}",
            c.output, c.unit, c.scenario
        );
        for v in &c.vertices {
            let _ = writeln!(
                out,
                "      {:<42} passive {:.4e}   robust {:.4e}   {:+.1} %{}",
                v.vertex,
                v.passive,
                v.robust,
                -100.0 * v.reduction(),
                match (c.required, c.passes(v)) {
                    (None, _) => "",
                    (Some(_), true) => "   pass",
                    (Some(_), false) => "   FAIL",
                }
            );
        }
    }
    out
}

/// `KIND[:NAME]=FROM..TO:N` or `KIND[:NAME]=VALUE` of `synth --sweep-limit`: the limits it
/// selects and the values, N (1 … 100) evenly from FROM to TO (both included, each > 0), or
/// the one VALUE. N = 1 is one value, so it needs FROM = TO.
pub(crate) fn parse_limit_sweep(
    arg: &str,
) -> Result<(crate::synthesis::robust::LimitSelector, Vec<f64>), String> {
    let expected = "expected KIND[:NAME]=FROM..TO:N or KIND[:NAME]=VALUE, \
                    e.g. control:f_FL=1000..6000:6";
    let (target, range) = arg
        .split_once('=')
        .ok_or_else(|| format!("no `=`; {expected}"))?;
    let (kind, name) = match target.split_once(':') {
        Some((k, n)) => (k.trim(), Some(n.trim().to_string())),
        None => (target.trim(), None),
    };
    if !["output", "travel", "tyre_load", "control"].contains(&kind) {
        return Err(format!(
            "unknown kind `{kind}`; expected one of output, travel, tyre_load, control"
        ));
    }
    let number = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("`{t}` is not a number > 0; {expected}"))
    };
    let values = if range.contains("..") {
        let (span, count) = range
            .rsplit_once(':')
            .ok_or_else(|| format!("no `:N`; {expected}"))?;
        let (from, to) = span
            .split_once("..")
            .ok_or_else(|| format!("no `..`; {expected}"))?;
        let (from, to) = (number(from)?, number(to)?);
        let n: usize = count
            .trim()
            .parse()
            .ok()
            .filter(|n| (1..=100).contains(n))
            .ok_or_else(|| format!("`{count}` is not a count in 1 … 100; {expected}"))?;
        if n == 1 && from != to {
            return Err(format!(
                "N = 1 is a single value, but FROM ({from}) and TO ({to}) differ; {expected}"
            ));
        }
        (0..n)
            .map(|i| match i {
                0 => from,
                i if i == n - 1 => to,
                i => from + (to - from) * i as f64 / (n - 1) as f64,
            })
            .collect()
    } else {
        vec![number(range)?]
    };
    Ok((
        crate::synthesis::robust::LimitSelector {
            kind: kind.to_string(),
            name,
        },
        values,
    ))
}

fn selector_label(s: &crate::synthesis::robust::LimitSelector) -> String {
    match &s.name {
        Some(n) => format!("{} {n}", s.kind),
        None => format!("every {} limit", s.kind),
    }
}

/// The title and column header of `synth --sweep-limit`'s table (also of its progress rows).
fn limit_sweep_header(model: &str, selector: &crate::synthesis::robust::LimitSelector) -> String {
    format!(
        "robust state feedback of {model}: γ against {}\n  {:>12} {:>12} {:>14} {:>16} {:>9}  status\n",
        selector_label(selector),
        "limit",
        "γ",
        "worst ‖T_zw‖∞",
        "worst peak/limit",
        "solve s"
    )
}

/// One value's row of that table (no newline): γ, the worst vertex norm, the largest
/// guaranteed peak relative to its limit and the solver's time, or why there is no design.
fn limit_sweep_row(p: &crate::synthesis::robust::LimitSweepPoint) -> String {
    match &p.outcome {
        Ok(r) => {
            let worst = r
                .vertices
                .iter()
                .map(|v| v.closed_loop_norm)
                .fold(0.0, f64::max);
            let ratio = r
                .vertices
                .iter()
                .flat_map(|v| &v.limits)
                .map(|l| l.guaranteed / l.limit)
                .fold(0.0, f64::max);
            format!(
                "  {:>12.4e} {:>12.4e} {:>14.4e} {:>16.3} {:>9.2}  ok",
                p.limit, r.design.gamma, worst, ratio, r.solve_time
            )
        }
        Err(e) => format!(
            "  {:>12.4e} {:>12} {:>14} {:>16} {:>9}  {e}",
            p.limit, "-", "-", "-", "-"
        ),
    }
}

/// The progress of one solved value for stderr: its table row, which of how many it is and
/// the wall time it took (derivation at the vertices, solves and verification); for a design
/// also one line per limit with its largest guaranteed peak over the vertices and its
/// largest peak on the bump, so that a long run shows which limit binds.
pub(crate) fn limit_sweep_progress(
    p: &crate::synthesis::robust::LimitSweepPoint,
    index: usize,
    count: usize,
    elapsed: std::time::Duration,
) -> String {
    let mut out = format!(
        "{}  [{}/{count}, {:.2} s]",
        limit_sweep_row(p),
        index + 1,
        elapsed.as_secs_f64()
    );
    if let Ok(r) = &p.outcome {
        let worst = |j: usize, peak: fn(&crate::synthesis::robust::LimitCheck) -> Option<f64>| {
            r.vertices
                .iter()
                .filter_map(|v| peak(&v.limits[j]))
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
        };
        for (j, limit) in r
            .vertices
            .first()
            .map_or(&[][..], |v| &v.limits)
            .iter()
            .enumerate()
        {
            let guaranteed = worst(j, |l| Some(l.guaranteed)).unwrap_or(f64::NAN);
            let bump = worst(j, |l| l.bump_peak)
                .map_or(String::new(), |b| format!(", on the bump {b:.4e}"));
            let _ = write!(
                out,
                "\n      {}: guaranteed {guaranteed:.4e} (limit {:.4e}){bump}",
                limit.name, limit.limit
            );
        }
    }
    out
}

/// The terminal table of `synth --sweep-limit`: per value γ, the worst vertex norm, the
/// largest guaranteed peak relative to its limit, or why there is no design; then where
/// feasibility breaks.
pub(crate) fn limit_sweep_text(
    model: &str,
    selector: &crate::synthesis::robust::LimitSelector,
    points: &[crate::synthesis::robust::LimitSweepPoint],
) -> String {
    let mut out = limit_sweep_header(model, selector);
    for p in points {
        let _ = writeln!(out, "{}", limit_sweep_row(p));
    }
    let breaks = crate::synthesis::robust::feasibility_breaks(points);
    if breaks.is_empty() {
        let all = if points.iter().all(|p| p.outcome.is_ok()) {
            "every value has a design"
        } else {
            "no value has a design"
        };
        let _ = writeln!(out, "  feasibility does not break in this range: {all}");
    }
    for (a, b) in breaks {
        let _ = writeln!(out, "  feasibility breaks between {a:.4e} and {b:.4e}");
    }
    out
}

/// The nominal output feedback analysed over the robust design's box, for `synth`'s text
/// (an analysis, not a guarantee).
pub(crate) fn robust_output_feedback_text(
    analysis: &Result<crate::synthesis::robust_analysis::OutputFeedbackAnalysis, RobustError>,
) -> String {
    let mut out = String::new();
    let a = match analysis {
        Err(e) => {
            let _ = writeln!(out, "\noutput feedback over the box: analysis failed: {e}");
            return out;
        }
        Ok(a) => a,
    };
    let _ = writeln!(
        out,
        "\noutput feedback over the box (ANALYSIS, not a guarantee: the realizable output \
         feedback, designed for the nominal plant, at every vertex and on the 3^k grid)"
    );
    let _ = writeln!(
        out,
        "  {:<44} {:>9} {:>12} {:>12}{}",
        "plant",
        "place",
        "‖T_zw‖∞",
        "max Re λ",
        a.limits
            .iter()
            .map(|(n, l)| format!("  {n} ≤ {l}"))
            .collect::<String>()
    );
    for p in &a.points {
        let place = match p.place {
            crate::synthesis::robust_analysis::Place::Vertex => "vertex",
            crate::synthesis::robust_analysis::Place::Interior => "inside",
        };
        let norm = p
            .norm
            .map_or("UNSTABLE".to_string(), |n| format!("{n:.4e}"));
        let peaks: String = p
            .peaks
            .iter()
            .zip(&a.limits)
            .map(|(peak, (_, limit))| match peak {
                Some(v) => format!("  {v:.4e} {}", if v <= limit { "pass" } else { "over" }),
                None => "  –".to_string(),
            })
            .collect();
        let _ = writeln!(
            out,
            "  {:<44} {:>9} {:>12} {:>12.4e}{peaks}",
            p.name, place, norm, p.max_real
        );
    }
    let _ = writeln!(
        out,
        "  {}",
        if a.stable_everywhere() {
            "stable at every point analysed"
        } else {
            "UNSTABLE somewhere in the box (a finding, not an error: no promise was made)"
        }
    );
    out
}

/// Options of `ridegen synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// The spec file (TOML).
    pub spec: PathBuf,
    /// `paper`: Theorems 1 and 2 of the paper as printed (z = C_z x, no control
    /// weighting); `realizable`: weighted outputs with feedthrough, control effort and
    /// sensor noise from the spec's `[synthesis]`.
    #[arg(long, value_enum, default_value_t = FormulationArg::Realizable)]
    pub formulation: FormulationArg,
    /// Also write the designs (JSON) to this file.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Instead of the designs, print the state-feedback γ against a bound on ‖K‖₂.
    #[arg(long)]
    pub sweep: bool,
    /// Instead of the designs, the robust design's γ against a limit of
    /// `[[synthesis.robust.limits]]`: `KIND[:NAME]=FROM..TO:N` sets every limit of that kind
    /// (`output`, `travel`, `tyre_load`, `control`), or only the one on NAME, to N values
    /// evenly from FROM to TO (or to the one value of `KIND[:NAME]=VALUE`), designs each and
    /// says where feasibility breaks, e.g. `control=1000..6000:6`. Each value's row goes to
    /// stderr as soon as it is designed, with its wall time; the table follows on stdout.
    #[arg(long, value_name = "KIND[:NAME]=FROM..TO:N", conflicts_with = "sweep")]
    pub sweep_limit: Option<String>,
    /// The operating point (a `name` of the spec's `[[operating_points]]`) whose linear
    /// model is used; default: `[synthesis] operating_point`, else the first.
    #[arg(long, value_name = "NAME")]
    pub operating_point: Option<String>,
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

/// Runs the command.
pub(crate) fn run(args: SynthArgs) -> Result<(), CliError> {
    let SynthArgs {
        spec,
        formulation,
        json,
        sweep,
        sweep_limit,
        operating_point,
    } = args;
    let loaded = spec::load(&spec)?;
    let derivation = Derivation::at_operating_point(&loaded, operating_point.as_deref())?;
    let formulation = Formulation::from(formulation);
    let failed = |e: SynthesisError| synthesis_failure(&spec, &derivation, &[&e]);
    let model = derivation.model.name.clone();
    if let Some(arg) = sweep_limit {
        let (selector, values) = parse_limit_sweep(&arg)
            .map_err(|e| CliError::Input(format!("--sweep-limit {arg}: {e}")))?;
        let points = limit_sweep_with_progress(&loaded, &derivation, &selector, &values)
            .map_err(|e| robust_failure(&spec, &derivation, &e))?;
        print_out(&limit_sweep_text(&model, &selector, &points))?;
        if let Some(path) = json {
            export::write_document(
                &path,
                &export::synthesis::limit_sweep_json(&model, &selector, &points),
            )?;
        }
        return Ok(());
    }
    if sweep {
        let (header, points) = run_sweep(&derivation, formulation, &model).map_err(failed)?;
        print_out(&sweep_text(&header, &points))?;
        if let Some(path) = json {
            export::write_document(&path, &export::synthesis::sweep_json(&header, &points))?;
        }
        return Ok(());
    }
    let result = crate::synthesis::synthesize(&derivation, formulation).map_err(failed)?;
    // The robust design is built on the realizable formulation's plant: shown with it.
    let robust = (formulation == Formulation::Realizable && derivation.synthesis.robust.is_some())
        .then(|| crate::synthesis::robust_design(&loaded, &derivation));
    // The nominal output feedback analysed over the robust design's box.
    let analysis = match (&robust, result.output_feedback_controller()) {
        (Some(Ok(r)), Some(of)) => {
            Some(crate::synthesis::robust_analysis::output_feedback_over_box(
                &loaded,
                &derivation,
                &of,
                r.energy,
            ))
        }
        _ => None,
    };
    let mut text = synthesis_text(&model, &result);
    if let Some(robust) = &robust {
        text.push_str(&robust_text(robust));
    }
    if let Some(analysis) = &analysis {
        text.push_str(&robust_output_feedback_text(analysis));
    }
    print_out(&text)?;
    if let Some(path) = json {
        let document = export::synthesis::synth_document(
            &model,
            derivation.declared_point_name(),
            &result,
            robust.as_ref(),
            analysis.as_ref(),
        );
        export::write_document(&path, &document)?;
    }
    // The designs that worked are reported and exported; a failed one ends the
    // command with its reason (exit 2 when the input explains it, else 1).
    let mut failure = match result.failures().as_slice() {
        [] => None,
        failures => Some(synthesis_failure(&spec, &derivation, failures)),
    };
    if let Some(Err(e)) = &robust {
        let robust_failure = robust_failure(&spec, &derivation, e);
        failure = Some(match failure {
            Some(first) => first.and(robust_failure),
            None => robust_failure,
        });
    }
    failure.map_or(Ok(()), Err)
}

/// A synthesis error as the user reads it: the spec's file, and the line and column of the
/// `[synthesis]` setting it blames where it blames one.
pub(crate) fn located_synthesis_error(
    spec: &Path,
    derivation: &Derivation,
    e: &SynthesisError,
) -> String {
    let settings = &derivation.synthesis;
    match e.blames(settings).and_then(|s| settings.locations.of(&s)) {
        Some(location) => format!("{location}: {e}"),
        None => format!("{}: {e}", spec.display()),
    }
}

/// The error that ends a command whose designs failed: each failure on its own line, located
/// where a setting explains it; exit code 2 when the input explains every one, else 1.
fn synthesis_failure(
    spec: &Path,
    derivation: &Derivation,
    failures: &[&SynthesisError],
) -> CliError {
    let mut errors: Vec<CliError> = failures
        .iter()
        .map(|e| {
            let located = located_synthesis_error(spec, derivation, e);
            if e.is_input_error() {
                CliError::Input(located)
            } else {
                CliError::Internal(located)
            }
        })
        .collect();
    if errors.len() == 1 {
        errors.remove(0)
    } else {
        CliError::Several(errors)
    }
}

/// A robust design's failure as the user reads it: located at the `[synthesis.robust]`
/// setting it blames; exit code 2 when the spec explains it. A broken comfort promise is one
/// error per output and scenario that breaks it, each with its table of every vertex and
/// located at that output's entry of `comfort_reduction`.
pub(crate) fn robust_failure(
    spec: &Path,
    derivation: &Derivation,
    e: &crate::synthesis::RobustError,
) -> CliError {
    if let RobustError::ComfortPromise { checks } = e {
        let settings = &derivation.synthesis;
        let mut errors: Vec<CliError> = checks
            .iter()
            .filter(|c| c.is_broken())
            .map(|c| {
                let place = settings
                    .locations
                    .of(&Setting::RobustComfort(c.output.clone()))
                    .map_or_else(|| spec.display().to_string(), |l| l.to_string());
                CliError::Input(format!(
                    "{place}: robust state feedback: {}",
                    c.broken_promise_text()
                ))
            })
            .collect();
        return if errors.len() == 1 {
            errors.remove(0)
        } else {
            CliError::Several(errors)
        };
    }
    let located = format!(
        "{}: robust state feedback: {e}",
        e.place(spec, &derivation.synthesis)
    );
    if e.is_input_error() {
        CliError::Input(located)
    } else {
        CliError::Internal(located)
    }
}

/// The state-feedback design without a gain bound, then γ for bounds from its ‖K‖₂ down to
/// 10⁻⁴ of it (two points per decade).
/// [`crate::synthesis::robust::limit_sweep`] one value at a time, each value's row on stderr
/// as soon as it is designed (a long sweep, e.g. the 8-DOF car's at a minute or more per
/// value, shows its progress and keeps what it found if it is stopped); the table on stdout
/// comes after all of them, as without progress.
fn limit_sweep_with_progress(
    spec: &spec::Spec,
    nominal: &Derivation,
    selector: &crate::synthesis::robust::LimitSelector,
    values: &[f64],
) -> Result<Vec<crate::synthesis::robust::LimitSweepPoint>, RobustError> {
    // No values: only the selector's check, so that a wrong one is an error before any output.
    crate::synthesis::robust::limit_sweep(spec, nominal, selector, &[])?;
    for line in limit_sweep_header(&nominal.model.name, selector).lines() {
        super::print_err(line);
    }
    let mut points = Vec::with_capacity(values.len());
    for (index, &value) in values.iter().enumerate() {
        let started = std::time::Instant::now();
        let point = crate::synthesis::robust::limit_sweep(spec, nominal, selector, &[value])?
            .pop()
            .expect("limit_sweep gives one point per value");
        for line in limit_sweep_progress(&point, index, values.len(), started.elapsed()).lines() {
            super::print_err(line);
        }
        points.push(point);
    }
    Ok(points)
}

fn run_sweep<'a>(
    d: &'a Derivation,
    formulation: Formulation,
    model: &'a str,
) -> Result<(SweepHeader<'a>, Vec<crate::synthesis::GainSweepPoint>), SynthesisError> {
    let mut settings = d.synthesis.clone();
    settings.gain_bound = None;
    let opts = SynthesisOptions {
        with_output_feedback: false,
        ..SynthesisOptions::default()
    };
    let free = crate::synthesis::synthesize_with(d, formulation, &settings, &opts)?;
    let sf = free.state_feedback.as_ref().map_err(Clone::clone)?;
    let bounds = crate::synthesis::sweep_bounds(sf.design.gain_norm, 1e4, 9);
    let points =
        crate::synthesis::gain_sweep(d, formulation, &settings, &opts.state_feedback, &bounds)?;
    let header = SweepHeader {
        model,
        operating_point: d.declared_point_name(),
        formulation: formulation.name(),
        passive: free.open_loop_hinf,
        gamma: sf.design.gamma,
        verified: sf.design.closed_loop_norm,
        gain_norm: sf.design.gain_norm,
        max_abs_gain: sf.max_abs_gain,
    };
    Ok((header, points))
}

#[cfg(test)]
mod limit_sweep_tests {
    use super::parse_limit_sweep;

    #[test]
    fn the_sweep_argument_is_kind_name_range_and_count() {
        let (s, v) = parse_limit_sweep("control:f_FL=1000..6000:6").unwrap();
        assert_eq!(
            (s.kind.as_str(), s.name.as_deref()),
            ("control", Some("f_FL"))
        );
        assert_eq!(v, vec![1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0]);
        let (s, v) = parse_limit_sweep("travel=0.5..0.25:3").unwrap();
        assert_eq!((s.kind.as_str(), s.name), ("travel", None));
        assert_eq!(v, vec![0.5, 0.375, 0.25]);
        // Names with spaces (a spring's) are kept whole.
        let (s, _) = parse_limit_sweep("travel:suspension FL=0.1..0.2:2").unwrap();
        assert_eq!(s.name.as_deref(), Some("suspension FL"));
        // One value: written alone, or as a range of one.
        let (s, v) = parse_limit_sweep("travel:suspension FL=0.2").unwrap();
        assert_eq!((s.name.as_deref(), v), (Some("suspension FL"), vec![0.2]));
        assert_eq!(
            parse_limit_sweep("control=3000..3000:1").unwrap().1,
            vec![3000.0]
        );
        for bad in [
            "control",
            "force=1..2:2",
            "control=1..2",
            "control=1-2:2",
            "control=0..2:2",
            "control=1..2:1",
            "control=1..2:0",
            "control=1..2:101",
            "control=1..x:2",
            "control=x",
            "control=-3",
            "control=",
        ] {
            let e = parse_limit_sweep(bad).unwrap_err();
            assert!(e.contains("expected"), "{bad}: {e}");
        }
    }
}
