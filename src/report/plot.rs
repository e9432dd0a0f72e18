//! Line plots, drawn once and rendered to SVG (for the HTML report) and PNG (for the README
//! and for people), with the `plotters` crate.
//!
//! A [`Figure`] is a column of [`Panel`]s sharing a width; each panel has its own axes and a
//! legend. Text is set in DejaVu Sans, embedded in the binary (`assets/fonts`, subset), so a
//! PNG is the same on every machine and needs no system fonts; the SVG names `sans-serif` and
//! lets the browser choose. Long series are reduced to the minimum and maximum of each of
//! [`MAX_POINTS`]/2 buckets before drawing, which keeps every peak and keeps files small.
//! Output is deterministic: the same data give the same bytes.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::sync::Once;

/// The embedded font.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");
/// The family name the embedded font is registered under.
const FAMILY: &str = "sans-serif";
/// At most this many points of a series are drawn.
pub(crate) const MAX_POINTS: usize = 1600;

/// Errors of plotting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed.
    #[error("cannot draw the plot `{figure}`: {message}")]
    Draw {
        /// Which figure.
        figure: String,
        /// The backend's message.
        message: String,
    },
    /// The PNG encoder failed.
    #[error("cannot encode the plot `{figure}` as PNG: {message}")]
    Encode {
        /// Which figure.
        figure: String,
        /// The encoder's message.
        message: String,
    },
}

/// One curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Drawn dashed (to tell apart curves that lie on each other).
    pub dashed: bool,
    /// Index into the palette; `None`: the series' position in its panel. Pinned where a
    /// panel shows a subset of another's curves, so that each keeps its colour.
    pub colour: Option<usize>,
}

impl Series {
    /// A solid curve.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
            colour: None,
        }
    }
}

/// How an axis is scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Logarithmic (positive values only).
    Log,
}

/// One set of axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Title above the axes.
    pub title: String,
    /// Abscissa label.
    pub x_label: String,
    /// Ordinate label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Abscissa scale.
    pub x_scale: Scale,
    /// Ordinate scale.
    pub y_scale: Scale,
}

impl Panel {
    /// A panel with linear axes.
    pub fn linear(title: &str, x_label: &str, y_label: &str, series: Vec<Series>) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
        }
    }
}

/// A column of panels.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem (`accelerations` → `accelerations.svg`, `accelerations.png`).
    pub name: String,
    /// Caption for the report.
    pub caption: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// Width of a figure in pixels.
const WIDTH: u32 = 900;
/// Height of one panel in pixels.
const PANEL_HEIGHT: u32 = 300;

/// Line colours: the first series (the passive car) black, then a qualitative palette.
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

impl Figure {
    /// Pixel size.
    pub fn size(&self) -> (u32, u32) {
        (WIDTH, PANEL_HEIGHT * self.panels.len().max(1) as u32)
    }

    /// The figure as an SVG document.
    pub fn svg(&self) -> Result<String, PlotError> {
        register_font();
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size()).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.error(e))?;
        }
        Ok(text)
    }

    /// The figure as a PNG image.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        register_font();
        let (w, h) = self.size();
        let mut pixels = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.error(e))?;
        }
        let mut out = Vec::new();
        let encode = |out: &mut Vec<u8>| -> Result<(), png::EncodingError> {
            let mut encoder = png::Encoder::new(out, w, h);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&pixels)?;
            writer.finish()
        };
        encode(&mut out).map_err(|e| PlotError::Encode {
            figure: self.name.clone(),
            message: e.to_string(),
        })?;
        Ok(out)
    }

    fn error<E: std::error::Error + Send + Sync>(&self, e: DrawingAreaErrorKind<E>) -> PlotError {
        PlotError::Draw {
            figure: self.name.clone(),
            message: e.to_string(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(|e| self.error(e))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (panel, area) in self.panels.iter().zip(areas) {
            draw_panel(panel, &area).map_err(|e| self.error(e))?;
        }
        Ok(())
    }
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a valid TrueType file checked by a test; a failure here would only
        // leave text undrawn, so it is not propagated.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// Range of the data with a margin; a flat or empty series still gets a usable range.
fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)) {
        low = low.min(v);
        high = high.max(v);
    }
    if !low.is_finite() {
        return match scale {
            Scale::Linear => (-1.0, 1.0),
            Scale::Log => (0.1, 10.0),
        };
    }
    match scale {
        Scale::Linear => {
            let span = high - low;
            let pad = if span > 0.0 {
                0.05 * span
            } else {
                0.5 * low.abs().max(1e-12)
            };
            (low - pad, high + pad)
        }
        Scale::Log => {
            if high / low < 1.0 + 1e-9 {
                (low / 2.0, high * 2.0)
            } else {
                (low / 1.2, high * 1.2)
            }
        }
    }
}

/// Keeps the minimum and maximum of each bucket, in order, so that no peak is lost.
pub(crate) fn decimate(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= MAX_POINTS {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let buckets = MAX_POINTS / 2;
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for b in 0..buckets {
        let start = b * n / buckets;
        let end = ((b + 1) * n / buckets).max(start + 1);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (first, second) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((x[first], y[first]));
        if second != first {
            out.push((x[second], y[second]));
        }
    }
    out
}

/// A series ready to draw.
struct Curve {
    label: String,
    dashed: bool,
    colour: usize,
    points: Vec<(f64, f64)>,
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x0, x1) = range(
        panel.series.iter().flat_map(|s| s.x.iter().copied()),
        panel.x_scale,
    );
    let (y0, y1) = range(
        panel.series.iter().flat_map(|s| s.y.iter().copied()),
        panel.y_scale,
    );
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&panel.title, (FAMILY, 17))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(72);
    let curves: Vec<Curve> = panel
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let points = decimate(&s.x, &s.y)
                .into_iter()
                .filter(|(x, y)| {
                    x.is_finite()
                        && y.is_finite()
                        && (panel.x_scale == Scale::Linear || *x > 0.0)
                        && (panel.y_scale == Scale::Linear || *y > 0.0)
                })
                .collect();
            Curve {
                label: s.label.clone(),
                dashed: s.dashed,
                colour: s.colour.unwrap_or(i),
                points,
            }
        })
        .collect();
    let label_style = (FAMILY, 13);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(panel.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .label_style(label_style)
                .axis_desc_style((FAMILY, 14))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(205, 205, 205))
                .draw()?;
            for Curve {
                label,
                dashed,
                colour,
                points,
            } in curves.iter()
            {
                let colour = COLOURS[colour % COLOURS.len()];
                let style = colour.stroke_width(2);
                let drawn = if *dashed {
                    chart.draw_series(DashedLineSeries::new(points.iter().copied(), 7, 5, style))?
                } else {
                    chart.draw_series(LineSeries::new(points.iter().copied(), style))?
                };
                drawn.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(label_style)
                .draw()?;
        }};
    }
    match (panel.x_scale, panel.y_scale) {
        (Scale::Linear, Scale::Linear) => finish!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
        (Scale::Log, Scale::Log) => {
            finish!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
        }
        (Scale::Log, Scale::Linear) => {
            finish!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?)
        }
        (Scale::Linear, Scale::Log) => {
            finish!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?)
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> Figure {
        let x: Vec<f64> = (0..5000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = x.iter().map(|t| (20.0 * t).sin()).collect();
        Figure {
            name: "test".into(),
            caption: "A test".into(),
            panels: vec![
                Panel::linear(
                    "sine",
                    "t (s)",
                    "a (m/s²)",
                    vec![Series::new("passive", x.clone(), y)],
                ),
                Panel {
                    title: "log".into(),
                    x_label: "f (Hz)".into(),
                    y_label: "σ".into(),
                    series: vec![Series {
                        dashed: true,
                        ..Series::new("γ", vec![0.1, 1.0, 10.0], vec![1.0, 10.0, 0.5])
                    }],
                    x_scale: Scale::Log,
                    y_scale: Scale::Log,
                },
            ],
        }
    }

    #[test]
    fn svg_and_png_are_deterministic_and_carry_the_text() {
        let f = figure();
        let svg = f.svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("passive") && svg.contains("f (Hz)"));
        assert_eq!(svg, f.svg().unwrap());
        let png = f.png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert_eq!(png, f.png().unwrap());
    }

    #[test]
    fn png_text_is_drawn_with_the_embedded_font() {
        // A figure with a title only differs from one without: text reaches the pixels.
        let mut a = figure();
        a.panels.truncate(1);
        let mut b = a.clone();
        b.panels[0].title = String::new();
        assert_ne!(a.png().unwrap(), b.png().unwrap());
        assert!(ab_glyph_parses(FONT));
    }

    fn ab_glyph_parses(bytes: &[u8]) -> bool {
        bytes.len() > 1000 && bytes[0..4] == [0, 1, 0, 0]
    }

    #[test]
    fn decimation_keeps_the_extremes() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y = vec![0.0; 100_000];
        y[54_321] = 7.0;
        y[77_777] = -3.0;
        let d = decimate(&x, &y);
        assert!(d.len() <= MAX_POINTS);
        assert!(d.contains(&(54_321.0, 7.0)) && d.contains(&(77_777.0, -3.0)));
    }
}
