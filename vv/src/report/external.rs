//! The agreement with an external code, as tables: per level, the
//! code-to-code difference of the displacement field beside our
//! discretisation error (what the difference is read against), and the
//! scalars both codes measured.

use super::html::{esc, sig};
use crate::results::ExternalAgreement;

/// One line naming the code, its versions and when its outputs were made.
fn provenance_line(a: &ExternalAgreement) -> String {
    let versions: Vec<String> = a
        .versions
        .iter()
        .filter(|(k, _)| k.as_str() != "blas")
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    format!(
        "{} ({}), outputs {} of {}, made by `{}`",
        a.code,
        versions.join(", "),
        a.outputs,
        a.date,
        a.command
    )
}

/// Scalar names in first-level order, the columns of the scalar table.
fn scalar_names(a: &ExternalAgreement) -> Vec<&str> {
    a.levels
        .first()
        .map(|l| l.scalars.iter().map(|s| s.name.as_str()).collect())
        .unwrap_or_default()
}

pub(super) fn agreement_markdown(out: &mut String, a: &ExternalAgreement) {
    out.push_str(&format!(
        "\n**Agreement with {}** — {}\n\n",
        a.code,
        provenance_line(a)
    ));
    out.push_str("| level | nodes | ‖Δu‖₂/‖u‖₂ | ‖Δu‖∞/‖u‖∞ | max |Δu| [m] | discretisation error ‖u − u_exact‖₂/‖u_exact‖₂ |\n|---|---|---|---|---|---|\n");
    for l in &a.levels {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            l.label,
            l.nodes,
            sig(l.rel_l2, 3),
            sig(l.rel_max, 3),
            sig(l.max_abs, 3),
            sig(l.exact_rel_l2, 3)
        ));
    }
    if !a.not_in_outputs.is_empty() {
        out.push_str(&format!(
            "\nNot compared (no {} output): {}.\n",
            a.code,
            a.not_in_outputs.join(", ")
        ));
    }
    let names = scalar_names(a);
    if names.is_empty() {
        return;
    }
    out.push_str("\n| level |");
    for n in &names {
        out.push_str(&format!(" {n}: ours | {} | rel. diff. |", a.code));
    }
    out.push_str("\n|---|");
    out.push_str(&"---|---|---|".repeat(names.len()));
    out.push('\n');
    for l in &a.levels {
        out.push_str(&format!("| {} |", l.label));
        for s in &l.scalars {
            out.push_str(&format!(
                " {} | {} | {} |",
                sig(s.ours, 10),
                sig(s.theirs, 10),
                sig(s.rel_diff, 2)
            ));
        }
        out.push('\n');
    }
}

pub(super) fn agreement_html(page: &mut String, a: &ExternalAgreement) {
    page.push_str(&format!(
        "<h3>Agreement with {}</h3>\n<p class=\"meta\">{}</p>\n",
        esc(&a.code),
        esc(&provenance_line(a))
    ));
    page.push_str("<table>\n<tr><th>Level</th><th>Nodes</th><th>‖Δu‖₂/‖u‖₂</th><th>‖Δu‖∞/‖u‖∞</th><th>max |Δu| [m]</th><th>Discretisation error ‖u − u<sub>exact</sub>‖₂/‖u<sub>exact</sub>‖₂</th></tr>\n");
    for l in &a.levels {
        page.push_str(&format!(
            "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>\n",
            esc(&l.label),
            l.nodes,
            sig(l.rel_l2, 3),
            sig(l.rel_max, 3),
            sig(l.max_abs, 3),
            sig(l.exact_rel_l2, 3)
        ));
    }
    page.push_str("</table>\n");
    if !a.not_in_outputs.is_empty() {
        page.push_str(&format!(
            "<p class=\"meta\">Not compared (no {} output): {}.</p>\n",
            esc(&a.code),
            esc(&a.not_in_outputs.join(", "))
        ));
    }
    let names = scalar_names(a);
    if names.is_empty() {
        return;
    }
    page.push_str("<table>\n<tr><th rowspan=\"2\">Level</th>");
    for n in &names {
        page.push_str(&format!("<th colspan=\"3\">{}</th>", esc(n)));
    }
    page.push_str("</tr>\n<tr>");
    for _ in &names {
        page.push_str(&format!(
            "<th>ours</th><th>{}</th><th>rel. diff.</th>",
            esc(&a.code)
        ));
    }
    page.push_str("</tr>\n");
    for l in &a.levels {
        page.push_str(&format!("<tr><td>{}</td>", esc(&l.label)));
        for s in &l.scalars {
            page.push_str(&format!(
                "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>",
                sig(s.ours, 10),
                sig(s.theirs, 10),
                sig(s.rel_diff, 2)
            ));
        }
        page.push_str("</tr>\n");
    }
    page.push_str("</table>\n");
}
