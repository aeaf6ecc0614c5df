//! `index.html`: one self-contained page (inline CSS, inline SVG figures, no
//! scripts, no network) that a reviewer opens from the run folder.
//!
//! Every string from the results (names, descriptions, error messages,
//! sources) is escaped: they come from case files and solver messages.

use super::{ReportError, figure_plan, positive, write_atomic};
use crate::results::{
    CaseResult, Gci, Level, OrderFit, Quantity, RunResults, Status, Study, Verdict,
};
use std::collections::BTreeSet;
use std::fs;
use std::io::ErrorKind;
use std::path::Path;

/// Styles of the page, inlined so the file needs nothing beside it.
const CSS: &str = "
body { font-family: sans-serif; margin: 2em auto; max-width: 1200px; padding: 0 1em; color: #222; }
h1, h2, h3, h4 { font-weight: 600; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .5em 0 1.5em; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.passed, .pass { background: #d9f2d9; color: #125412; font-weight: 600; }
.failed, .fail { background: #f8d7d7; color: #8a1212; font-weight: 600; }
.errored { background: #fde8c8; color: #7a4300; font-weight: 600; }
.description { white-space: pre-line; }
pre.error { background: #fff4f4; border: 1px solid #e0a0a0; padding: .8em; white-space: pre-wrap; }
.figure svg { max-width: 100%; height: auto; border: 1px solid #eee; }
.meta { color: #555; }
";

/// Writes `dir/index.html` for `run`.
///
/// The page has a header (tool, start time, tier, counts of passed, failed
/// and errored cases), a summary table linking to each case, and per case
/// its description, error (if errored), quantities with reference,
/// tolerance, reason and verdict, and per study the convergence table
/// (deal.II style: each error norm followed by its rate), the fitted
/// orders, the GCI table, the convergence figure and links to the case's
/// artifacts and the run's parquet tables.
///
/// Figures are inlined from `dir/figures/<case>-<study>.svg` as written by
/// [`render`](super::render); a figure that is missing is reported on the
/// page rather than failing the report. The output depends only on `run`
/// and those files, so it is reproducible byte for byte.
pub fn write_index(run: &RunResults, dir: &Path) -> Result<(), ReportError> {
    let mut page = String::new();
    page.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    page.push_str(&format!(
        "<title>V&amp;V report: {} ({})</title>\n<style>{CSS}</style>\n</head>\n<body>\n",
        esc(&run.started),
        esc(&run.tier)
    ));
    header(&mut page, run);
    summary(&mut page, run);
    for (index, (case, figures)) in run.cases.iter().zip(figure_plan(run)).enumerate() {
        case_section(&mut page, index, case, &figures, dir)?;
    }
    super::credibility::credibility_html(&mut page, &run.credibility, &run.cases);
    page.push_str("</body>\n</html>\n");
    write_atomic(&dir.join("index.html"), page.as_bytes())
}

/// Title, run metadata and the pass/fail/error counts.
fn header(page: &mut String, run: &RunResults) {
    let count = |status| run.cases.iter().filter(|c| c.status == status).count();
    page.push_str("<h1>TAVI verification &amp; validation report</h1>\n");
    page.push_str(&format!(
        "<p class=\"meta\">Tool: {} · started {} (UTC) · tier <b>{}</b> · schema version {}</p>\n",
        esc(&run.tool),
        esc(&run.started),
        esc(&run.tier),
        run.schema_version
    ));
    page.push_str(&format!(
        "<p><b>{} cases:</b> <span class=\"passed\">{} passed</span> \
         <span class=\"failed\">{} failed</span> <span class=\"errored\">{} errored</span></p>\n",
        run.cases.len(),
        count(Status::Passed),
        count(Status::Failed),
        count(Status::Errored)
    ));
    page.push_str(
        "<p>Tables: <a href=\"levels.parquet\">levels.parquet</a> (one row per level) · \
         <a href=\"quantities.parquet\">quantities.parquet</a> (one row per asserted quantity)</p>\n",
    );
}

/// The table of all cases with status, wall time and a link to each section.
fn summary(page: &mut String, run: &RunResults) {
    page.push_str("<h2>Summary</h2>\n<table>\n<tr><th>Case</th><th>Status</th><th>Quantities passed</th><th>Wall time [s]</th><th>File</th></tr>\n");
    for (index, case) in run.cases.iter().enumerate() {
        let passed = case
            .quantities
            .iter()
            .filter(|q| q.verdict == Verdict::Pass)
            .count();
        page.push_str(&format!(
            "<tr><td><a href=\"#case-{index}\">{}</a></td>{}<td class=\"num\">{passed} / {}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
            esc(&case.name),
            status_cell(case.status),
            case.quantities.len(),
            sig(case.wall_time_s, 3),
            esc(&case.file)
        ));
    }
    page.push_str("</table>\n");
}

/// One case: description, error, quantities, studies, artifacts.
fn case_section(
    page: &mut String,
    index: usize,
    case: &CaseResult,
    figures: &[Option<String>],
    dir: &Path,
) -> Result<(), ReportError> {
    page.push_str(&format!(
        "<section id=\"case-{index}\">\n<h2>{} <span class=\"{}\">{}</span></h2>\n",
        esc(&case.name),
        status_word(case.status),
        status_word(case.status)
    ));
    page.push_str(&format!(
        "<p class=\"meta\">File {} · wall time {} s</p>\n",
        esc(&case.file),
        sig(case.wall_time_s, 3)
    ));
    if !case.description.is_empty() {
        page.push_str(&format!(
            "<p class=\"description\">{}</p>\n",
            esc(&case.description)
        ));
    }
    if let Some(error) = &case.error {
        page.push_str(&format!("<pre class=\"error\">{}</pre>\n", esc(error)));
    }
    if !case.quantities.is_empty() {
        quantities_table(page, &case.quantities);
    }
    for (j, (study, figure)) in case.studies.iter().zip(figures).enumerate() {
        study_section(page, index, j, study, figure.as_deref(), dir)?;
    }
    if !case.comparisons.is_empty() {
        super::credibility::comparisons_html(page, &case.comparisons);
        for c in &case.comparisons {
            figure_block(
                page,
                &super::credibility::cdf_stem(&case.name, &c.quantity),
                dir,
            )?;
        }
    }
    for curve in &case.plots {
        page.push_str(&format!("<h3>{}</h3>\n", esc(&curve.title)));
        figure_block(page, &super::curve_plot::curve_stem(&case.name, curve), dir)?;
    }
    // Pictures a case drew itself (domains, geometry) are shown too.
    for picture in case.artifacts.iter().filter(|a| a.kind == "png") {
        page.push_str(&format!(
            "<figure><img src=\"{0}\" alt=\"{1}\" style=\"max-width:100%\"><figcaption>{1}</figcaption></figure>\n",
            esc(&picture.path),
            esc(&picture.description)
        ));
    }
    if let Some(a) = &case.external {
        super::external::agreement_html(page, a);
    }
    if let Some(b) = &case.bench {
        super::bench::bench_html(page, b);
        if !b.levels.is_empty() {
            figure_block(page, &super::bench::bench_stem(&case.name), dir)?;
        }
    }
    if let Some(w) = super::work_precision::WorkPrecision::of(case) {
        super::work_precision::html(page, &w);
        figure_block(page, &super::work_precision::stem(&case.name), dir)?;
    }
    artifact_links(page, case, figures);
    page.push_str("</section>\n");
    Ok(())
}

/// Asserted quantities with what they were judged against.
fn quantities_table(page: &mut String, quantities: &[Quantity]) {
    page.push_str("<h3>Quantities</h3>\n<table>\n<tr><th>Quantity</th><th>Value</th><th>Unit</th><th>Reference</th><th>Kind</th><th>Source</th><th>Tolerance</th><th>Why</th><th>Verdict</th></tr>\n");
    for q in quantities {
        let (class, word) = match (q.verdict, &q.known_failure) {
            (Verdict::Pass, None) => ("pass", "pass".to_string()),
            (Verdict::Fail, None) => ("fail", "FAIL".to_string()),
            (Verdict::Fail, Some(why)) => ("errored", format!("fail, known: {}", esc(why))),
            (Verdict::Pass, Some(_)) => ("fail", "PASS, but a failure was expected".to_string()),
        };
        page.push_str(&format!(
            "<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td><td>{}</td><td class=\"num\">± ({} + {}·|ref|)</td><td>{}</td><td class=\"{class}\">{word}</td></tr>\n",
            esc(&q.name),
            sig(q.value, 6),
            esc(&q.unit),
            sig(q.reference.value, 6),
            esc(&q.reference.kind),
            esc(&q.reference.source),
            sig(q.tolerance.abs, 3),
            sig(q.tolerance.rel, 3),
            esc(&q.why)
        ));
    }
    page.push_str("</table>\n");
}

/// One study: convergence table, orders, GCI, figure.
fn study_section(
    page: &mut String,
    case: usize,
    index: usize,
    study: &Study,
    figure: Option<&str>,
    dir: &Path,
) -> Result<(), ReportError> {
    page.push_str(&format!(
        "<h3 id=\"case-{case}-study-{index}\">Study {}</h3>\n",
        esc(&study.name)
    ));
    if !study.levels.is_empty() {
        convergence_table(page, study);
    }
    if !study.orders.is_empty() {
        orders_table(page, &study.orders);
    }
    if !study.gci.is_empty() {
        gci_table(page, &study.gci);
    }
    match figure {
        Some(stem) => figure_block(page, stem, dir)?,
        None => page.push_str("<p class=\"meta\">No error norm to plot.</p>\n"),
    }
    Ok(())
}

/// The per-level table in the style of deal.II's `ConvergenceTable`: each
/// error norm is followed by its rate against the previous level,
/// ln(e_{i−1}/e_i) / ln(h_{i−1}/h_i), computed from the values shown.
fn convergence_table(page: &mut String, study: &Study) {
    let norms: BTreeSet<&str> = study
        .levels
        .iter()
        .flat_map(|level| level.errors.keys().map(String::as_str))
        .collect();
    let solvers: BTreeSet<&str> = study
        .levels
        .iter()
        .map(|level| level.effort.linear_solver.as_str())
        .filter(|s| !s.is_empty())
        .collect();
    page.push_str("<h4>Convergence</h4>\n");
    if !solvers.is_empty() {
        let names: Vec<String> = solvers.iter().map(|s| esc(s)).collect();
        page.push_str(&format!(
            "<p class=\"meta\">Linear solver: {}</p>\n",
            names.join(", ")
        ));
    }
    page.push_str(
        "<table>\n<tr><th>Level</th><th>h [m]</th><th>Nodes</th><th>Elements</th><th>DoFs</th>",
    );
    for norm in &norms {
        let unit = study
            .orders
            .iter()
            .find(|fit| fit.norm == *norm)
            .map(|fit| format!(" [{}]", esc(&fit.unit)))
            .unwrap_or_default();
        page.push_str(&format!("<th>{}{unit}</th><th>rate</th>", esc(norm)));
    }
    page.push_str(
        "<th>Assembly [s]</th><th>Solve [s]</th><th>Total [s]</th><th>‖Ku − f‖/‖f‖</th></tr>\n",
    );
    let mut previous: Option<&Level> = None;
    for level in &study.levels {
        page.push_str(&format!(
            "<tr><td>{}</td><td class=\"num\">{:.4e}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
            esc(&level.label),
            level.h,
            level.nodes,
            level.elements,
            level.dofs
        ));
        for norm in &norms {
            let error = level.errors.get(*norm).copied();
            let value = error.map(|e| format!("{e:.4e}")).unwrap_or_default();
            let rate = previous
                .zip(error)
                .and_then(|(prev, e)| rate(prev.h, *prev.errors.get(*norm)?, level.h, e))
                .map(|r| format!("{r:.3}"))
                .unwrap_or_default();
            page.push_str(&format!(
                "<td class=\"num\">{value}</td><td class=\"num\">{rate}</td>"
            ));
        }
        let effort = &level.effort;
        page.push_str(&format!(
            "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.2e}</td></tr>\n",
            sig(effort.assembly_s, 3),
            sig(effort.solve_s, 3),
            sig(effort.total_s, 3),
            effort.relative_residual
        ));
        previous = Some(level);
    }
    page.push_str("</table>\n");
}

/// Observed order between two levels, when both errors and sizes allow it.
fn rate(h_coarse: f64, e_coarse: f64, h_fine: f64, e_fine: f64) -> Option<f64> {
    let usable = [h_coarse, e_coarse, h_fine, e_fine]
        .into_iter()
        .all(positive);
    (usable && h_coarse != h_fine).then(|| (e_coarse / e_fine).ln() / (h_coarse / h_fine).ln())
}

/// Fitted orders as recorded by the runner.
fn orders_table(page: &mut String, orders: &[OrderFit]) {
    page.push_str("<h4>Observed order</h4>\n<table>\n<tr><th>Norm</th><th>Unit</th><th>Expected</th><th>Least squares</th><th>Least squares − expected</th><th>Pairwise</th></tr>\n");
    for fit in orders {
        let pairwise: Vec<String> = fit.pairwise.iter().map(|p| format!("{p:.3}")).collect();
        page.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:+.3}</td><td class=\"num\">{}</td></tr>\n",
            esc(&fit.norm),
            esc(&fit.unit),
            fit.expected,
            fit.least_squares,
            fit.least_squares - fit.expected,
            pairwise.join(", ")
        ));
    }
    page.push_str("</table>\n");
}

/// Richardson extrapolation and GCI per Celik et al. (2008); index 1 is the
/// finest level.
fn gci_table(page: &mut String, gci: &[Gci]) {
    page.push_str("<h4>Grid convergence index (Celik et al. 2008; 1 = finest)</h4>\n<table>\n<tr><th>Quantity</th><th>φ1</th><th>φ2</th><th>φ3</th><th>r21</th><th>r32</th><th>p (iterations)</th><th>φ_ext</th><th>Exact</th><th>GCI21 [%]</th><th>GCI32 [%]</th><th>Asymptotic ratio</th><th>Convergence</th></tr>\n");
    for g in gci {
        let exact = g.exact.map(|x| sig(x, 8)).unwrap_or_else(|| "—".into());
        page.push_str(&format!(
            "<tr><td>{} [{}]</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3} ({})</td><td class=\"num\">{}</td><td class=\"num\">{exact}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.3}</td><td>{}</td></tr>\n",
            esc(&g.quantity),
            esc(&g.unit),
            sig(g.phi[0], 8),
            sig(g.phi[1], 8),
            sig(g.phi[2], 8),
            g.r21,
            g.r32,
            g.p,
            g.p_iterations,
            sig(g.phi_ext, 8),
            sig(100.0 * g.gci21, 3),
            sig(100.0 * g.gci32, 3),
            g.asymptotic_ratio,
            esc(&g.convergence)
        ));
    }
    page.push_str("</table>\n");
}

/// The study's figure, inlined from its SVG, with links to both files.
pub(super) fn figure_block(page: &mut String, stem: &str, dir: &Path) -> Result<(), ReportError> {
    let svg = format!("figures/{stem}.svg");
    let png = format!("figures/{stem}.png");
    let path = dir.join(&svg);
    match fs::read_to_string(&path) {
        Ok(figure) => page.push_str(&format!("<div class=\"figure\">\n{figure}\n</div>\n")),
        Err(e) if e.kind() == ErrorKind::NotFound => page.push_str(&format!(
            "<p class=\"meta\">Figure {} has not been rendered (run <code>vv report</code>).</p>\n",
            esc(&svg)
        )),
        Err(source) => return Err(ReportError::Read { path, source }),
    }
    page.push_str(&format!(
        "<p class=\"meta\">Figure: <a href=\"{0}\">{0}</a> · <a href=\"{1}\">{1}</a></p>\n",
        esc(&svg),
        esc(&png)
    ));
    Ok(())
}

/// Links to the case's artifacts and to the run's tables, whose rows carry
/// the case name. Files this report wrote itself (figures shown above, the
/// tables) are left out of the case's list: once the runner has recorded
/// them in `results.json`, a re-render would otherwise list them twice.
fn artifact_links(page: &mut String, case: &CaseResult, figures: &[Option<String>]) {
    let shown: BTreeSet<String> = figures
        .iter()
        .flatten()
        .flat_map(|stem| [format!("figures/{stem}.svg"), format!("figures/{stem}.png")])
        .chain(["levels.parquet".into(), "quantities.parquet".into()])
        .collect();
    page.push_str("<h3>Artifacts</h3>\n<ul>\n");
    for artifact in case.artifacts.iter().filter(|a| !shown.contains(&a.path)) {
        let hint = match artifact.kind.as_str() {
            "vtu" | "pvd" => " (open in ParaView)",
            _ => "",
        };
        let name = if relative_link(&artifact.path) {
            format!("<a href=\"{0}\">{0}</a>", esc(&artifact.path))
        } else {
            esc(&artifact.path)
        };
        page.push_str(&format!(
            "<li>{name} [{}]{hint}: {}</li>\n",
            esc(&artifact.kind),
            esc(&artifact.description)
        ));
    }
    page.push_str(&format!(
        "<li><a href=\"levels.parquet\">levels.parquet</a>, \
         <a href=\"quantities.parquet\">quantities.parquet</a> [parquet]: \
         this case's rows have <code>case = \"{}\"</code></li>\n</ul>\n",
        esc(&case.name)
    ));
}

/// Whether `path` is a plain relative path that is safe to link: no
/// scheme (`javascript:`), not absolute, not protocol-relative.
fn relative_link(path: &str) -> bool {
    !path.is_empty() && !path.contains(':') && !path.starts_with('/') && !path.starts_with('\\')
}

/// `<td>` with the coloured status word.
fn status_cell(status: Status) -> String {
    let word = status_word(status);
    format!("<td class=\"{word}\">{word}</td>")
}

/// The status as written in `results.json`, also its CSS class.
fn status_word(status: Status) -> &'static str {
    match status {
        Status::Passed => "passed",
        Status::Failed => "failed",
        Status::Errored => "errored",
    }
}

/// `text` escaped for HTML text and double- or single-quoted attributes.
pub(super) fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `x` with `digits` significant digits: fixed notation for magnitudes in
/// [1e-3, 1e5), scientific otherwise; non-finite values as `NaN`/`inf`.
pub(super) fn sig(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let exponent = x.abs().log10().floor();
    if (-3.0..5.0).contains(&exponent) {
        let decimals = (digits as f64 - 1.0 - exponent).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            esc("<script>alert('x') & \"y\"</script>"),
            "&lt;script&gt;alert(&#39;x&#39;) &amp; &quot;y&quot;&lt;/script&gt;"
        );
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(1.23456, 3), "1.23");
        assert_eq!(sig(123.456, 4), "123.5");
        assert_eq!(sig(0.0123456, 3), "0.0123");
        assert_eq!(sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(sig(2.5e6, 2), "2.5e6");
        assert_eq!(sig(f64::NAN, 3), "NaN");
    }

    #[test]
    fn rate_of_second_order_pair() {
        let r = rate(0.2, 4.0, 0.1, 1.0).unwrap();
        assert!((r - 2.0).abs() < 1e-12);
        assert_eq!(rate(0.1, 1.0, 0.1, 1.0), None);
        assert_eq!(rate(0.2, 0.0, 0.1, 1.0), None);
    }

    #[test]
    fn only_relative_paths_are_linked() {
        assert!(relative_link("vtu/case-1.vtu"));
        assert!(!relative_link("javascript:alert(1)"));
        assert!(!relative_link("/etc/passwd"));
        assert!(!relative_link("//host/x"));
    }
}
