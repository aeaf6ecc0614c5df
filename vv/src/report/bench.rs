//! Side-by-side timings (`crate::bench`) as tables and a scaling plot: time
//! of each phase against the number of unknowns, both codes on log axes,
//! each series labelled with its fitted exponent t ∝ N^k over the finest
//! three levels (k ≈ 1 is linear scaling; a sparse direct solve of a 3-D
//! mesh tends to k ≈ 2). Where the codes were also timed on one core each,
//! a second table gives that ratio and each code's speed-up from one core
//! to all, and the plot adds both codes' one-core solves.

use super::html::{esc, sig};
use super::plot::{FAMILY, PALETTE, legend, log_log_mesh, register_font};
use super::{ReportError, file_safe, write_atomic, write_figure};
use crate::bench::{Bench, BenchLevel, OneCore, Timing};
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

/// The levels timed on one core each, with their one-core timings.
fn one_core_levels(bench: &Bench) -> impl Iterator<Item = (&BenchLevel, &OneCore)> {
    bench
        .levels
        .iter()
        .filter_map(|l| l.one_core.as_ref().map(|one| (l, one)))
}

/// The throughput ratio, ours over theirs, of a solve time ratio theirs /
/// ours `solve` at level `l`: the two may differ in particle count.
fn throughput_ratio(l: &BenchLevel, solve: f64) -> f64 {
    solve * l.dofs as f64 / l.external_dofs as f64
}

/// The one-core ratios of level `l`: vv / the other code in throughput
/// on one core each, and each code's speed-up from one core to all (vv's,
/// the other's).
fn one_core_ratios(l: &BenchLevel, one: &OneCore) -> [f64; 3] {
    [
        throughput_ratio(l, one.theirs.solve_s / one.ours.solve_s),
        one.ours.solve_s / l.ours.solve_s,
        one.theirs.solve_s / l.theirs.solve_s,
    ]
}

/// The one-core paragraph: the codes' ratio per core and each one's
/// speed-up from one core to all; empty where nothing ran on one core.
fn one_core_line(bench: &Bench) -> String {
    let ratios: Vec<[f64; 3]> = one_core_levels(bench)
        .map(|(l, one)| one_core_ratios(l, one))
        .collect();
    if ratios.is_empty() {
        return String::new();
    }
    let range = |k: usize| {
        let (lo, hi) = bounds(ratios.iter().map(|r| r[k]));
        format!("{}× to {}×", sig(lo, 3), sig(hi, 3))
    };
    let code = &bench.code;
    format!(
        "vv on one thread, {code} on one MPI rank, the same particles and steps: vv / {code} {} in throughput of the solve, the codes' speed per core. From one core to all, vv's solve is {} faster and {code}'s {}: the ratio on all cores above is the one per core times the ratio of these speed-ups.",
        range(0),
        range(1),
        range(2)
    )
}

fn one_core_header(code: &str) -> Vec<String> {
    vec![
        "level".into(),
        format!("particles (vv / {code})"),
        "solve vv, one thread [s]".into(),
        format!("solve {code}, one rank [s]"),
        format!("vv/{code} throughput (range over repetitions)"),
        "vv speed-up on all cores".into(),
        format!("{code} speed-up on all cores"),
    ]
}

fn one_core_cells(l: &BenchLevel, one: &OneCore) -> Vec<String> {
    let [per_core, ours, theirs] = one_core_ratios(l, one);
    let range = spread(&one.solve_ratios, |r| throughput_ratio(l, r));
    vec![
        l.label.clone(),
        format!("{} / {}", l.dofs, l.external_dofs),
        sig(one.ours.solve_s, 3),
        sig(one.theirs.solve_s, 3),
        format!("{}×{range}", sig(per_core, 3)),
        format!("{}×", sig(ours, 3)),
        format!("{}×", sig(theirs, 3)),
    ]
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
        let range = spread(&l.solve_ratios, |r| throughput_ratio(l, r));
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
    markdown_table(out, header, bench.levels.iter().map(row_cells));
    let one_core = one_core_line(bench);
    if !one_core.is_empty() {
        out.push_str(&format!("\n**On one core each** — {one_core}\n"));
        let rows = one_core_levels(bench).map(|(l, one)| one_core_cells(l, one));
        markdown_table(out, one_core_header(&bench.code), rows);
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
    let header = header_cells(&bench.code, bench.levels.iter().any(|l| l.steps.is_some()));
    html_table(page, header, bench.levels.iter().map(row_cells));
    let one_core = one_core_line(bench);
    if !one_core.is_empty() {
        page.push_str(&format!(
            "<p><strong>On one core each</strong> — {}</p>\n",
            esc(&one_core)
        ));
        let rows = one_core_levels(bench).map(|(l, one)| one_core_cells(l, one));
        html_table(page, one_core_header(&bench.code), rows);
    }
}

/// A Markdown table of `header` and `rows`, after a blank line.
fn markdown_table(out: &mut String, header: Vec<String>, rows: impl Iterator<Item = Vec<String>>) {
    out.push_str(&format!("\n| {} |\n", header.join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
    for row in rows {
        out.push_str(&format!("| {} |\n", row.join(" | ")));
    }
}

/// An HTML table of `header` and `rows`, the first column a label, the
/// others numbers.
fn html_table(page: &mut String, header: Vec<String>, rows: impl Iterator<Item = Vec<String>>) {
    page.push_str("<table>\n<tr>");
    for h in header {
        page.push_str(&format!("<th>{}</th>", esc(&h)));
    }
    page.push_str("</tr>\n");
    for row in rows {
        page.push_str("<tr>");
        for (i, c) in row.into_iter().enumerate() {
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
        for ours in [true, false] {
            let code = if ours { "vv" } else { bench.code.as_str() };
            let points: Vec<(f64, f64)> = one_core_levels(bench)
                .map(|(l, one)| {
                    let timing = if ours { &one.ours } else { &one.theirs };
                    (l.dofs as f64, timing.solve_s)
                })
                .collect();
            if !points.is_empty() {
                series.push((format!("{code} solve, one core"), points, PALETTE[1], ours));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(solve_s: f64) -> Timing {
        Timing {
            setup_s: 0.1,
            assembly_s: 0.0,
            solve_s,
            total_s: solve_s + 0.1,
            wall_s: solve_s + 0.2,
            peak_rss_mib: 10.0,
        }
    }

    /// One level: vv 0.5 s on all cores and 1 s on one (a speed-up of 2),
    /// LAMMPS 1 s and 1.5 s (1.5); per core LAMMPS / vv is 1.5, on all
    /// cores 2 = 1.5 × 2 / 1.5.
    fn bench(one_core: Option<OneCore>) -> Bench {
        Bench {
            code: "LAMMPS".into(),
            repetitions: 2,
            machine: "2 cores, test".into(),
            date: "today".into(),
            levels: vec![BenchLevel {
                label: "16".into(),
                dofs: 352,
                external_dofs: 352,
                steps: Some(200),
                ours: timing(0.5),
                theirs: timing(1.0),
                solve_ratios: vec![1.9, 2.1],
                one_core,
            }],
            unavailable: None,
        }
    }

    fn one_core() -> OneCore {
        OneCore {
            ours: timing(1.0),
            theirs: timing(1.5),
            solve_ratios: vec![1.4, 1.6],
        }
    }

    #[test]
    fn the_one_core_table_gives_the_ratio_per_core_and_each_speed_up() {
        let mut md = String::new();
        bench_markdown(&mut md, "channel", &bench(Some(one_core())));
        assert!(
            md.contains("vv / LAMMPS 1.50× to 1.50× in throughput"),
            "{md}"
        );
        assert!(md.contains("vv's solve is 2.00× to 2.00× faster and LAMMPS's 1.50× to 1.50×"));
        assert!(
            md.contains("| 16 | 352 / 352 | 1.00 | 1.50 | 1.50× (1.40–1.60) | 2.00× | 1.50× |"),
            "{md}"
        );
        // The all-core ratio above is the per-core one times the ratio of
        // the speed-ups.
        assert!(
            md.contains("| 200 | 1.41e5 | 70400 | 2.00× (1.90–2.10) |"),
            "{md}"
        );
        let mut page = String::new();
        bench_html(&mut page, &bench(Some(one_core())));
        assert!(page.contains("<strong>On one core each</strong>"), "{page}");
        assert!(
            page.contains("<td class=\"num\">1.50× (1.40–1.60)</td>"),
            "{page}"
        );
    }

    /// A bench without one-core runs (FEniCSx's, or one on a single core)
    /// shows no such table.
    #[test]
    fn without_one_core_runs_there_is_no_one_core_table() {
        let mut md = String::new();
        bench_markdown(&mut md, "channel", &bench(None));
        assert!(!md.contains("one core"), "{md}");
        let mut page = String::new();
        bench_html(&mut page, &bench(None));
        assert!(!page.contains("one core"), "{page}");
    }
}
