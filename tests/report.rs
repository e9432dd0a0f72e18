//! The HTML report renders in a real browser: headless Chromium loads `report.html` from disk
//! (no network), and the test checks that the screenshot is not blank, that the browser logs
//! no console error, and that every plot is in the rendered DOM with its SVG.
//!
//! Chromium must be installed (Debian: `apt-get install -y chromium`; `.ci/run` installs it).
//! Without it this test fails and says so: a report nobody has seen render is not tested.

mod browser;
mod sim_common;

use browser::{browse, console_errors};
use ridegen::report::{self, DesignSummary, FIGURE_NAMES, Report};
use ridegen::sim::metrics::{self, MetricsTable};
use ridegen::sim::{ScenarioSettings, run};
use sim_common::{derive, output_feedback, state_feedback};

#[test]
fn report_renders_in_headless_chromium() {
    let d = derive("full_car_8dof_seat.toml");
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
        scenario: Some(sim.road.describe()),
        metrics: Some(table),
        figures,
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

    // The rendered DOM: every plot, with its SVG; the equations as MathML.
    let (dom, stderr) = browse(&page, &dir.join("profile-dom"), &["--dump-dom"]);
    assert!(
        console_errors(&stderr).is_empty(),
        "{:?}",
        console_errors(&stderr)
    );
    for name in FIGURE_NAMES {
        let marker = format!("<figure class=\"plot\" id=\"figure-{name}\">");
        let at = dom
            .find(&marker)
            .unwrap_or_else(|| panic!("plot `{name}` missing from the rendered page"));
        let end = at + dom[at..].find("</figure>").unwrap();
        assert!(dom[at..end].contains("<svg"), "plot `{name}` has no SVG");
        assert!(dom[at..end].contains("<polyline") || dom[at..end].contains("<path"));
    }
    assert_eq!(dom.matches("<math").count(), d.model.coordinates.len());

    // The screenshot: not blank.
    let shot = dir.join("shot.png");
    let (_, stderr) = browse(
        &page,
        &dir.join("profile-shot"),
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1200,2400",
            "--hide-scrollbars",
        ],
    );
    assert!(
        console_errors(&stderr).is_empty(),
        "{:?}",
        console_errors(&stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    let channels = info.color_type.samples();
    let pixels = &pixels[..info.buffer_size()];
    let total = pixels.len() / channels;
    let ink = pixels
        .chunks(channels)
        .filter(|p| p[..3].iter().any(|v| *v < 200))
        .count();
    assert!(
        ink * 100 > total,
        "the screenshot is blank: {ink} of {total} pixels are not white"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_equation_of_every_spec_converts_to_mathml() {
    use ridegen::expr::Latex;
    use ridegen::report::mathml::latex_to_mathml;
    for spec in [
        "quarter_car.toml",
        "half_car_pitch.toml",
        "full_car_8dof_seat.toml",
    ] {
        let d = derive(spec);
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
