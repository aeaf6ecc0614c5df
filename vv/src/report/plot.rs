//! Log-log convergence plots: each error norm of a study against h, with a
//! dashed line of the a-priori order through the finest level, so a reader
//! sees at a glance whether the observed slope matches theory.

use super::{ReportError, positive, write_figure};
use crate::results::Study;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::collections::BTreeSet;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans, embedded so figures render identically on every machine
/// (plotters' `ab_glyph` backend has no system font lookup).
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// Where [`FONT`] comes from, for error messages.
const FONT_FILE: &str = "vv/assets/DejaVuSans.ttf";
/// Font family name the figures ask for; [`FONT`] is registered under it.
pub(super) const FAMILY: &str = "sans-serif";
/// Figure size in pixels, both formats.
pub(super) const SIZE: (u32, u32) = (800, 600);
/// Series colours (Tableau 10), cycled by norm; a norm's reference line is
/// the same hue, darker, so it stays visible where it lies on the data.
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Writes the convergence plot of `study` as SVG to `svg` and as an
/// 800×600 PNG to `png`.
///
/// x is h [m] and y each error norm of `level.errors`, both logarithmic;
/// every norm is one series (line and markers). For every norm with an
/// [`OrderFit`](crate::results::OrderFit), the legend reads
/// `L2: observed 2.01 (expected 2)` and a dashed line of slope `expected`
/// passes through the finest level's error. Levels whose h or error cannot
/// be shown on log axes (zero, negative, not finite) are left out; a study
/// with no such point at all is an error. Each file is written to a
/// temporary sibling and renamed into place.
pub fn convergence_plot(study: &Study, svg: &Path, png: &Path) -> Result<(), ReportError> {
    register_font()?;
    let figure = Figure::of(study).ok_or_else(|| ReportError::Plot {
        path: svg.to_path_buf(),
        message: format!(
            "study '{}' has no positive, finite error norm to plot",
            study.name
        ),
    })?;

    write_figure(&figure, svg, png)
}

/// Whether [`convergence_plot`] has anything to draw for `study`: at least
/// one error norm with a positive, finite value at a positive, finite h.
pub(super) fn plottable(study: &Study) -> bool {
    Figure::of(study).is_some()
}

/// Registers [`FONT`] with plotters, once per process.
pub(super) fn register_font() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let registered = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if registered {
        Ok(())
    } else {
        Err(ReportError::Font {
            path: FONT_FILE.into(),
        })
    }
}

impl super::Drawable for Figure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw_chart(root).map_err(|e| e.to_string())
    }
}

/// One norm's data points and, when its order was fitted, the reference line.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
    reference: Option<(String, Vec<(f64, f64)>)>,
}

/// Everything drawn, computed once and drawn on both backends.
struct Figure {
    title: String,
    y_desc: String,
    x_range: Range<f64>,
    y_range: Range<f64>,
    series: Vec<Series>,
}

impl Figure {
    /// The figure of `study`, or `None` if no error norm has a plottable point.
    fn of(study: &Study) -> Option<Figure> {
        let norms: BTreeSet<&str> = study
            .levels
            .iter()
            .flat_map(|level| level.errors.keys().map(String::as_str))
            .collect();
        let mut series = Vec::new();
        let mut units = Vec::new();
        for norm in norms {
            let mut points: Vec<(f64, f64)> = study
                .levels
                .iter()
                .filter_map(|level| Some((level.h, *level.errors.get(norm)?)))
                .filter(|&(h, error)| positive(h) && positive(error))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let Some(&(h_fine, e_fine)) = points.first() else {
                continue;
            };
            let fit = study.orders.iter().find(|fit| fit.norm == norm);
            units.push((norm, fit.map(|fit| fit.unit.as_str())));
            let label = match fit {
                Some(fit) => format!(
                    "{norm}: observed {:.2} (expected {})",
                    fit.least_squares, fit.expected
                ),
                None => norm.to_string(),
            };
            let reference = fit.filter(|fit| fit.expected.is_finite()).map(|fit| {
                let h_coarse = points.last().map_or(h_fine, |p| p.0);
                let e_coarse = e_fine * (h_coarse / h_fine).powf(fit.expected);
                (
                    format!("{norm} reference: slope {}", fit.expected),
                    vec![(h_fine, e_fine), (h_coarse, e_coarse)],
                )
            });
            series.push(Series {
                label,
                points,
                reference,
            });
        }
        let all = || {
            series.iter().flat_map(|s| {
                s.points
                    .iter()
                    .chain(s.reference.iter().flat_map(|r| r.1.iter()))
                    .copied()
                    .filter(|&(h, e)| positive(h) && positive(e))
            })
        };
        let x_range = padded(all().map(|p| p.0), 1.25)?;
        let y_range = padded(all().map(|p| p.1), 2.0)?;
        let entries = series.len() + series.iter().filter(|s| s.reference.is_some()).count();
        let y_range = with_legend_room(y_range, entries);
        // With mixed units each legend entry carries its own, and the axis
        // title stays short enough to fit.
        let distinct: BTreeSet<Option<&str>> = units.iter().map(|u| u.1).collect();
        if distinct.len() > 1 {
            for (s, (_, unit)) in series.iter_mut().zip(&units) {
                if let Some(unit) = unit
                    && let Some((norm, rest)) = s.label.split_once(':')
                {
                    s.label = format!("{norm} [{unit}]:{rest}");
                }
            }
        }
        Some(Figure {
            title: format!("Convergence: {}", study.name),
            y_desc: y_desc(&units),
            x_range,
            y_range,
            series,
        })
    }

    /// Draws axes, series, reference lines and legend on `root`.
    fn draw_chart<DB>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FAMILY, 24))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                self.x_range.clone().log_scale(),
                self.y_range.clone().log_scale(),
            )?;
        log_log_mesh(&mut chart, "h [m]", &self.y_desc)?;
        for (series, &colour) in self.series.iter().zip(PALETTE.iter().cycle()) {
            let line = colour.stroke_width(2);
            chart
                .draw_series(LineSeries::new(series.points.iter().copied(), line).point_size(4))?
                .label(&series.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], line));
            if let Some((label, points)) = &series.reference {
                let dashed = darker(colour).stroke_width(2);
                chart
                    .draw_series(DashedLineSeries::new(points.iter().copied(), 6, 4, dashed))?
                    .label(label)
                    .legend(move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, dashed)
                    });
            }
        }
        legend(&mut chart)
    }
}

/// The axes of a log-log figure: described, labelled at mantissas 1, 2
/// and 5 (`tick_label`), without minor grid lines.
pub(super) fn log_log_mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|&x| tick_label(x))
        .y_label_formatter(&|&y| tick_label(y))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .light_line_style(TRANSPARENT)
        .draw()
}

/// The legend every figure of the report draws: upper left, on a
/// translucent white box with a black border.
pub(super) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .draw()
}

/// y-axis title: `error norm [m]` when every norm shares a unit, otherwise
/// `error (units in the legend)`, each legend entry naming its own.
fn y_desc(units: &[(&str, Option<&str>)]) -> String {
    let distinct: BTreeSet<Option<&str>> = units.iter().map(|u| u.1).collect();
    match (distinct.len(), distinct.first()) {
        (1, Some(Some(unit))) => format!("error norm [{unit}]"),
        _ => "error (units in the legend)".into(),
    }
}

/// Range spanning `values`, widened by `factor` on each side (a log axis
/// needs a non-empty range even for a single point), its lower end moved
/// down to a power of ten: plotters labels a log axis from the first power
/// of ten inside the range, so without it a study spanning less than a
/// decade would get one tick label or none.
fn padded(values: impl Iterator<Item = f64>, factor: f64) -> Option<Range<f64>> {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    (lo <= hi).then(|| decade_below(lo / factor)..hi * factor)
}

/// Raises the top of a log axis so the legend, drawn in the upper left,
/// sits above the data: with the legend taking a fraction f of the plot's
/// height, k = f·S/(1 − f) more decades over a span of S decades leave the
/// top f of the axis empty.
fn with_legend_room(range: Range<f64>, entries: usize) -> Range<f64> {
    const ENTRY_PX: f64 = 20.0;
    const PLOT_PX: f64 = 470.0;
    let f = ((entries as f64 * ENTRY_PX + 24.0) / PLOT_PX).min(0.6);
    let span = (range.end / range.start).log10();
    range.start..range.end * 10f64.powf(f * span / (1.0 - f))
}

/// The power of ten at or just below `x`, nudged down by 1e-9 so rounding
/// in plotters' tick placement cannot skip it.
fn decade_below(x: f64) -> f64 {
    10f64.powf(decade(x)) * (1.0 - 1e-9)
}

/// floor(log10 x), tolerant of `x` a rounding error below a power of ten.
fn decade(x: f64) -> f64 {
    (x.log10() + 1e-9).floor()
}

/// Tick label of a log axis: `2e-2` at mantissas 1, 2 and 5, empty at the
/// other ticks, which would crowd each other near the top of a decade.
pub(super) fn tick_label(x: f64) -> String {
    let mantissa = x / 10f64.powf(decade(x));
    let nearest = mantissa.round();
    if (mantissa - nearest).abs() < 1e-6 && [1.0, 2.0, 5.0, 10.0].contains(&nearest) {
        format!("{x:.0e}")
    } else {
        String::new()
    }
}

/// `colour` at half brightness, for a reference line drawn over its series.
fn darker(colour: RGBColor) -> RGBColor {
    RGBColor(colour.0 / 2, colour.1 / 2, colour.2 / 2)
}
