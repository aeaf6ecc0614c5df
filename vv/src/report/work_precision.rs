//! Work and precision: each code's error against the solve time of its
//! whole run, level by level, as in the precision–work diagrams of
//! ODE-solver comparisons (Hairer, Nørsett & Wanner, Solving Ordinary
//! Differential Equations I), for a case whose study holds both codes'
//! errors (keyed [`OURS`] and by the other code's name) and whose bench
//! timed both codes on the same levels in one run.
//!
//! A run's solve time is the bench's median solve time scaled from the
//! bench's steps to the run's (both codes take the case's time step, so
//! the run's steps are the same for both), or the bench's solve itself
//! for a case solved once. The bench's throughput compares the codes on
//! equal work; this compares them at equal accuracy: for each of the other
//! code's levels, the cheapest of our levels whose error is no larger, and
//! the ratio of the two times. A coarser run of ours than any we made
//! might still reach that error, so the ratio is a lower bound.

use super::bench::{bounds, code_series};
use super::html::{esc, sig};
use super::plot::{FAMILY, PALETTE, legend, log_log_mesh, register_font};
use super::{ReportError, file_safe, write_figure};
use crate::results::{CaseResult, OURS};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One code's run of a level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Run {
    /// Solve time of the whole run [s].
    pub solve_s: f64,
    /// The study's error.
    pub error: f64,
}

/// One level as both codes ran it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Point {
    pub label: String,
    pub ours: Run,
    pub theirs: Run,
}

/// A case's levels, both codes timed and judged: the other code's name,
/// the study's name and the levels, coarsest first.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct WorkPrecision {
    pub code: String,
    pub study: String,
    pub points: Vec<Point>,
}

impl WorkPrecision {
    /// The levels of `case`'s first study with both codes' errors that its
    /// bench timed, with the steps a time-stepping run took; none without
    /// a bench, such a study, or two such levels.
    pub fn of(case: &CaseResult) -> Option<Self> {
        let bench = case.bench.as_ref()?;
        let code = &bench.code;
        let study = case.studies.iter().find(|s| {
            !s.levels.is_empty()
                && s.levels
                    .iter()
                    .all(|l| l.errors.contains_key(OURS) && l.errors.contains_key(code))
        })?;
        let points: Vec<Point> = study
            .levels
            .iter()
            .filter_map(|l| {
                let timed = bench.levels.iter().find(|b| b.label == l.label)?;
                let scale = match timed.steps {
                    Some(steps) => l.effort.iterations? as f64 / steps as f64,
                    None => 1.0,
                };
                Some(Point {
                    label: l.label.clone(),
                    ours: Run {
                        solve_s: scale * timed.ours.solve_s,
                        error: l.errors[OURS],
                    },
                    theirs: Run {
                        solve_s: scale * timed.theirs.solve_s,
                        error: l.errors[code],
                    },
                })
            })
            .collect();
        (points.len() >= 2).then(|| WorkPrecision {
            code: code.clone(),
            study: study.name.clone(),
            points,
        })
    }

    /// For each of the other code's levels, the cheapest of ours whose
    /// error is no larger than its, if any.
    pub fn equal_accuracy(&self) -> Vec<(&Point, Option<&Point>)> {
        self.points
            .iter()
            .map(|theirs| {
                let ours = self
                    .points
                    .iter()
                    .filter(|o| o.ours.error <= theirs.theirs.error)
                    .min_by(|a, b| a.ours.solve_s.total_cmp(&b.ours.solve_s));
                (theirs, ours)
            })
            .collect()
    }

    /// One line: at the other code's error on its finest level, how much
    /// less time ours took at least.
    fn headline(&self) -> String {
        let rows = self.equal_accuracy();
        let (theirs, ours) = rows.last().expect("two levels or more");
        let at = format!(
            "{}'s error on its finest level ({} on {})",
            self.code,
            sig(theirs.theirs.error, 3),
            theirs.label
        );
        match ours {
            Some(o) => format!(
                "At {at}, vv's level {} (error {}) took {} s of solve against {}'s {} s: {}× less time for an error no larger, a lower bound (a coarser run of vv might still reach that error).",
                o.label,
                sig(o.ours.error, 3),
                sig(o.ours.solve_s, 3),
                self.code,
                sig(theirs.theirs.solve_s, 3),
                sig(theirs.theirs.solve_s / o.ours.solve_s, 3)
            ),
            None => format!("None of vv's levels reached {at}."),
        }
    }

    fn intro(&self) -> String {
        format!(
            "The errors of the study '{}' against each code's solve time for the whole run (the bench's median solve above, scaled from its steps to the run's). {}",
            self.study,
            self.headline()
        )
    }

    fn header(&self) -> Vec<String> {
        let c = &self.code;
        vec![
            format!("{c} level"),
            format!("{c} error"),
            format!("{c} solve [s]"),
            "cheapest vv level as accurate".into(),
            "vv error".into(),
            "vv solve [s]".into(),
            format!("{c}/vv, at least"),
        ]
    }

    fn rows(&self) -> Vec<Vec<String>> {
        self.equal_accuracy()
            .into_iter()
            .map(|(theirs, ours)| {
                let mut cells = vec![
                    theirs.label.clone(),
                    sig(theirs.theirs.error, 4),
                    sig(theirs.theirs.solve_s, 3),
                ];
                match ours {
                    Some(o) => cells.extend([
                        o.label.clone(),
                        sig(o.ours.error, 4),
                        sig(o.ours.solve_s, 3),
                        format!("{}×", sig(theirs.theirs.solve_s / o.ours.solve_s, 3)),
                    ]),
                    None => cells.extend(["none".into(), "—".into(), "—".into(), "—".into()]),
                }
                cells
            })
            .collect()
    }
}

/// File stem of a case's work–precision figure under `figures/`.
pub(super) fn stem(case: &str) -> String {
    format!("{}-work-precision", file_safe(case))
}

pub(super) fn markdown(out: &mut String, case: &str, w: &WorkPrecision) {
    out.push_str(&format!(
        "\n**Work and precision against {}** — {}\n",
        w.code,
        w.intro()
    ));
    let header = w.header();
    out.push_str(&format!("\n| {} |\n", header.join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
    for row in w.rows() {
        out.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    out.push_str(&format!(
        "\n![error against solve time, vv and {}](figures/{}.png)\n",
        w.code,
        stem(case)
    ));
}

pub(super) fn html(page: &mut String, w: &WorkPrecision) {
    page.push_str(&format!(
        "<h3>Work and precision against {}</h3>\n<p>{}</p>\n<table>\n<tr>",
        esc(&w.code),
        esc(&w.intro())
    ));
    for h in w.header() {
        page.push_str(&format!("<th>{}</th>", esc(&h)));
    }
    page.push_str("</tr>\n");
    for row in w.rows() {
        page.push_str("<tr>");
        for (i, c) in row.iter().enumerate() {
            let class = if i == 0 { "" } else { " class=\"num\"" };
            page.push_str(&format!("<td{class}>{}</td>", esc(c)));
        }
        page.push_str("</tr>\n");
    }
    page.push_str("</table>\n");
}

/// The work–precision figure of `w` as SVG and PNG.
pub(super) fn plot(w: &WorkPrecision, svg: &Path, png: &Path) -> Result<(), ReportError> {
    register_font()?;
    write_figure(&Diagram(w), svg, png)
}

struct Diagram<'a>(&'a WorkPrecision);

impl super::Drawable for Diagram<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw_chart(root).map_err(|e| e.to_string())
    }
}

impl Diagram<'_> {
    fn draw_chart<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let w = self.0;
        let side = |ours: bool| -> Vec<(f64, f64, &str)> {
            w.points
                .iter()
                .map(|p| {
                    let run = if ours { p.ours } else { p.theirs };
                    (run.solve_s, run.error, p.label.as_str())
                })
                .filter(|&(t, e, _)| t > 0.0 && e > 0.0 && t.is_finite() && e.is_finite())
                .collect()
        };
        let (ours, theirs) = (side(true), side(false));
        let all = || ours.iter().chain(&theirs);
        let ((x0, x1), (y0, y1)) = (bounds(all().map(|p| p.0)), bounds(all().map(|p| p.1)));
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Error against solve time: vv and {}", w.code),
                (FAMILY, 24),
            )
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (x0 / 2.0..x1 * 2.0).log_scale(),
                (y0 / 2.0..y1 * 20.0).log_scale(),
            )?;
        log_log_mesh(
            &mut chart,
            "solve time of the whole run [s]",
            &format!("error ({})", w.study),
        )?;
        for (points, is_ours) in [(&ours, true), (&theirs, false)] {
            let colour = PALETTE[if is_ours { 0 } else { 1 }];
            let line: Vec<(f64, f64)> = points.iter().map(|p| (p.0, p.1)).collect();
            let label = if is_ours { "vv".into() } else { w.code.clone() };
            code_series(&mut chart, line, label, colour, is_ours)?;
            // Each point named by its level.
            chart.draw_series(points.iter().map(|&(t, e, label)| {
                EmptyElement::at((t, e))
                    + Text::new(
                        label.to_string(),
                        (6, 4),
                        (FAMILY, 13).into_font().color(&colour),
                    )
            }))?;
        }
        legend(&mut chart)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{Bench, BenchLevel, Timing};
    use crate::results::{Effort, Level, Status, Study};
    use std::collections::BTreeMap;

    fn timing(solve_s: f64) -> Timing {
        Timing {
            setup_s: 0.0,
            assembly_s: 0.0,
            solve_s,
            total_s: solve_s,
            wall_s: solve_s,
            peak_rss_mib: 1.0,
        }
    }

    /// A case of three levels: the errors of both codes, the run's steps
    /// per level, and the bench's solve times for 200 steps, ours then
    /// theirs.
    fn case(errors: [(f64, f64); 3], steps: [usize; 3], solve: [(f64, f64); 3]) -> CaseResult {
        let labels = ["8", "16", "32"];
        let levels = (0..3)
            .map(|k| Level {
                label: labels[k].into(),
                h: 1.0 / (k + 1) as f64,
                nodes: 10,
                elements: 0,
                dofs: 10,
                errors: BTreeMap::from([
                    (OURS.to_string(), errors[k].0),
                    ("LAMMPS".to_string(), errors[k].1),
                ]),
                scalars: BTreeMap::new(),
                effort: Effort {
                    iterations: Some(steps[k]),
                    ..Effort::default()
                },
            })
            .collect();
        let bench = Bench {
            code: "LAMMPS".into(),
            repetitions: 1,
            machine: "test".into(),
            date: "today".into(),
            levels: (0..3)
                .map(|k| BenchLevel {
                    label: labels[k].into(),
                    dofs: 10,
                    external_dofs: 10,
                    steps: Some(200),
                    ours: timing(solve[k].0),
                    theirs: timing(solve[k].1),
                    solve_ratios: vec![],
                    one_core: None,
                })
                .collect(),
            unavailable: None,
        };
        CaseResult {
            name: "channel".into(),
            file: "channel.toml".into(),
            description: String::new(),
            status: Status::Passed,
            error: None,
            wall_time_s: 0.0,
            quantities: vec![],
            studies: vec![Study {
                name: "ours and LAMMPS against the series".into(),
                levels,
                orders: vec![],
                gci: vec![],
            }],
            artifacts: vec![],
            comparisons: vec![],
            external: None,
            bench: Some(bench),
            plots: vec![],
        }
    }

    /// The run's times are the bench's scaled by steps (400 of 200: twice
    /// 0.01 s), and each of LAMMPS's levels meets the cheapest of ours at
    /// least as accurate: not our coarsest where its error is larger, and
    /// none where no level of ours is as accurate.
    #[test]
    fn each_level_of_theirs_meets_the_cheapest_of_ours_as_accurate() {
        let c = case(
            [(0.2, 0.3), (0.05, 0.1), (0.01, 0.004)],
            [400, 800, 1600],
            [(0.01, 0.02), (0.03, 0.05), (0.1, 0.2)],
        );
        let w = WorkPrecision::of(&c).expect("both codes timed and judged");
        let run = |solve_s, error| Run { solve_s, error };
        assert_eq!(w.points[0].ours, run(0.02, 0.2));
        assert_eq!(w.points[2].theirs, run(1.6, 0.004));
        let met: Vec<Option<&str>> = w
            .equal_accuracy()
            .iter()
            .map(|(_, ours)| ours.map(|o| o.label.as_str()))
            .collect();
        assert_eq!(met, [Some("8"), Some("16"), None]);
        let mut md = String::new();
        markdown(&mut md, "channel", &w);
        // LAMMPS's 16: 0.05 × 800/200 = 0.2 s against our 16's 0.12 s.
        assert!(
            md.contains("| 16 | 0.1000 | 0.200 | 16 | 0.05000 | 0.120 | 1.67× |"),
            "{md}"
        );
        assert!(
            md.contains("| 32 | 0.004000 | 1.60 | none | — | — | — |"),
            "{md}"
        );
        assert!(md.contains("None of vv's levels reached"), "{md}");
    }

    /// Where our coarsest level beats their finest, the headline gives
    /// the ratio of those two runs' times.
    #[test]
    fn the_headline_compares_their_finest_with_our_cheapest_as_accurate() {
        let c = case(
            [(0.03, 0.3), (0.008, 0.15), (0.003, 0.07)],
            [500, 1000, 2000],
            [(0.005, 0.004), (0.01, 0.009), (0.035, 0.025)],
        );
        let w = WorkPrecision::of(&c).expect("both codes timed and judged");
        // Theirs at 32: 0.025 × 10 = 0.25 s; ours at 8: 0.005 × 2.5.
        assert!(
            w.intro()
                .contains("0.0125 s of solve against LAMMPS's 0.250 s: 20.0× less time"),
            "{}",
            w.intro()
        );
    }

    /// No bench, or no study with both codes' errors: nothing to show.
    #[test]
    fn it_needs_a_bench_and_both_codes_errors() {
        let timed = [(0.01, 0.02), (0.03, 0.05), (0.1, 0.2)];
        let mut c = case([(0.2, 0.3), (0.05, 0.1), (0.01, 0.04)], [1, 2, 3], timed);
        c.bench = None;
        assert!(WorkPrecision::of(&c).is_none());
        let mut c = case([(0.2, 0.3), (0.05, 0.1), (0.01, 0.04)], [1, 2, 3], timed);
        c.studies[0].levels[1].errors.remove("LAMMPS");
        assert!(WorkPrecision::of(&c).is_none());
    }
}
