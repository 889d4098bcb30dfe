//! The report's figures, drawn with plotters to SVG (inlined in index.html)
//! and PNG. Text uses DejaVu Sans compiled into the binary, so a fresh machine
//! needs no system fonts; nothing time-dependent is drawn, so figures are
//! reproducible. Colours (Okabe–Ito) differ in lightness and every series also
//! has its own marker shape, so figures stay readable in grey-scale print.

use super::labels::{config_label, legend_title, tick};
use crate::error::Error;
use crate::stats::{Metric, Summary, METRICS};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const SIZE: (u32, u32) = (900, 520);

/// Okabe–Ito colours, reordered so neighbours differ most in lightness.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(240, 228, 66),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Whether series `i` is dashed: every other round of the palette, so colour
/// and dash tell series apart past its eight.
fn dashed(i: usize) -> bool {
    (i / PALETTE.len()) % 2 == 1
}

/// Series `i`'s marker shape (of four), turned by one each round of the palette,
/// so no two of the first 24 series share colour, dash and marker.
fn marker(i: usize) -> usize {
    (i + i / PALETTE.len()) % 4
}

/// A rendered figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem under figures/ (…svg and …png).
    pub name: String,
    /// Which metric or view it shows (groups figures in the HTML).
    pub section: String,
    /// Title shown above it.
    pub title: String,
    /// The SVG document.
    pub svg: String,
}

/// One series: a mean line with optional ±σ and min–max bands.
struct Series {
    label: String,
    color: RGBColor,
    /// A dashed line (reference curves), not a solid one.
    dashed: bool,
    marker: usize,
    line: Vec<(f64, f64)>,
    sigma: Option<Vec<(f64, f64, f64)>>,
    range: Option<Vec<(f64, f64, f64)>>,
}

/// What to draw.
enum Plot {
    Lines {
        title: String,
        x_label: String,
        y_label: String,
        series: Vec<Series>,
        legend: bool,
    },
    /// Side-by-side panels of horizontal intervals per category: each panel
    /// has an x label and rows (label, point, low, high).
    Intervals {
        title: String,
        panels: Vec<(String, Vec<(String, f64, f64, f64)>)>,
    },
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("the embedded DejaVu Sans font is not a valid TrueType font");
        }
    });
}

/// Every figure of the report; PNGs are written to `png_dir` as they are drawn.
pub fn render(summary: &Summary, png_dir: &Path) -> Result<Vec<Figure>, Error> {
    register_font();
    let drawn = crate::stats::drawn_configs(&summary.configs);
    let of = |i: &usize| drawn.contains(i);
    // Beyond MAX_DRAWN configurations, each figure says which it shows.
    let which = if drawn.len() < summary.configs.len() {
        format!(", the {} best of {} configurations by IQM of final returns", drawn.len(), summary.configs.len())
    } else {
        String::new()
    };
    let mut plots: Vec<(String, &'static str, Plot)> = Vec::new();
    for (metric, rows) in &summary.per_episode {
        let rows = by_config(rows);
        // One figure per configuration: mean, ±σ band, min–max band.
        for (i, c) in summary.configs.iter().enumerate().filter(|(i, _)| of(i)) {
            let agg: Vec<_> = rows.get(c.config_key.as_str()).cloned().unwrap_or_default();
            if agg.is_empty() {
                continue;
            }
            let n = agg.iter().map(|a| a.n).max().unwrap_or(0);
            let series = Series {
                label: format!("rlsweep (n={n})"),
                color: color(0),
                dashed: false,
                marker: usize::MAX,
                line: agg.iter().map(|a| (a.episode as f64, a.mean)).collect(),
                sigma: Some(
                    agg.iter().map(|a| (a.episode as f64, a.mean - a.std.max(0.0), a.mean + a.std.max(0.0))).collect(),
                ),
                range: Some(agg.iter().map(|a| (a.episode as f64, a.min, a.max)).collect()),
            };
            let title = format!("{}: {} (mean, ±σ, min–max over {n} runs)", config_label(&c.config), metric.label());
            let mut series = vec![series];
            // Reference curves of this configuration: dashed grey mean, grey ±σ band, over our episodes.
            let last = agg.iter().map(|a| a.episode).max().unwrap_or(0);
            for r in
                summary.sweep.report.references.iter().filter(|r| r.metric == metric.name() && r.matches(&c.config))
            {
                let rows: Vec<_> = r.rows.iter().filter(|q| q.episode <= last).collect();
                series.push(Series {
                    label: match r.runs {
                        Some(k) => format!("{} (n={k})", r.label),
                        None => r.label.clone(),
                    },
                    color: RGBColor(110, 110, 110),
                    dashed: true,
                    marker: usize::MAX,
                    line: rows.iter().map(|q| (q.episode as f64, q.mean)).collect(),
                    sigma: Some(rows.iter().map(|q| (q.episode as f64, q.mean - q.std, q.mean + q.std)).collect()),
                    range: None,
                });
            }
            let legend = series.len() > 1;
            plots.push((
                format!("{}_{}", metric.name(), i),
                metric.name(),
                Plot::Lines {
                    title,
                    x_label: summary.x_axis.label().into(),
                    y_label: metric.label().into(),
                    series,
                    legend,
                },
            ));
        }
        // All configurations overlaid: mean and ±σ.
        let series: Vec<Series> = summary
            .configs
            .iter()
            .enumerate()
            .filter(|(i, _)| of(i))
            .filter_map(|(i, c)| {
                let agg: Vec<_> = rows.get(c.config_key.as_str()).cloned().unwrap_or_default();
                (!agg.is_empty()).then(|| Series {
                    label: format!("{} (n={})", config_label(&c.config), agg.iter().map(|a| a.n).max().unwrap_or(0)),
                    color: color(i),
                    dashed: dashed(i),
                    marker: marker(i),
                    line: agg.iter().map(|a| (a.episode as f64, a.mean)).collect(),
                    sigma: Some(
                        agg.iter()
                            .map(|a| (a.episode as f64, a.mean - a.std.max(0.0), a.mean + a.std.max(0.0)))
                            .collect(),
                    ),
                    range: None,
                })
            })
            .collect();
        if !series.is_empty() {
            let title =
                format!("{}: {} (mean and ±σ across runs{which})", legend_title(&summary.sweep.axes), metric.label());
            plots.push((
                format!("{}_all", metric.name()),
                metric.name(),
                Plot::Lines {
                    title,
                    x_label: summary.x_axis.label().into(),
                    y_label: metric.label().into(),
                    series,
                    legend: true,
                },
            ));
        }
    }
    // rliable's sample-efficiency curve: IQM of the test return at each test phase, 95% bootstrap band.
    let series: Vec<Series> = summary
        .configs
        .iter()
        .enumerate()
        .filter(|(i, _)| of(i))
        .filter_map(|(i, c)| {
            let points: Vec<_> = summary.iqm_curves.iter().filter(|p| p.config_key == c.config_key).collect();
            (!points.is_empty()).then(|| Series {
                label: format!("{} (n={})", config_label(&c.config), c.n),
                color: color(i),
                dashed: dashed(i),
                marker: marker(i),
                line: points.iter().map(|p| (p.episode as f64, p.iqm.value)).collect(),
                sigma: Some(points.iter().map(|p| (p.episode as f64, p.iqm.low, p.iqm.high)).collect()),
                range: None,
            })
        })
        .collect();
    if !series.is_empty() {
        plots.push((
            "iqm_curves".into(),
            "efficiency",
            Plot::Lines {
                title: format!("IQM of the test-phase return across runs, with 95% bootstrap CI{which}"),
                x_label: summary.x_axis.label().into(),
                y_label: "IQM of test-phase mean return".into(),
                series,
                legend: true,
            },
        ));
    }
    let with_runs: Vec<_> = summary.configs.iter().enumerate().filter(|(i, c)| c.n > 0 && of(i)).collect();
    if !with_runs.is_empty() {
        let rule = summary.final_return_rule();
        // The best groups by IQM, in their own order.
        let iqms: Vec<f64> = summary.final_aggregates.iter().map(|a| a.iqm.value).collect();
        let aggs: Vec<_> = crate::stats::best_in_order(&iqms, crate::stats::MAX_DRAWN)
            .into_iter()
            .map(|i| &summary.final_aggregates[i])
            .collect();
        let normalized = aggs.iter().any(|a| a.normalized);
        let row = |a: &crate::stats::efficiency::FinalAggregate, e: &crate::stats::robust::Estimate| {
            (format!("{} (n={})", config_label(&a.label), a.n), e.value, e.low, e.high)
        };
        let mut panels = vec![
            ("Median".to_owned(), aggs.iter().map(|a| row(a, &a.median)).collect()),
            ("IQM".to_owned(), aggs.iter().map(|a| row(a, &a.iqm)).collect()),
            ("Mean".to_owned(), aggs.iter().map(|a| row(a, &a.mean)).collect::<Vec<_>>()),
        ];
        if normalized {
            let gaps = aggs.iter().filter_map(|a| a.optimality_gap.as_ref().map(|g| row(a, g))).collect();
            panels.push(("Optimality gap (lower is better)".to_owned(), gaps));
        }
        let scale = if normalized { "Normalised final score" } else { "Final return" };
        plots.push((
            "final_aggregates".into(),
            "final",
            Plot::Intervals {
                title: format!(
                    "{scale} ({}) with 95% stratified-bootstrap CIs",
                    rule.split(" (").next().unwrap_or_default().replace("its ", "the ")
                ),
                panels,
            },
        ));
        // Performance profile: fraction of runs whose final return exceeds τ.
        let all: Vec<f64> = with_runs.iter().flat_map(|(_, c)| c.finals.iter().copied()).collect();
        let (lo, hi) =
            (all.iter().copied().fold(f64::INFINITY, f64::min), all.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let taus: Vec<f64> = (0..=100).map(|i| lo + (hi - lo) * i as f64 / 100.0).collect();
        let series = with_runs
            .iter()
            .map(|(i, c)| Series {
                label: format!("{} (n={})", config_label(&c.config), c.n),
                color: color(*i),
                dashed: dashed(*i),
                marker: marker(*i),
                line: taus
                    .iter()
                    .map(|&t| (t, c.finals.iter().filter(|&&f| f > t).count() as f64 / c.n as f64))
                    .collect(),
                sigma: None,
                range: None,
            })
            .collect();
        plots.push((
            "performance_profile".into(),
            "final",
            Plot::Lines {
                title: format!("Performance profile: fraction of runs with final return > τ{which}"),
                x_label: "τ (final return)".into(),
                y_label: "fraction of runs".into(),
                series,
                legend: true,
            },
        ));
    }
    let png_dir = png_dir.to_path_buf();
    // Each figure on its own (collected in order).
    use rayon::prelude::*;
    plots.into_par_iter().map(|(name, section, plot)| figure(name, section, plot, &png_dir)).collect()
}

/// Aggregates by configuration key, each in its order (episode).
fn by_config(rows: &[crate::stats::aggregate::Aggregate]) -> BTreeMap<&str, Vec<&crate::stats::aggregate::Aggregate>> {
    let mut out: BTreeMap<&str, Vec<&crate::stats::aggregate::Aggregate>> = BTreeMap::new();
    for a in rows {
        out.entry(a.config_key.as_str()).or_default().push(a);
    }
    out
}

fn figure(name: String, section: &str, plot: Plot, png_dir: &Path) -> Result<Figure, Error> {
    let title = match &plot {
        Plot::Lines { title, .. } | Plot::Intervals { title, .. } => title.clone(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, &plot).expect("drawing into a string cannot fail");
        root.present().expect("an SVG string backend always presents");
    }
    let path = png_dir.join(format!("{name}.png"));
    let failed = |e: String| Error::Io { path: path.clone(), source: std::io::Error::other(e) };
    let root = BitMapBackend::new(&path, SIZE).into_drawing_area();
    draw(&root, &plot).map_err(|e| failed(e.to_string()))?;
    root.present().map_err(|e| failed(e.to_string()))?;
    Ok(Figure { name, section: section.to_owned(), title, svg })
}

fn padded(lo: f64, hi: f64) -> Range<f64> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let pad = if hi > lo { (hi - lo) * 0.05 } else { 1.0 };
    (lo - pad)..(hi + pad)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &Plot) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    match plot {
        Plot::Lines { title, x_label, y_label, series, legend } => {
            let xs = series.iter().flat_map(|s| s.line.iter().map(|p| p.0));
            let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
            let ys = series.iter().flat_map(|s| {
                let band = s.range.as_ref().or(s.sigma.as_ref()).into_iter().flatten().flat_map(|b| [b.1, b.2]);
                s.line.iter().map(|p| p.1).chain(band).collect::<Vec<_>>()
            });
            let (y0, y1) =
                ys.filter(|y| y.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
            let mut chart = ChartBuilder::on(root)
                .caption(title, ("sans-serif", 17))
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(72)
                .build_cartesian_2d(if x1 > x0 { x0..x1 } else { padded(x0, x1) }, padded(y0, y1))?;
            chart
                .configure_mesh()
                .x_desc(x_label.as_str())
                .y_desc(y_label.as_str())
                .x_label_formatter(&|x| tick(*x))
                .y_label_formatter(&|y| tick(*y))
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            for s in series {
                for (band, alpha) in [(&s.range, 0.13), (&s.sigma, 0.30)] {
                    if let Some(band) = band {
                        let upper = band.iter().map(|b| (b.0, b.2));
                        let lower = band.iter().rev().map(|b| (b.0, b.1));
                        chart.draw_series(std::iter::once(Polygon::new(
                            upper.chain(lower).collect::<Vec<_>>(),
                            s.color.mix(alpha).filled(),
                        )))?;
                    }
                }
                let (c, m) = (s.color, s.marker);
                if m != usize::MAX {
                    // A marker shape per series (circle, triangle, cross, ring) keeps grey-scale prints readable.
                    let every = (s.line.len() / 12).max(1);
                    let points = s.line.iter().step_by(every).copied();
                    match m % 4 {
                        0 => chart.draw_series(points.map(|p| Circle::new(p, 4, c.filled())))?,
                        1 => chart.draw_series(points.map(|p| TriangleMarker::new(p, 5, c.filled())))?,
                        2 => chart.draw_series(points.map(|p| Cross::new(p, 4, c.stroke_width(2))))?,
                        _ => chart.draw_series(points.map(|p| Circle::new(p, 4, c.stroke_width(2))))?,
                    };
                }
                let drawn = if s.dashed {
                    chart.draw_series(DashedLineSeries::new(s.line.iter().copied(), 7, 5, s.color.stroke_width(2)))?
                } else {
                    chart.draw_series(LineSeries::new(s.line.iter().copied(), s.color.stroke_width(2)))?
                };
                if *legend {
                    let glyph = if m == usize::MAX { "" } else { marker_glyph(m) };
                    // A dashed series shows two dashes in the legend, a solid one a line.
                    let (first, second) = if s.dashed {
                        (vec![(-10, 0), (-2, 0)], vec![(3, 0), (10, 0)])
                    } else {
                        (vec![(-10, 0), (10, 0)], vec![(-10, 0), (10, 0)])
                    };
                    drawn.label(s.label.as_str()).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(first.clone(), c.stroke_width(2))
                            + PathElement::new(second.clone(), c.stroke_width(2))
                            + Text::new(glyph, (-4, -6), ("sans-serif", 12).into_font().color(&c))
                    });
                }
            }
            if *legend {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerRight)
                    .label_font(("sans-serif", 12))
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(160, 160, 160))
                    .draw()?;
            }
        }
        Plot::Intervals { title, panels } => {
            let root = root.titled(title, ("sans-serif", 17))?;
            let (left, rest) = root.split_horizontally(280);
            let areas = rest.split_evenly((1, panels.len().max(1)));
            for (p, ((x_label, rows), area)) in panels.iter().zip(&areas).enumerate() {
                // Category names once, left of the first panel.
                let labels = if p == 0 { Some(&left) } else { None };
                intervals(area, labels, x_label, rows)?;
            }
        }
    }
    Ok(())
}

/// One panel of horizontal intervals; `labels`, when given, is the area left
/// of it where the category names are written.
fn intervals<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: Option<&DrawingArea<DB, Shift>>,
    x_label: &str,
    rows: &[(String, f64, f64, f64)],
) -> DrawResult<DB> {
    let (lo, hi) = rows
        .iter()
        .flat_map(|r| [r.2, r.3, r.1])
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let n = rows.len();
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(8)
        .build_cartesian_2d(padded(lo, hi), -0.5..(n as f64 - 0.5))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .x_labels(4)
        .x_label_formatter(&|x| tick(*x))
        .y_labels(0)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (i, (_, point, low, high)) in rows.iter().enumerate() {
        let (y, c) = (i as f64, color(i));
        chart.draw_series(std::iter::once(Rectangle::new(
            [(*low, y - 0.18), (*high, y + 0.18)],
            c.mix(0.45).filled(),
        )))?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(*point, y - 0.3), (*point, y + 0.3)],
            BLACK.stroke_width(3),
        )))?;
    }
    if let Some(left) = labels {
        // Row i sits at the same height as in the plotting area beside it.
        let (top, bottom) =
            (chart.plotting_area().get_pixel_range().1.start, chart.plotting_area().get_pixel_range().1.end);
        let left_top = left.get_base_pixel().1;
        for (i, (label, ..)) in rows.iter().enumerate() {
            let y = bottom - ((i as f64 + 0.5) / n as f64 * f64::from(bottom - top)) as i32 - left_top;
            left.draw(&Text::new(label.clone(), (8, y - 7), ("sans-serif", 13).into_font().color(&BLACK)))?;
        }
    }
    Ok(())
}

/// The glyph of marker shape `m`, as shown in legends.
fn marker_glyph(m: usize) -> &'static str {
    ["●", "▲", "✕", "○"][m % 4]
}

/// The metrics in display order, for the HTML.
pub fn metric_sections() -> [(Metric, &'static str); 3] {
    [
        (METRICS[0], "Return per episode"),
        (METRICS[1], "Running mean of the last 100 episodes"),
        (METRICS[2], "Test-phase return"),
    ]
}
