//! Side-by-side timings (`crate::bench`) as tables and a scaling plot: time
//! of each phase against the number of unknowns, both codes on log axes,
//! each series labelled with its fitted exponent t ∝ N^k over the finest
//! three levels (k ≈ 1 is linear scaling; a sparse direct solve of a 3-D
//! mesh tends to k ≈ 2).

use super::html::{esc, sig};
use super::plot::{FAMILY, PALETTE, legend, log_log_mesh, register_font};
use super::{ReportError, file_safe, write_atomic, write_figure};
use crate::bench::{Bench, BenchLevel, Timing};
use crate::verification::convergence::least_squares_order;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// File stem of a case's scaling figure under `figures/`.
pub(super) fn bench_stem(case: &str) -> String {
    format!("{}-bench", file_safe(case))
}

/// A phase's name and how to read it from a [`Timing`].
type Phase = (&'static str, fn(&Timing) -> f64);

/// Phases shown.
const PHASES: [Phase; 4] = [
    ("assembly", |t| t.assembly_s),
    ("solve", |t| t.solve_s),
    ("total", |t| t.total_s),
    ("process wall", |t| t.wall_s),
];

/// The exponent k of t ∝ N^k over the finest (up to) three levels.
fn exponent(levels: &[&BenchLevel], time: fn(&Timing) -> f64, ours: bool) -> Option<f64> {
    let tail = &levels[levels.len().saturating_sub(3)..];
    if tail.len() < 2 {
        return None;
    }
    // least_squares_order fits e ∝ h^p; with h = 1/N it fits t ∝ N^p.
    let inv_n: Vec<f64> = tail.iter().map(|l| 1.0 / l.dofs as f64).collect();
    let t: Vec<f64> = tail
        .iter()
        .map(|l| time(if ours { &l.ours } else { &l.theirs }))
        .collect();
    least_squares_order(&inv_n, &t).ok().map(|p| -p)
}

/// One line summarising the end-to-end ratios of a bench.
pub(super) fn headline(bench: &Bench) -> String {
    if let Some(why) = &bench.unavailable {
        return format!("Not measured: {why}");
    }
    let ratios: Vec<f64> = bench
        .levels
        .iter()
        .map(|l| l.theirs.wall_s / l.ours.wall_s)
        .collect();
    let (lo, hi) = bounds(ratios.iter().copied());
    let faster = ratios.iter().filter(|&&r| r > 1.0).count();
    let throughput = throughput_line(bench);
    format!(
        "{} / vv, end to end (process wall, median of {}): {}× to {}×; vv faster on {} of {} levels.{throughput} Both on {}, {}, on the same mesh files or particles; the agreement says how closely the two solutions match.",
        bench.code,
        bench.repetitions,
        sig(lo, 3),
        sig(hi, 3),
        faster,
        ratios.len(),
        bench.machine,
        bench.date
    )
}

/// Particle-steps per second of the solve, vv's and the other code's.
fn throughput(l: &BenchLevel) -> Option<(f64, f64)> {
    let steps = l.steps? as f64;
    Some((
        l.dofs as f64 * steps / l.ours.solve_s,
        l.external_dofs as f64 * steps / l.theirs.solve_s,
    ))
}

/// For time-stepping benches: the throughput ratio over the levels.
fn throughput_line(bench: &Bench) -> String {
    let ratios: Vec<f64> = bench
        .levels
        .iter()
        .filter_map(throughput)
        .map(|(ours, theirs)| ours / theirs)
        .collect();
    if ratios.is_empty() {
        return String::new();
    }
    let (lo, hi) = bounds(ratios.iter().copied());
    format!(
        " Throughput of the time steps alone (particle-steps per second of the solve, same particles and steps), vv / {}: {}× to {}×.",
        bench.code,
        sig(lo, 3),
        sig(hi, 3)
    )
}

/// The range of the repetitions' ratios `ratios`, each taken through
/// `f`, as " (lo–hi)"; empty for fewer than two.
fn spread(ratios: &[f64], f: impl Fn(f64) -> f64) -> String {
    if ratios.len() < 2 {
        return String::new();
    }
    let (lo, hi) = bounds(ratios.iter().map(|&r| f(r)));
    format!(" ({}–{})", sig(lo, 3), sig(hi, 3))
}

/// The smallest and the largest of positive `values`.
pub(super) fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn row_cells(l: &BenchLevel) -> Vec<String> {
    let mut cells = vec![l.label.clone(), format!("{} / {}", l.dofs, l.external_dofs)];
    for (phase, time) in PHASES {
        let (a, b) = (time(&l.ours), time(&l.theirs));
        // A Newton solve interleaves assembly and factorisation: neither
        // code times its assembly apart, and there is no ratio to show.
        if a == 0.0 && b == 0.0 {
            cells.extend(["—".into(), "—".into(), "—".into()]);
        } else {
            let range = if phase == "solve" {
                spread(&l.solve_ratios, |r| r)
            } else {
                String::new()
            };
            cells.extend([sig(a, 3), sig(b, 3), format!("{}×{range}", sig(b / a, 3))]);
        }
    }
    cells.extend([sig(l.ours.peak_rss_mib, 4), sig(l.theirs.peak_rss_mib, 4)]);
    if let Some((ours, theirs)) = throughput(l) {
        // Same particles and steps: the throughput ratio of a repetition
        // is its solve ratio.
        let range = spread(&l.solve_ratios, |r| {
            r * l.dofs as f64 / l.external_dofs as f64
        });
        cells.extend([
            l.steps.unwrap_or(0).to_string(),
            sig(ours, 3),
            sig(theirs, 3),
            format!("{}×{range}", sig(ours / theirs, 3)),
        ]);
    }
    cells
}

fn header_cells(code: &str, stepping: bool) -> Vec<String> {
    let size = if stepping { "particles" } else { "unknowns" };
    let mut cells = vec!["level".to_string(), format!("{size} (vv / {code})")];
    for (phase, _) in PHASES {
        let ratio = if phase == "solve" {
            format!("{code}/vv (range over repetitions)")
        } else {
            format!("{code}/vv")
        };
        cells.extend([
            format!("{phase} vv [s]"),
            format!("{phase} {code} [s]"),
            ratio,
        ]);
    }
    cells.extend([
        "peak memory vv [MiB]".into(),
        format!("peak memory {code} [MiB]"),
    ]);
    if stepping {
        cells.extend([
            "steps".into(),
            "vv [particle-steps/s]".into(),
            format!("{code} [particle-steps/s]"),
            format!("vv/{code} (range)"),
        ]);
    }
    cells
}

pub(super) fn bench_markdown(out: &mut String, case: &str, bench: &Bench) {
    out.push_str(&format!(
        "\n**Speed against {}** — {}\n",
        bench.code,
        headline(bench)
    ));
    if bench.levels.is_empty() {
        return;
    }
    let header = header_cells(&bench.code, bench.levels.iter().any(|l| l.steps.is_some()));
    out.push_str(&format!("\n| {} |\n", header.join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
    for l in &bench.levels {
        out.push_str(&format!("| {} |\n", row_cells(l).join(" | ")));
    }
    out.push_str(&format!(
        "\n![time against unknowns, vv and {}](figures/{}.png)\n",
        bench.code,
        bench_stem(case)
    ));
}

pub(super) fn bench_html(page: &mut String, bench: &Bench) {
    page.push_str(&format!(
        "<h3>Speed against {}</h3>\n<p>{}</p>\n",
        esc(&bench.code),
        esc(&headline(bench))
    ));
    if bench.levels.is_empty() {
        return;
    }
    page.push_str("<table>\n<tr>");
    for h in header_cells(&bench.code, bench.levels.iter().any(|l| l.steps.is_some())) {
        page.push_str(&format!("<th>{}</th>", esc(&h)));
    }
    page.push_str("</tr>\n");
    for l in &bench.levels {
        page.push_str("<tr>");
        for (i, c) in row_cells(l).into_iter().enumerate() {
            let class = if i == 0 { "" } else { " class=\"num\"" };
            page.push_str(&format!("<td{class}>{}</td>", esc(&c)));
        }
        page.push_str("</tr>\n");
    }
    page.push_str("</table>\n");
}

/// The scaling plot of `bench` as SVG and PNG; nothing when it has no levels.
pub(super) fn bench_plot(bench: &Bench, svg: &Path, png: &Path) -> Result<bool, ReportError> {
    if bench.levels.is_empty() {
        return Ok(false);
    }
    register_font()?;
    write_figure(&Scaling(bench), svg, png)?;
    Ok(true)
}

struct Scaling<'a>(&'a Bench);

impl super::Drawable for Scaling<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw_chart(root).map_err(|e| e.to_string())
    }
}

impl Scaling<'_> {
    fn draw_chart<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let bench = self.0;
        let levels: Vec<&BenchLevel> = bench.levels.iter().collect();
        let mut series = Vec::new();
        for (k, (phase, time)) in PHASES.iter().enumerate() {
            if *phase == "process wall" {
                continue;
            }
            for ours in [true, false] {
                let code = if ours { "vv" } else { bench.code.as_str() };
                let points: Vec<(f64, f64)> = levels
                    .iter()
                    .map(|l| (l.dofs as f64, time(if ours { &l.ours } else { &l.theirs })))
                    .filter(|p| p.1 > 0.0 && p.1.is_finite())
                    .collect();
                let label = match exponent(&levels, *time, ours) {
                    Some(e) => format!("{code} {phase}: t ∝ N^{e:.2}"),
                    None => format!("{code} {phase}"),
                };
                series.push((label, points, PALETTE[2 * k % PALETTE.len()], ours));
            }
        }
        let xs = series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
        let ys = series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
        let ((x0, x1), (y0, y1)) = (bounds(xs), bounds(ys));
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Time against unknowns: vv and {}", bench.code),
                (FAMILY, 24),
            )
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (x0 / 1.5..x1 * 1.5).log_scale(),
                (y0 / 2.0..y1 * 30.0).log_scale(),
            )?;
        log_log_mesh(&mut chart, "unknowns N", "time [s] (median)")?;
        for (label, points, colour, ours) in series {
            code_series(&mut chart, points, label, colour, ours)?;
        }
        legend(&mut chart)
    }
}

/// One code's series on a log-log chart, as every figure comparing two
/// codes draws it: vv solid with dots, the other code dashed with
/// crosses, each in the legend as `label`.
pub(super) fn code_series<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>,
    points: Vec<(f64, f64)>,
    label: String,
    colour: RGBColor,
    ours: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = colour.stroke_width(2);
    if ours {
        chart
            .draw_series(LineSeries::new(points, style).point_size(4))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    } else {
        chart
            .draw_series(DashedLineSeries::new(points.clone(), 6, 4, style))?
            .label(label)
            .legend(move |(x, y)| {
                plotters::element::DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style)
            });
        chart.draw_series(points.into_iter().map(|p| Cross::new(p, 5, style)))?;
    }
    Ok(())
}

/// `vv bench`'s own output: `bench.json`, `bench.md` and one scaling figure
/// per case under `dir`; returns the Markdown, which the command prints.
pub fn write_bench(measured: &[(String, Bench)], dir: &Path) -> Result<String, ReportError> {
    let mut md = String::from("# Side-by-side speed\n");
    for (case, bench) in measured {
        md.push_str(&format!("\n## {case}\n"));
        bench_markdown(&mut md, case, bench);
        let stem = bench_stem(case);
        bench_plot(
            bench,
            &dir.join(format!("figures/{stem}.svg")),
            &dir.join(format!("figures/{stem}.png")),
        )?;
    }
    let json: Vec<serde_json::Value> = measured
        .iter()
        .map(|(case, b)| serde_json::json!({"case": case, "bench": b}))
        .collect();
    let text = serde_json::to_string_pretty(&json).expect("a bench serialises") + "\n";
    write_atomic(&dir.join("bench.json"), text.as_bytes())?;
    write_atomic(&dir.join("bench.md"), md.as_bytes())?;
    Ok(md)
}
