//! The HTML report: one self-contained file (`report.html`) with no script and no network —
//! inline CSS, equations as MathML, matrices as tables, plots as inline SVG.
//!
//! Sections: the model (coordinates, inputs), the equations of motion, the linear matrices
//! (M, C, K, F, G; A, B, E folded), the controller designs ([`DesignSummary`]: γ, its
//! independent verification, gain sizes), the scenario and metrics table, and the figures.
//! Every figure is a `<figure class="plot" id="figure-NAME">`, so a test (or a reader's
//! link) can find each one.

use super::mathml::{MathError, latex_to_mathml};
use super::plot::{Figure, PlotError};
use crate::audit::render::format_g;
use crate::control::Controller;
use crate::escape::html_text;
use crate::expr::Latex;
use crate::mechanics::{Derivation, Verdict};
use crate::sim::metrics::{MetricsTable, format_change, format_value};
use crate::synthesis::RobustSynthesis;
use crate::synthesis::robust_analysis::{OutputFeedbackAnalysis, Place, WorstCase};
use nalgebra::DMatrix;
use std::fmt::Write;

/// Errors of report generation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReportError {
    /// An equation could not be converted to MathML.
    #[error("cannot render an equation: {0}")]
    Math(#[from] MathError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// What the report says about one controller design. The synthesis fills it; the report only
/// shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSummary {
    /// The design's name, as in the metrics table.
    pub name: String,
    /// `state feedback` or `output feedback` (and the formulation, e.g. `paper eq. (36)`).
    pub structure: String,
    /// γ claimed by the synthesis.
    pub gamma: f64,
    /// ‖T_zw‖∞ of the closed loop computed independently (e.g. by `hinf_norm`), if done.
    pub verified_norm: Option<f64>,
    /// Relative tolerance of the verification: verified if norm ≤ γ (1 + tolerance).
    pub tolerance: f64,
    /// Gain matrices and their sizes, e.g. `K 5×16`.
    pub gains: Vec<(String, usize, usize, f64)>,
    /// Free text (solver status, scaling, remarks).
    pub notes: String,
}

impl DesignSummary {
    /// A summary with the gain sizes and largest entries read from the controller.
    pub fn of_controller(
        name: &str,
        structure: &str,
        controller: &Controller,
        gamma: f64,
        verified_norm: Option<f64>,
    ) -> DesignSummary {
        let entry =
            |label: &str, m: &DMatrix<f64>| (label.to_string(), m.nrows(), m.ncols(), m.amax());
        let gains = match controller {
            Controller::StateFeedback { k } => vec![entry("K", k)],
            Controller::OutputFeedback { ac, bc, cc, dc }
            | Controller::DynamicStateFeedback { ac, bc, cc, dc } => vec![
                entry("Ac", ac),
                entry("Bc", bc),
                entry("Cc", cc),
                entry("Dc", dc),
            ],
        };
        DesignSummary {
            name: name.into(),
            structure: structure.into(),
            gamma,
            verified_norm,
            tolerance: 1e-3,
            gains,
            notes: String::new(),
        }
    }

    /// Whether the verification confirms γ.
    pub fn verified(&self) -> Option<bool> {
        self.verified_norm
            .map(|norm| norm <= self.gamma * (1.0 + self.tolerance))
    }
}

/// Everything a report shows.
#[derive(Clone, Debug)]
pub struct Report<'a> {
    /// Page title.
    pub title: String,
    /// The model.
    pub derivation: &'a Derivation,
    /// Controller designs (may be empty).
    pub designs: Vec<DesignSummary>,
    /// A sentence describing the scenario, if one was simulated.
    pub scenario: Option<String>,
    /// The metrics table, if one was simulated.
    pub metrics: Option<MetricsTable>,
    /// The figures.
    pub figures: Vec<Figure>,
    /// The robust design of `[synthesis.robust]`, if the spec declares one.
    pub robust: Option<RobustSummary>,
}

/// What the report shows of the robust design: its verification at every vertex and the
/// worst case of each metric over the vertices.
#[derive(Clone, Debug)]
pub struct RobustSummary {
    /// The verified design.
    pub result: RobustSynthesis,
    /// The exported controller's order (0: u = K x).
    pub order: usize,
    /// Per metric, the worst value over the vertices, where, and the passive car there.
    pub worst: Vec<WorstCase>,
    /// The nominal realizable output feedback analysed over the box, if there is one.
    pub output_feedback: Option<OutputFeedbackAnalysis>,
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;\
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}h1{font-size:1.7em}h2{border-bottom:1px solid #ccc;\
padding-bottom:.2em;margin-top:1.8em}table{border-collapse:collapse;margin:.8em 0;font-size:.9em}\
td,th{border:1px solid #ccc;padding:.25em .55em;text-align:right}th{background:#f3f3f3}\
td.l,th.l{text-align:left}.better{color:#11772a}.worse{color:#b3261e}.eq{overflow-x:auto;margin:.5em 0}\
figure.plot{margin:1.5em 0}figure.plot svg{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#444}details{margin:.6em 0}.matrix{overflow-x:auto}code{font-size:.95em}";

/// Renders the report as one HTML document.
pub fn html(report: &Report<'_>) -> Result<String, ReportError> {
    let d = report.derivation;
    let m = &d.model;
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n<p>{}</p>\n",
        html_text(&report.title),
        html_text(&report.title),
        html_text(&m.description)
    );

    // Contents.
    out.push_str("<nav><ol>");
    let mut sections = vec![
        ("model", "Model"),
        ("equations", "Equations of motion"),
        ("matrices", "Linear model"),
    ];
    if !report.designs.is_empty() {
        sections.push(("designs", "Controller designs"));
    }
    if report.robust.is_some() {
        sections.push(("robust", "Robust design"));
    }
    if report.metrics.is_some() {
        sections.push(("metrics", "Metrics"));
    }
    if !report.figures.is_empty() {
        sections.push(("figures", "Figures"));
    }
    for (id, title) in &sections {
        let _ = write!(out, "<li><a href=\"#{id}\">{title}</a></li>");
    }
    out.push_str("</ol></nav>\n");

    // Model.
    out.push_str("<h2 id=\"model\">Model</h2>\n");
    let _ = writeln!(out, "<p>Model <code>{}</code>.</p>", html_text(&m.name));
    let variables = |out: &mut String,
                     caption: &str,
                     list: &[crate::mechanics::model::VariableInfo]| {
        if list.is_empty() {
            return;
        }
        let _ = write!(
            out,
            "<table><caption>{caption}</caption><tr><th class=\"l\">name</th><th class=\"l\">unit</th><th class=\"l\">description</th></tr>"
        );
        for v in list {
            let _ = write!(
                out,
                "<tr><td class=\"l\"><code>{}</code></td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                html_text(&v.name),
                html_text(&v.unit),
                html_text(&v.description)
            );
        }
        out.push_str("</table>\n");
    };
    variables(&mut out, "Generalized coordinates", &m.coordinates);
    variables(&mut out, "Controls", &m.controls);
    variables(&mut out, "Disturbances", &m.disturbances);

    // Equations.
    out.push_str("<h2 id=\"equations\">Equations of motion</h2>\n<p>Derived by the Euler–Lagrange equation, one per coordinate (definitions folded).</p>\n");
    for e in &d.equations.equations {
        let latex = format!(
            "{} = {}",
            m.equation_side(&e.lhs, &Latex),
            m.equation_side(&e.rhs, &Latex)
        );
        let _ = writeln!(
            out,
            "<div class=\"eq\">{}</div>",
            latex_to_mathml(&latex, true)?
        );
    }

    // Matrices.
    out.push_str("<h2 id=\"matrices\">Linear model</h2>\n<p>M δq̈ + C δq̇ + K δq = F u + G d + G<sub>rate</sub> ḋ about the static equilibrium; ẋ = A x + B u + E w.</p>\n");
    out.push_str(&operating_points_html(d));
    let coordinates: Vec<String> = m.coordinates.iter().map(|c| c.name.clone()).collect();
    let controls = &d.state_space.control_names;
    let disturbances: Vec<String> = m.disturbances.iter().map(|c| c.name.clone()).collect();
    let ss = &d.state_space;
    for (name, matrix, rows, cols) in [
        ("M", &d.linear.m, &coordinates, &coordinates),
        ("C", &d.linear.c, &coordinates, &coordinates),
        ("K", &d.linear.k, &coordinates, &coordinates),
        ("F", &d.linear.f, &coordinates, controls),
        ("G", &d.linear.g, &coordinates, &disturbances),
    ] {
        if matrix.ncols() > 0 {
            out.push_str(&matrix_table(name, matrix, rows, cols));
        }
    }
    out.push_str("<details><summary>State-space matrices A, B, E</summary>\n");
    for (name, matrix, cols) in [
        ("A", &ss.a, &ss.state_names),
        ("B", &ss.b, &ss.control_names),
        ("E", &ss.e, &ss.disturbance_names),
    ] {
        if matrix.ncols() > 0 {
            out.push_str(&matrix_table(name, matrix, &ss.state_names, cols));
        }
    }
    out.push_str("</details>\n");

    // Designs.
    if !report.designs.is_empty() {
        out.push_str("<h2 id=\"designs\">Controller designs</h2>\n<table><tr><th class=\"l\">design</th><th class=\"l\">structure</th><th>γ</th><th>‖T<sub>zw</sub>‖<sub>∞</sub> (verified)</th><th class=\"l\">verification</th><th class=\"l\">gains (size, max |entry|)</th><th class=\"l\">notes</th></tr>\n");
        for design in &report.designs {
            let norm = design
                .verified_norm
                .map_or("not computed".to_string(), format_value);
            let verdict = match design.verified() {
                Some(true) => "<span class=\"better\">confirmed</span>".to_string(),
                Some(false) => {
                    "<span class=\"worse\">NOT confirmed: the closed-loop norm exceeds γ</span>"
                        .to_string()
                }
                None => "not verified".to_string(),
            };
            let gains: Vec<String> = design
                .gains
                .iter()
                .map(|(n, r, c, max)| format!("{} {r}×{c} ({})", html_text(n), format_value(*max)))
                .collect();
            let _ = writeln!(
                out,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{norm}</td><td class=\"l\">{verdict}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                html_text(&design.name),
                html_text(&design.structure),
                format_value(design.gamma),
                gains.join(", "),
                html_text(&design.notes)
            );
        }
        out.push_str("</table>\n");
    }

    if let Some(robust) = &report.robust {
        out.push_str(&robust_html(robust));
    }

    // Metrics.
    if let Some(table) = &report.metrics {
        out.push_str("<h2 id=\"metrics\">Metrics</h2>\n");
        if let Some(s) = &report.scenario {
            let _ = writeln!(out, "<p>Scenario: {}.</p>", html_text(s));
        }
        out.push_str(&metrics_table(table));
    }

    // Figures.
    if !report.figures.is_empty() {
        out.push_str("<h2 id=\"figures\">Figures</h2>\n");
        for figure in &report.figures {
            let svg = figure.svg()?;
            let svg = svg
                .trim_start_matches("<?xml version=\"1.0\" encoding=\"UTF-8\"?>")
                .trim_start();
            let _ = writeln!(
                out,
                "<figure class=\"plot\" id=\"figure-{}\">\n{svg}\n<figcaption>{}</figcaption>\n</figure>",
                html_text(&figure.name),
                html_text(&figure.caption)
            );
        }
    }
    out.push_str("</body>\n</html>\n");
    Ok(out)
}

/// A matrix as an HTML table with row and column names.
fn matrix_table(name: &str, matrix: &DMatrix<f64>, rows: &[String], cols: &[String]) -> String {
    let mut out = format!(
        "<div class=\"matrix\"><table><caption>{}</caption><tr><th></th>",
        html_text(name)
    );
    for c in cols {
        let _ = write!(out, "<th><code>{}</code></th>", html_text(c));
    }
    out.push_str("</tr>");
    for (i, r) in rows.iter().enumerate().take(matrix.nrows()) {
        let _ = write!(
            out,
            "<tr><th class=\"l\"><code>{}</code></th>",
            html_text(r)
        );
        for j in 0..matrix.ncols() {
            let v = matrix[(i, j)];
            let _ = write!(
                out,
                "<td>{}</td>",
                if v == 0.0 { "0".into() } else { format_g(v, 4) }
            );
        }
        out.push_str("</tr>");
    }
    out.push_str("</table></div>\n");
    out
}

/// The robust design's section: γ, every vertex's verified norms, each limit's guaranteed
/// and simulated peaks with pass/fail, the check inside the box, and the worst case of each
/// metric over the vertices.
fn robust_html(summary: &RobustSummary) -> String {
    let r = &summary.result;
    let mut out = String::from("<h2 id=\"robust\">Robust design</h2>\n");
    let exported = if summary.order == 0 {
        "u = Kx".to_string()
    } else {
        format!(
            "a dynamic state feedback of order {} (it runs the weights' filters)",
            summary.order
        )
    };
    let _ = writeln!(
        out,
        "<p>One state feedback for every vertex of <code>[synthesis.robust]</code> ({}: \
         the corners of the parameter box, re-derived, times the fault modes), exported as {}. \
         γ = {} is guaranteed at every vertex (optimum γ* = {}); the limits hold for every road \
         input of energy ∫wᵀw dt ≤ E = {} ({}). Each number below is verified without the LMI \
         solver.</p>",
        crate::wording::count(r.vertices.len(), "vertex"),
        html_text(&exported),
        format_value(r.design.gamma),
        format_value(r.design.gamma_reached),
        format_value(r.energy),
        html_text(&r.energy_source)
    );
    out.push_str("<table><tr><th class=\"l\">vertex</th><th>‖T<sub>zw</sub>‖<sub>∞</sub></th><th>passive ‖T<sub>zw</sub>‖<sub>∞</sub></th><th>max Re λ</th><th class=\"l\">γ</th></tr>\n");
    for v in &r.vertices {
        let verdict = if v.closed_loop_norm <= r.design.gamma {
            "<span class=\"better\">≤ γ</span>"
        } else {
            "<span class=\"worse\">above γ</span>"
        };
        let _ = writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{verdict}</td></tr>",
            html_text(&v.name),
            format_value(v.closed_loop_norm),
            format_value(v.passive_norm),
            format_value(v.max_real)
        );
    }
    out.push_str("</table>\n");
    let limits = r.vertices.first().map_or(0, |v| v.limits.len());
    if limits > 0 {
        let road = r.road.as_deref().map_or(String::new(), |road| {
            format!(
                "; on the road scenario {} (reported, not promised)",
                html_text(road)
            )
        });
        let _ = writeln!(
            out,
            "<p>Limits: the guaranteed peak is the exact worst case over every disturbance of \
             energy ≤ E; the simulated one is on the bump{road}. What proves them: {}.</p>",
            html_text(&r.limits_proof().unwrap_or_default())
        );
        out.push_str("<table><tr><th class=\"l\">limit</th><th class=\"l\">vertex</th><th>guaranteed peak</th><th>bump peak</th><th>road peak</th><th class=\"l\">verdict</th></tr>\n");
        for i in 0..limits {
            for v in &r.vertices {
                let l = &v.limits[i];
                let verdict = if l.passes(r.energy, r.bump_energy) {
                    "<span class=\"better\">pass</span>"
                } else {
                    "<span class=\"worse\">FAIL</span>"
                };
                let or_dash = |p: Option<f64>| p.map_or("–".to_string(), format_value);
                let _ = writeln!(
                    out,
                    "<tr><td class=\"l\">{} ≤ {}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{verdict}</td></tr>",
                    html_text(&l.name),
                    format_value(l.limit),
                    html_text(&v.name),
                    format_value(l.guaranteed),
                    or_dash(l.bump_peak),
                    or_dash(l.road_peak)
                );
            }
        }
        out.push_str("</table>\n");
    }
    if !r.comfort.is_empty() {
        out.push_str(&comfort_html(&r.comfort));
    }
    let interior = &r.interior;
    if interior.plants > 0 {
        let worst = interior
            .worst_norm
            .as_ref()
            .map_or(String::new(), |(n, at)| {
                format!(
                    "; largest ‖T<sub>zw</sub>‖<sub>∞</sub> {} at {}",
                    format_value(*n),
                    html_text(at)
                )
            });
        let _ = writeln!(
            out,
            "<p>Inside the box (checked, not proved): {} plants of the 3<sup>k</sup> grid in every \
             fault mode{worst}.</p>",
            interior.plants
        );
    }
    if let Some(a) = &summary.output_feedback {
        out.push_str(&output_feedback_html(a));
    }
    if !summary.worst.is_empty() {
        out.push_str("<p>The exported controller simulated at every vertex on the scenario: the worst value of each metric, where it occurs, and the passive car at that vertex (also the last two columns of the metrics table).</p>\n");
        out.push_str("<table class=\"metrics\"><tr><th class=\"l\">metric</th><th class=\"l\">unit</th><th>robust, worst case</th><th class=\"l\">at vertex</th><th>passive there</th><th>change</th></tr>\n");
        for w in &summary.worst {
            let change = (w.passive != 0.0).then(|| (w.robust - w.passive) / w.passive);
            let _ = writeln!(
                out,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>",
                html_text(&w.metric),
                html_text(&w.unit),
                format_value(w.robust),
                html_text(&w.vertex),
                format_value(w.passive),
                format_change(change)
            );
        }
        out.push_str("</table>\n");
    }
    out
}

/// The comfort outputs at every vertex: the exported controller's W_k-weighted RMS against
/// the passive car's there, with the promised reduction's pass/FAIL where one is declared.
fn comfort_html(checks: &[crate::synthesis::robust_comfort::ComfortCheck]) -> String {
    let mut out = String::from(
        "<p>Comfort: the exported controller and the passive car simulated at every vertex; \
         the ISO 2631-1 W<sub>k</sub>-weighted RMS of each comfort output, and its reduction \
         against the passive car at the same vertex (a promise of \
         <code>comfort_reduction</code>, or reported for an output of <code>wk</code>).</p>\n\
         <table><tr><th class=\"l\">output</th><th class=\"l\">scenario</th><th class=\"l\">vertex</th><th>passive</th><th>robust</th><th>change</th><th class=\"l\">promise</th></tr>\n",
    );
    for c in checks {
        for v in &c.vertices {
            let verdict = match c.required {
                None => "reported".to_string(),
                Some(r) if c.passes(v) => format!(
                    "≥ {:.1} % below: <span class=\"better\">pass</span>",
                    100.0 * r
                ),
                Some(r) => format!(
                    "≥ {:.1} % below: <span class=\"worse\">FAIL</span>",
                    100.0 * r
                ),
            };
            let _ = writeln!(
                out,
                "<tr><td class=\"l\">{} ({})</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{verdict}</td></tr>",
                html_text(&c.output),
                html_text(&c.unit),
                html_text(&c.scenario),
                html_text(&v.vertex),
                format_value(v.passive),
                format_value(v.robust),
                format_change(Some(-v.reduction()))
            );
        }
    }
    out.push_str("</table>\n");
    out
}

/// The nominal output feedback over the box: an analysis, labelled as such.
fn output_feedback_html(a: &OutputFeedbackAnalysis) -> String {
    let mut out = String::from(
        "<h3>Output feedback over the box (analysis, not a guarantee)</h3>\n<p>The realizable \
         output feedback was designed for the nominal plant only. Here it is analysed at every \
         vertex and on the 3<sup>k</sup> grid of the box: closed-loop stability, \
         ‖T<sub>zw</sub>‖<sub>∞</sub> on the robust design's outputs, and each limit's \
         worst-case peak for the same energy bound. Nothing is promised, and nothing holds \
         between the points.</p>\n<table><tr><th class=\"l\">plant</th><th class=\"l\">place</th><th>max Re λ</th><th>‖T<sub>zw</sub>‖<sub>∞</sub></th>",
    );
    for (name, limit) in &a.limits {
        let _ = write!(
            out,
            "<th>{} ≤ {}</th>",
            html_text(name),
            format_value(*limit)
        );
    }
    out.push_str("</tr>\n");
    for p in &a.points {
        let place = match p.place {
            Place::Vertex => "vertex",
            Place::Interior => "inside",
        };
        let norm = p.norm.map_or(
            "<span class=\"worse\">unstable</span>".to_string(),
            format_value,
        );
        let _ = write!(
            out,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{place}</td><td>{}</td><td>{norm}</td>",
            html_text(&p.name),
            format_value(p.max_real)
        );
        for (peak, (_, limit)) in p.peaks.iter().zip(&a.limits) {
            let cell = match peak {
                Some(v) if v <= limit => format!("{} (within)", format_value(*v)),
                Some(v) => format!("<span class=\"worse\">{} (over)</span>", format_value(*v)),
                None => "–".to_string(),
            };
            let _ = write!(out, "<td>{cell}</td>");
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    out
}

/// The metrics table, with relative changes coloured (lower is better for every metric).
pub(crate) fn metrics_table(table: &MetricsTable) -> String {
    let mut out = String::from(
        "<table class=\"metrics\"><tr><th class=\"l\">metric</th><th class=\"l\">unit</th>",
    );
    for (i, name) in table.loops.iter().enumerate() {
        let _ = write!(out, "<th>{}</th>", html_text(name));
        if i > 0 {
            out.push_str("<th>change</th>");
        }
    }
    out.push_str("</tr>\n");
    for row in &table.rows {
        let _ = write!(
            out,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td>",
            html_text(&row.metric),
            html_text(&row.unit)
        );
        for (i, v) in row.values.iter().enumerate() {
            let _ = write!(out, "<td>{}</td>", format_value(*v));
            if i > 0 {
                let change = row.relative_to_passive[i];
                let class = match change {
                    Some(c) if c < -1e-3 => " class=\"better\"",
                    Some(c) if c > 1e-3 => " class=\"worse\"",
                    _ => "",
                };
                let _ = write!(out, "<td{class}>{}</td>", format_change(change));
            }
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    out
}

/// Where the model is linearized and whether it is stable there: one row per operating point,
/// the selected one (which the matrices, designs and simulations are about) marked `(used)`.
fn operating_points_html(d: &Derivation) -> String {
    let m = &d.model;
    let mut out = String::from(
        "<table><tr><th class=\"l\">operating point</th><th class=\"l\">coordinates and \
         constant inputs</th><th class=\"l\">stability (eigenvalues of A)</th></tr>\n",
    );
    for (index, point) in d.operating_points.iter().enumerate() {
        let verdict =
            point
                .stability
                .as_ref()
                .map_or("eigenvalues not computed".to_string(), |s| {
                    let text = html_text(&s.summary());
                    if s.verdict() == Verdict::Unstable {
                        format!("<span class=\"worse\">{text}</span>")
                    } else {
                        text
                    }
                });
        let name = match (d.declares_operating_points, index == d.selected) {
            (true, true) => format!("{} (used)", point.name()),
            (true, false) => point.name().to_string(),
            (false, _) => "static equilibrium".to_string(),
        };
        let _ = writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{verdict}</td></tr>",
            html_text(&name),
            html_text(&point.linear.point.describe(m)),
        );
    }
    out.push_str("</table>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quarter car with an empty and a loaded point, the loaded one chosen.
    fn two_points(choice: &str) -> Derivation {
        let text = std::fs::read_to_string("specs/quarter_car.toml").unwrap()
            + "\n[[operating_points]]\nname = \"level\"\n\n[[operating_points]]\nname = \
               \"raised\"\ninputs = { zr = 0.05 }\n";
        let spec = crate::spec::from_str(std::path::Path::new("q.toml"), &text).unwrap();
        Derivation::at_operating_point(&spec, Some(choice)).unwrap()
    }

    #[test]
    fn the_operating_point_table_marks_the_selected_point() {
        let raised = operating_points_html(&two_points("raised"));
        assert!(
            raised.contains(">level</td>") && raised.contains(">raised (used)</td>"),
            "{raised}"
        );
        let level = operating_points_html(&two_points("level"));
        assert!(
            level.contains(">level (used)</td>") && level.contains(">raised</td>"),
            "{level}"
        );
    }
}
