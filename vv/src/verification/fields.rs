//! Reading a case kind's own table, field by field, with errors that name
//! the file, the field and its place; and recording measured quantities
//! and order fits the way every verification kind reports them.

use crate::case::{CaseError, CaseFile};
use crate::compare::Measured;
use crate::results::{Level, OrderFit};
use crate::units::{Dimension, parse_quantity};
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

pub(crate) fn measured(
    value: f64,
    unit: &str,
    exact: Option<(f64, String)>,
    reference_kind: &'static str,
) -> Measured {
    Measured {
        value,
        unit: unit.into(),
        exact,
        reference_kind,
    }
}

/// Reads the fields of one table of a case file, naming the file, the
/// field and its place in errors.
pub(crate) struct Fields<'a> {
    pub path: &'a Path,
    pub source: &'a str,
    pub table: &'static str,
}

impl Fields<'_> {
    pub fn error<T>(
        &self,
        span: Option<std::ops::Range<usize>>,
        field: &str,
        message: String,
    ) -> Result<T, CaseError> {
        Err(CaseError::new(
            self.path,
            self.source,
            span,
            format!("{}.{field}: {message}", self.table),
        ))
    }

    /// A finite quantity of dimension `dimension` that `accept` admits,
    /// `expected` naming what it admits in the error.
    fn quantity(
        &self,
        s: &Spanned<String>,
        field: &str,
        dimension: Dimension,
        accept: fn(f64) -> bool,
        expected: &str,
    ) -> Result<f64, CaseError> {
        let value = match parse_quantity(s.get_ref(), dimension) {
            Ok(v) => v,
            Err(e) => return self.error(Some(s.span()), field, e.to_string()),
        };
        if !(value.is_finite() && accept(value)) {
            return self.error(
                Some(s.span()),
                field,
                format!(
                    "expected {expected} ({}), found {:?}",
                    dimension.describe(),
                    s.get_ref()
                ),
            );
        }
        Ok(value)
    }

    /// A positive, finite quantity of dimension `dimension`.
    pub fn positive(
        &self,
        s: &Spanned<String>,
        field: &str,
        dimension: Dimension,
    ) -> Result<f64, CaseError> {
        self.quantity(s, field, dimension, |v| v > 0.0, "a positive quantity")
    }

    /// A non-negative, finite quantity of dimension `dimension` (zero
    /// turns a term off).
    pub fn non_negative(
        &self,
        s: &Spanned<String>,
        field: &str,
        dimension: Dimension,
    ) -> Result<f64, CaseError> {
        self.quantity(
            s,
            field,
            dimension,
            |v| v >= 0.0,
            "a quantity of zero or more",
        )
    }

    /// A tube's inner and outer radii and length, a < b.
    pub fn tube(
        &self,
        inner: &Spanned<String>,
        outer: &Spanned<String>,
        length: &Spanned<String>,
    ) -> Result<(f64, f64, f64), CaseError> {
        let a = self.positive(inner, "inner_radius", Dimension::LENGTH)?;
        let b = self.positive(outer, "outer_radius", Dimension::LENGTH)?;
        if b <= a {
            return self.error(
                Some(outer.span()),
                "outer_radius",
                "expected an outer radius above the inner one".into(),
            );
        }
        Ok((a, b, self.positive(length, "length", Dimension::LENGTH)?))
    }

    /// Each entry of a list of positive quantities.
    pub fn positive_list(
        &self,
        s: &Spanned<Vec<String>>,
        field: &str,
        dimension: Dimension,
    ) -> Result<Vec<f64>, CaseError> {
        s.get_ref()
            .iter()
            .map(|text| {
                let spanned = Spanned::new(s.span(), text.clone());
                self.positive(&spanned, field, dimension)
            })
            .collect()
    }

    /// A number in `[low, high]`.
    pub fn number_in(
        &self,
        s: &Spanned<f64>,
        field: &str,
        low: f64,
        high: f64,
    ) -> Result<f64, CaseError> {
        let v = *s.get_ref();
        if !(v.is_finite() && (low..=high).contains(&v)) {
            return self.error(
                Some(s.span()),
                field,
                format!("expected a number in [{low}, {high}], found {v}"),
            );
        }
        Ok(v)
    }

    /// Particle counts of a study's levels: `levels` or more, increasing,
    /// each in `[low, high]`; `what` says what they count.
    pub fn resolutions(
        &self,
        s: &Spanned<Vec<usize>>,
        levels: usize,
        (low, high): (usize, usize),
        what: &str,
    ) -> Result<Vec<usize>, CaseError> {
        let n = s.get_ref().clone();
        if n.len() < levels
            || n.windows(2).any(|w| w[1] <= w[0])
            || n.iter().any(|c| !(low..=high).contains(c))
        {
            return self.error(
                Some(s.span()),
                "resolutions",
                format!("expected {levels} or more increasing particle counts {what}, from {low} to {high}, found {n:?}"),
            );
        }
        Ok(n)
    }

    /// A count in `[low, high]`.
    pub fn count_in(
        &self,
        s: &Spanned<usize>,
        field: &str,
        low: usize,
        high: usize,
    ) -> Result<usize, CaseError> {
        let v = *s.get_ref();
        if !(low..=high).contains(&v) {
            return self.error(
                Some(s.span()),
                field,
                format!("expected a whole number from {low} to {high}, found {v}"),
            );
        }
        Ok(v)
    }
}

/// The kind's own table of a case file (any table another kind owns is
/// refused), with a reader for its fields; `fields` lists them for the
/// error when the table is missing.
pub(crate) fn own_table<'a, T>(
    path: &'a Path,
    source: &'a str,
    file: &CaseFile,
    table: &'static str,
    spec: Option<&'a T>,
    fields: &str,
) -> Result<(&'a T, Fields<'a>), CaseError> {
    crate::verification::uniaxial::reject_foreign_tables(path, source, file, table)?;
    let spec = spec.ok_or_else(|| {
        CaseError::new(
            path,
            source,
            None,
            format!(
                "{table}: a {} case needs a [{table}] table ({fields})",
                file.kind.as_str()
            ),
        )
    })?;
    Ok((
        spec,
        Fields {
            path,
            source,
            table,
        },
    ))
}

/// The order fit of the relative errors `e` of `name` over the levels
/// `h`, recorded as `<name>.rel_error.finest` and `order.<name>`.
pub(crate) fn record_order(
    m: &mut BTreeMap<String, Measured>,
    name: &str,
    expected: f64,
    h: &[f64],
    e: &[f64],
) -> Result<OrderFit, String> {
    let fit = crate::verification::convergence::order_fit(name, expected, h, e)?;
    m.insert(
        format!("{name}.rel_error.finest"),
        measured(*e.last().expect("levels"), "1", None, "analytic"),
    );
    m.insert(
        format!("order.{name}"),
        measured(fit.least_squares, "1", None, "theory"),
    );
    Ok(fit)
}

/// `record_order` of the error `name` of a study's levels against their h.
pub(crate) fn record_level_order(
    m: &mut BTreeMap<String, Measured>,
    levels: &[Level],
    name: &str,
    expected: f64,
) -> Result<OrderFit, String> {
    let h: Vec<f64> = levels.iter().map(|l| l.h).collect();
    let e: Vec<f64> = levels.iter().map(|l| l.errors[name]).collect();
    record_order(m, name, expected, &h, &e)
}
