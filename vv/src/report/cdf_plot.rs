//! CDF plots of a validation comparison: the simulated and the comparator
//! cumulative distributions, the area between them shaded (that area is the
//! area metric), and the metric and its sampling noise floor in the caption,
//! so a reader sees both how far apart the curves are and how far apart
//! two samples of the same size would be by chance.

use super::plot::{FAMILY, PALETTE, SIZE, legend, register_font};
use super::{ReportError, write_figure};
use crate::results::{Comparison, Curve};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Writes the CDF plot of `comparison` as SVG and PNG (800 × 600).
pub fn cdf_plot(comparison: &Comparison, svg: &Path, png: &Path) -> Result<(), ReportError> {
    register_font()?;
    let error = |path: &Path, message: String| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    };
    if comparison.simulated.points.is_empty() || comparison.comparator.points.is_empty() {
        return Err(error(
            svg,
            format!("comparison '{}' has an empty curve", comparison.quantity),
        ));
    }
    write_figure(&Cdf(comparison), svg, png)
}

struct Cdf<'a>(&'a Comparison);

impl super::Drawable for Cdf<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw(self.0, root)
    }
}

/// Value of a piecewise-linear curve at `x` (flat outside its range), for
/// building the shaded band on a common abscissa.
fn value_at(curve: &Curve, x: f64) -> f64 {
    let p = &curve.points;
    match p.iter().position(|q| q[0] >= x) {
        None => p.last().map_or(0.0, |q| q[1]),
        Some(0) => {
            if p[0][0] > x {
                0.0
            } else {
                p[0][1]
            }
        }
        Some(i) => {
            let (a, b) = (p[i - 1], p[i]);
            if b[0] == a[0] {
                b[1]
            } else {
                a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
            }
        }
    }
}

fn caption(c: &Comparison) -> String {
    let mut line = format!("area metric {:.3} {}", c.area_metric, c.unit);
    if let Some(floor) = &c.noise_floor {
        line.push_str(&format!(
            "; noise floor at n = {}, m = {}: median {:.3}, 95% {:.3} {}",
            floor.n, floor.m, floor.median, floor.p95, c.unit
        ));
    }
    line
}

fn draw<DB: DrawingBackend>(c: &Comparison, root: &DrawingArea<DB, Shift>) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let all = c.simulated.points.iter().chain(&c.comparator.points);
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p[0]), hi.max(p[0]))
    });
    let pad = 0.03 * (hi - lo).max(f64::MIN_POSITIVE);
    let (lo, hi) = (lo - pad, hi + pad);
    let inner = || -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(SIZE.1 - 40);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                format!("{}: simulated against comparator", c.quantity),
                (FAMILY, 22),
            )
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc(format!("{} [{}]", c.quantity, c.unit))
            .y_desc("cumulative probability")
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .light_line_style(TRANSPARENT)
            .draw()?;
        // The band between the curves on a fine common abscissa: its area
        // is the area metric.
        const SAMPLES: usize = 400;
        let xs: Vec<f64> = (0..=SAMPLES)
            .map(|i| lo + (hi - lo) * i as f64 / SAMPLES as f64)
            .collect();
        let mut band: Vec<(f64, f64)> =
            xs.iter().map(|&x| (x, value_at(&c.simulated, x))).collect();
        band.extend(xs.iter().rev().map(|&x| (x, value_at(&c.comparator, x))));
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                PALETTE[3].mix(0.25).filled(),
            )))?
            .label("area between the CDFs")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 24, y + 5)], PALETTE[3].mix(0.25).filled())
            });
        for (curve, colour) in [(&c.simulated, PALETTE[0]), (&c.comparator, PALETTE[1])] {
            let style = colour.stroke_width(2);
            chart
                .draw_series(LineSeries::new(
                    curve.points.iter().map(|p| (p[0], p[1])),
                    style,
                ))?
                .label(format!("{} ({}, n = {})", curve.label, curve.kind, curve.n))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
        legend(&mut chart)?;
        bottom.draw(&Text::new(caption(c), (70, 5), (FAMILY, 15)))
    };
    inner().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(points: &[[f64; 2]]) -> Curve {
        Curve {
            label: "c".into(),
            kind: "ecdf".into(),
            n: 2,
            points: points.to_vec(),
        }
    }

    #[test]
    fn band_follows_steps_and_flat_tails() {
        let steps = curve(&[[1.0, 0.0], [1.0, 0.5], [2.0, 0.5], [2.0, 1.0]]);
        assert_eq!(value_at(&steps, 0.0), 0.0);
        assert_eq!(value_at(&steps, 1.5), 0.5);
        assert_eq!(value_at(&steps, 3.0), 1.0);
        let ramp = curve(&[[0.0, 0.0], [2.0, 1.0]]);
        assert_eq!(value_at(&ramp, 0.5), 0.25);
    }
}
