//! Relative errors between the simulated and the echo cohort means, against
//! the paper's "relative error … in the range of 1.7% - 24.2%" (Sec. 3,
//! repeated in Sec. 4), which names neither the denominator nor whether the
//! errors are of cohort means or per patient.
//!
//! Each reading is a function of r = sim/echo alone, falling for r < 1 and
//! rising for r > 1, so over the box of values the printed means may stand
//! for (± half a unit of their last digit) it is extreme at the corners, and
//! 0 if the two intervals overlap: that gives the interval rounding allows.

use super::{Arms, Section};
use crate::clinical::Source;
use crate::reproduce::{Cell, ReproduceError, inputs};

/// A reading's description and its value from (simulated, echo) means.
type Reading = (&'static str, fn(f64, f64) -> f64);

/// |sim − echo| ÷ a denominator: the readings of "relative error" tried.
const READINGS: [Reading; 3] = [
    ("|Δ mean| ÷ echo mean", |s, e| (s - e).abs() / e),
    ("|Δ mean| ÷ simulated mean", |s, e| (s - e).abs() / s),
    ("|Δ mean| ÷ mean of both", |s, e| {
        (s - e).abs() / (0.5 * (s + e))
    }),
];

pub(super) fn section(source: &Source, arms: &[Arms]) -> Result<Section, ReproduceError> {
    let range = inputs::dataset(source, "relative_error_range")?;
    let lowest = inputs::row(source, range, "lowest")?;
    let highest = inputs::row(source, range, "highest")?;
    let unit = range.unit.symbol.as_str();
    let shown = |fraction: f64| fraction / range.unit.factor;

    let mut cells = Vec::new();
    let mut findings = Vec::new();
    for (column, f) in READINGS {
        // (quantity, value, low, high) per quantity, as fractions.
        let per: Vec<(&str, f64, f64, f64)> = arms
            .iter()
            .map(|a| {
                let (low, high) = rounding_interval(f, a);
                (a.name(), f(a.sim.mean.si, a.echo.mean.si), low, high)
            })
            .collect();
        for &(name, value, low, high) in &per {
            cells.push(Cell::derived(
                name,
                column,
                unit,
                shown(value),
                format!(
                    "rounding of the printed means allows [{:.2}, {:.2}] {unit}",
                    shown(low),
                    shown(high)
                ),
            ));
        }
        let by_value = |a: &&(&str, f64, f64, f64), b: &&(&str, f64, f64, f64)| a.1.total_cmp(&b.1);
        let (Some(min), Some(max)) = (per.iter().min_by(by_value), per.iter().max_by(by_value))
        else {
            continue;
        };
        let min_interval = (
            per.iter().map(|p| p.2).fold(f64::INFINITY, f64::min),
            per.iter().map(|p| p.3).fold(f64::INFINITY, f64::min),
        );
        let max_interval = (
            per.iter().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max),
            per.iter().map(|p| p.3).fold(f64::NEG_INFINITY, f64::max),
        );
        let ends: Vec<(Cell, bool)> = [
            ("range: lowest", lowest, min, min_interval),
            ("range: highest", highest, max, max_interval),
        ]
        .into_iter()
        .map(|(label, row, (name, value, ..), (low, high))| {
            let published = row.value.printed;
            let allowed = (shown(low)..=shown(high)).contains(&published.value);
            let cell = Cell::compare(
                label,
                column,
                unit,
                published,
                shown(*value),
                format!(
                    "{name}; rounding of the printed means allows [{:.2}, {:.2}] {unit}, which {} the printed {}",
                    shown(low),
                    shown(high),
                    if allowed { "contains" } else { "excludes" },
                    published
                ),
            );
            (cell, allowed)
        })
        .collect();
        let verdicts: Vec<String> = ends
            .iter()
            .map(|(c, allowed)| {
                let shown = if c.is_reproduced() {
                    "reproduced"
                } else {
                    "not reproduced"
                };
                let rounding = if *allowed {
                    "within what rounding of the printed means allows"
                } else {
                    "outside what rounding of the printed means allows"
                };
                format!("{}: {shown}, {rounding}", c.row)
            })
            .collect();
        findings.push(format!(
            "{column}: per quantity {} (largest two: {}); the extremes {:.2} {unit} ({}) and {:.2} {unit} ({}) against the printed {}–{} {unit}. {}.",
            per.iter()
                .map(|p| format!("{} {:.2}", p.0, shown(p.1)))
                .collect::<Vec<_>>()
                .join(", "),
            largest_two(&per),
            shown(min.1),
            min.0,
            shown(max.1),
            max.0,
            lowest.value.printed,
            highest.value.printed,
            verdicts.join("; ")
        ));
        cells.extend(ends.into_iter().map(|(c, _)| c));
    }
    cells.push(Cell::not_recoverable(
        "range: lowest and highest",
        "per-patient relative errors, averaged per quantity",
        unit,
        None,
        "per-patient values are not published; a mean of per-patient relative errors differs from the relative error of the means",
    ));
    findings.push(
        "Which quantity gives 1.7 % and which 24.2 %, and what the denominator is, the paper does not say; if its relative errors are per patient and averaged, they cannot be recovered from the printed statistics.".into(),
    );
    Ok(Section::new("Relative errors", cells, findings))
}

/// The interval of `f(sim, echo)` over the printed means ± half a unit of
/// their last digit (see the module doc for why corners suffice).
fn rounding_interval(f: fn(f64, f64) -> f64, a: &Arms) -> (f64, f64) {
    let interval = |m: crate::clinical::Measure| {
        let half = m.printed.half_unit() * a.dataset.unit.factor;
        (m.si - half, m.si + half)
    };
    let (s, e) = (interval(a.sim.mean), interval(a.echo.mean));
    let corners = [f(s.0, e.0), f(s.0, e.1), f(s.1, e.0), f(s.1, e.1)];
    let high = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let low = if s.0 <= e.1 && e.0 <= s.1 {
        0.0
    } else {
        corners.iter().copied().fold(f64::INFINITY, f64::min)
    };
    (low, high)
}

/// The names of the two largest values, largest first.
fn largest_two(per: &[(&str, f64, f64, f64)]) -> String {
    let mut sorted: Vec<&(&str, f64, f64, f64)> = per.iter().collect();
    sorted.sort_by(|a, b| b.1.total_cmp(&a.1));
    sorted
        .iter()
        .take(2)
        .map(|p| p.0)
        .collect::<Vec<_>>()
        .join(", ")
}
