//! The HTML report renders in a real browser: headless Chromium loads `report.html` from disk
//! (no network), and the test checks that the screenshot is not blank, that the browser logs
//! no console error, and that every plot is in the rendered DOM with its SVG.
//!
//! Chromium must be installed (Debian: `apt-get install -y chromium`; `.ci/run` installs it).
//! Without it this test fails and says so: a report nobody has seen render is not tested.

use crate::support::browser;

use crate::support::browser::browse;
use crate::support::controllers::{output_feedback, state_feedback};
use crate::support::derive_file;
use ridegen::report::{self, DesignSummary, FIGURE_NAMES, Report};
use ridegen::sim::metrics::{self, MetricsTable};
use ridegen::sim::{ScenarioSettings, run};

#[test]
fn report_renders_in_headless_chromium() {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let settings = ScenarioSettings {
        wheelbase: Some(2.4),
        ..ScenarioSettings::default()
    };
    let sf = state_feedback(&d);
    let of = output_feedback(&d);
    let sim = run(
        &d,
        &settings,
        &[
            ("test LQR".into(), sf.clone()),
            ("test observer".into(), of),
        ],
    )
    .unwrap();
    let table = MetricsTable::new(&metrics::evaluate(&d, &sim).unwrap());
    let figures = report::figures(&d, &sim).unwrap();
    let names: Vec<&str> = figures.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, FIGURE_NAMES);
    let html = report::html(&Report {
        title: "ridegen test report".into(),
        derivation: &d,
        designs: vec![DesignSummary::of_controller(
            "test LQR",
            "state feedback",
            &sf,
            1.0,
            Some(0.5),
        )],
        scenario: Some(sim.excitation.describe()),
        metrics: Some(table),
        figures,
        robust: None,
    })
    .unwrap();
    // Self-contained: nothing to fetch.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(!html.contains("<script") && !html.contains("<link"));

    let dir = std::env::temp_dir().join(format!("ridegen-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("report.html");
    std::fs::write(&page, &html).unwrap();

    // No console error, every plot with its SVG, a screenshot that is not blank.
    browser::assert_renders(&page, &dir, &FIGURE_NAMES);
    // Beyond that: every plot has drawn lines, and every equation is MathML.
    let (dom, _) = browse(&page, &dir.join("profile-dom-2"), &["--dump-dom"]);
    for name in FIGURE_NAMES {
        let at = dom.find(&format!("id=\"figure-{name}\"")).unwrap();
        let end = at + dom[at..].find("</figure>").unwrap();
        assert!(
            dom[at..end].contains("<polyline") || dom[at..end].contains("<path"),
            "{name}"
        );
    }
    assert_eq!(dom.matches("<math").count(), d.model.coordinates.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_equation_of_every_spec_converts_to_mathml() {
    use ridegen::expr::Latex;
    use ridegen::report::latex_to_mathml;
    for spec in [
        "quarter_car.toml",
        "half_car_pitch.toml",
        "full_car_8dof_seat.toml",
    ] {
        let d = derive_file(&format!("specs/{spec}"));
        for e in &d.equations.equations {
            let latex = format!(
                "{} = {}",
                d.model.equation_side(&e.lhs, &Latex),
                d.model.equation_side(&e.rhs, &Latex)
            );
            let mathml =
                latex_to_mathml(&latex, true).unwrap_or_else(|err| panic!("{spec}: {err}"));
            assert!(mathml.contains("<mo>=</mo>"), "{mathml}");
        }
    }
}

/// A loop whose accelerations peak far above the passive car's (here the test LQR's, scaled
/// up by 10) gets the accelerations figure a second, zoomed panel per quantity with the
/// others, each curve in the colour it has on the full axes; without such a loop, no zoom.
#[test]
fn loud_loops_get_a_zoomed_panel_without_them() {
    let d = derive_file("specs/full_car_8dof_seat.toml");
    let settings = ScenarioSettings {
        wheelbase: Some(2.4),
        ..ScenarioSettings::default()
    };
    let sf = state_feedback(&d);
    let mut sim = run(
        &d,
        &settings,
        &[("quiet".into(), sf.clone()), ("loud".into(), sf)],
    )
    .unwrap();
    let quiet = report::figures::accelerations(&d, &sim).unwrap();
    let passive_peak = |sim: &ridegen::sim::Simulation| sim.loops[0].response.acceleration.amax();
    assert!(sim.loops[1].response.acceleration.amax() <= 3.0 * passive_peak(&sim));
    assert_eq!(quiet.panels.len(), 3, "seat, pitch, roll; no zoom");

    sim.loops[2].response.acceleration *= 10.0;
    let loud = report::figures::accelerations(&d, &sim).unwrap();
    let zoomed: Vec<_> = loud
        .panels
        .iter()
        .filter(|p| p.title.contains("within"))
        .collect();
    assert!(!zoomed.is_empty());
    for panel in zoomed {
        let labels: Vec<&str> = panel.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["passive", "quiet"], "{}", panel.title);
        let colours: Vec<_> = panel.series.iter().map(|s| s.colour).collect();
        assert_eq!(colours, [Some(0), Some(1)]);
    }
}
