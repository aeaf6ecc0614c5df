//! `report.md`: the whole report as Markdown, for reading offline in any
//! viewer, pasting into a credibility dossier, or diffing across runs. It
//! carries the same tables as `index.html` and links the PNG figures.

use super::credibility::{comparisons_markdown, credibility_markdown};
use super::html::sig;
use super::{ReportError, figure_plan, write_atomic};
use crate::results::{RunResults, Status, Verdict};
use std::path::Path;

/// `text` safe inside a Markdown table cell: pipes escaped, line breaks
/// folded.
pub(super) fn md(text: &str) -> String {
    text.replace('|', "\\|").replace(['\n', '\r'], " ")
}

fn status(s: Status) -> &'static str {
    match s {
        Status::Passed => "passed",
        Status::Failed => "FAILED",
        Status::Errored => "ERRORED",
    }
}

/// Writes `dir/report.md` for `run`.
pub fn write_markdown(run: &RunResults, dir: &Path) -> Result<(), ReportError> {
    let mut out = String::new();
    let count = |s| run.cases.iter().filter(|c| c.status == s).count();
    out.push_str(&format!(
        "# TAVI verification & validation report\n\n{} · started {} (UTC) · tier {} · schema version {}\n\n{} cases: {} passed, {} failed, {} errored.\n\n",
        run.tool,
        run.started,
        run.tier,
        run.schema_version,
        run.cases.len(),
        count(Status::Passed),
        count(Status::Failed),
        count(Status::Errored)
    ));
    out.push_str("| case | status | quantities passed | wall time [s] |\n|---|---|---|---|\n");
    for c in &run.cases {
        let passed = c
            .quantities
            .iter()
            .filter(|q| q.verdict == Verdict::Pass)
            .count();
        out.push_str(&format!(
            "| {} | {} | {passed} / {} | {} |\n",
            md(&c.name),
            status(c.status),
            c.quantities.len(),
            sig(c.wall_time_s, 3)
        ));
    }
    for (case, figures) in run.cases.iter().zip(figure_plan(run)) {
        out.push_str(&format!(
            "\n## {} — {}\n\n{}\n",
            md(&case.name),
            status(case.status),
            case.description
        ));
        if let Some(e) = &case.error {
            out.push_str(&format!("\n```\n{e}\n```\n"));
        }
        if !case.quantities.is_empty() {
            out.push_str("\n| quantity | value | unit | reference | kind | tolerance | verdict | why |\n|---|---|---|---|---|---|---|---|\n");
            for q in &case.quantities {
                out.push_str(&format!(
                    "| {} | {} | {} | {} | {} | ± ({} + {}·\\|ref\\|) | {} | {} |\n",
                    md(&q.name),
                    sig(q.value, 6),
                    md(&q.unit),
                    sig(q.reference.value, 6),
                    md(&q.reference.kind),
                    sig(q.tolerance.abs, 3),
                    sig(q.tolerance.rel, 3),
                    if q.known_failure.is_some() {
                        if q.verdict == Verdict::Fail {
                            "fail (known)"
                        } else {
                            "PASS, failure expected"
                        }
                    } else if q.verdict == Verdict::Pass {
                        "pass"
                    } else {
                        "FAIL"
                    },
                    md(&q.why)
                ));
            }
        }
        for (study, figure) in case.studies.iter().zip(&figures) {
            out.push_str(&format!(
                "\n**Study {}**\n\n| level | h [m] | dofs |",
                md(&study.name)
            ));
            let norms: Vec<&String> = study
                .levels
                .first()
                .map(|l| l.errors.keys().collect())
                .unwrap_or_default();
            for n in &norms {
                out.push_str(&format!(" {n} |"));
            }
            out.push_str(" total [s] |\n|---|---|---|");
            out.push_str(&"---|".repeat(norms.len() + 1));
            out.push('\n');
            for l in &study.levels {
                out.push_str(&format!(
                    "| {} | {} | {} |",
                    md(&l.label),
                    sig(l.h, 4),
                    l.dofs
                ));
                for n in &norms {
                    out.push_str(&format!(
                        " {} |",
                        l.errors.get(*n).map_or("—".into(), |e| sig(*e, 4))
                    ));
                }
                out.push_str(&format!(" {} |\n", sig(l.effort.total_s, 3)));
            }
            if !study.orders.is_empty() {
                out.push_str(
                    "\n| norm | expected order | least squares | pairwise |\n|---|---|---|---|\n",
                );
                for o in &study.orders {
                    let pairs: Vec<String> = o.pairwise.iter().map(|p| format!("{p:.3}")).collect();
                    out.push_str(&format!(
                        "| {} | {} | {:.3} | {} |\n",
                        md(&o.norm),
                        o.expected,
                        o.least_squares,
                        pairs.join(", ")
                    ));
                }
            }
            for g in &study.gci {
                out.push_str(&format!(
                    "\nGCI of {} (Celik et al. 2008): φ = {}, {}, {} (finest first), p = {:.3}, φ_ext = {}{}, GCI21 = {} %, GCI32 = {} %, {}.\n",
                    g.quantity,
                    sig(g.phi[0], 8),
                    sig(g.phi[1], 8),
                    sig(g.phi[2], 8),
                    g.p,
                    sig(g.phi_ext, 8),
                    g.exact.map_or(String::new(), |e| format!(" (exact {})", sig(e, 8))),
                    sig(100.0 * g.gci21, 3),
                    sig(100.0 * g.gci32, 3),
                    g.convergence
                ));
            }
            if let Some(stem) = figure {
                out.push_str(&format!(
                    "\n![convergence of {}](figures/{stem}.png)\n",
                    md(&study.name)
                ));
            }
        }
        if !case.comparisons.is_empty() {
            comparisons_markdown(&mut out, &case.name, &case.comparisons);
        }
        for curve in &case.plots {
            out.push_str(&format!(
                "\n![{}](figures/{}.png)\n",
                md(&curve.title),
                super::curve_plot::curve_stem(&case.name, curve)
            ));
        }
        // Pictures a case drew itself (domains, geometry) are shown too.
        for picture in case.artifacts.iter().filter(|a| a.kind == "png") {
            out.push_str(&format!(
                "\n![{}]({})\n",
                md(&picture.description),
                picture.path
            ));
        }
        if let Some(a) = &case.external {
            super::external::agreement_markdown(&mut out, a);
        }
        if let Some(b) = &case.bench {
            super::bench::bench_markdown(&mut out, &case.name, b);
        }
        if let Some(w) = super::work_precision::WorkPrecision::of(case) {
            super::work_precision::markdown(&mut out, &case.name, &w);
        }
    }
    credibility_markdown(&mut out, &run.credibility);
    write_atomic(&dir.join("report.md"), out.as_bytes())
}
