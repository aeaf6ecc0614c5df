//! A published source (paper, registry abstract) and the datasets it prints,
//! loaded from one TOML file and checked: known quantities, units of the
//! right dimension, finite values, an `sd_kind` wherever an SD is given.

use super::ClinicalError;
use super::quantity::{Measure, Quantity, Unit, quantity};
use super::schema::{CitationSpec, DatasetSpec, RowSpec, SourceFile};
pub use super::schema::{CitationStatus, SdKind, Statistic};
use std::collections::{BTreeMap, HashSet};
use std::fmt;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// One source file: who published what.
#[derive(Clone, Debug)]
pub struct Source {
    pub path: PathBuf,
    pub citation: Citation,
    pub note: Option<String>,
    pub datasets: Vec<Dataset>,
}

impl Source {
    /// The dataset with this `id`.
    pub fn dataset(&self, id: &str) -> Option<&Dataset> {
        self.datasets.iter().find(|d| d.id == id)
    }
}

#[derive(Clone, Debug)]
pub struct Citation {
    pub title: String,
    /// Empty where the source text names none (then `note` says so).
    pub authors: Vec<String>,
    pub venue: Option<String>,
    pub year: Option<u16>,
    /// "pmid", "doi", ...
    pub identifiers: BTreeMap<String, String>,
    pub status: CitationStatus,
    /// What the citation was checked against.
    pub checked_against: String,
    pub note: Option<String>,
}

impl fmt::Display for Citation {
    /// "First author et al. (year). Title. Venue. pmid: …" with what is known.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.authors.as_slice() {
            [] => write!(f, "(authors not given)")?,
            [one] => write!(f, "{one}")?,
            [first, ..] => write!(f, "{first} et al.")?,
        }
        match self.year {
            Some(y) => write!(f, " ({y}). ")?,
            None => write!(f, " (year not given). ")?,
        }
        write!(f, "{}.", self.title)?;
        if let Some(v) = &self.venue {
            write!(f, " {v}.")?;
        }
        for (k, v) in &self.identifiers {
            write!(f, " {k}: {v}.")?;
        }
        Ok(())
    }
}

/// One published table, or one statement, about one quantity.
#[derive(Clone, Debug)]
pub struct Dataset {
    pub id: String,
    /// Where in the source ("Table 1", "Abstract", with the quoted text).
    pub location: String,
    pub title: String,
    pub quantity: &'static Quantity,
    pub unit: Unit,
    pub statistic: Statistic,
    /// What a row's `sd` is and what it spreads over; set iff rows give one.
    pub spread: Option<(SdKind, String)>,
    /// What one row is ("patient", "ring ID", "arm").
    pub rows_are: String,
    /// Subjects behind the dataset, where the source gives it.
    pub n: Option<u32>,
    pub note: Option<String>,
    pub rows: Vec<Row>,
}

impl Dataset {
    /// The row labelled `label`.
    pub fn row(&self, label: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.label == label)
    }
}

#[derive(Clone, Debug)]
pub struct Row {
    pub label: String,
    pub value: Measure,
    pub sd: Option<Measure>,
    /// Subjects behind this row, where the source gives it.
    pub n: Option<u32>,
}

/// Loads and checks one source file.
///
/// # Errors
/// [`ClinicalError::Io`] if it cannot be read; [`ClinicalError::Invalid`]
/// with line and column for TOML syntax, unknown or missing keys, unknown
/// quantities, units of the wrong dimension and inconsistent datasets.
pub fn load_source(path: &Path) -> Result<Source, ClinicalError> {
    let text = std::fs::read_to_string(path).map_err(|e| ClinicalError::io(path, e))?;
    let file: SourceFile = toml::from_str(&text).map_err(|e| {
        ClinicalError::at_span(path, &text, e.span(), e.message().trim().to_string())
    })?;
    let at = |span: std::ops::Range<usize>, message: String| {
        ClinicalError::at_span(path, &text, Some(span), message)
    };
    let citation = citation(file.citation, &at)?;
    if file.dataset.get_ref().is_empty() {
        return Err(at(
            file.dataset.span(),
            "a source needs at least one [[dataset]]".into(),
        ));
    }
    let mut ids = HashSet::new();
    let mut datasets = Vec::new();
    for spec in file.dataset.into_inner() {
        if !ids.insert(spec.id.get_ref().clone()) {
            return Err(at(
                spec.id.span(),
                format!("dataset id {:?} is used twice", spec.id.get_ref()),
            ));
        }
        datasets.push(dataset(spec, &text, &at)?);
    }
    Ok(Source {
        path: path.to_path_buf(),
        citation,
        note: file.note,
        datasets,
    })
}

type At<'a> = dyn Fn(std::ops::Range<usize>, String) -> ClinicalError + 'a;

fn citation(spec: CitationSpec, at: &At) -> Result<Citation, ClinicalError> {
    if spec.authors.get_ref().is_empty() && spec.note.is_none() {
        return Err(at(
            spec.authors.span(),
            "authors is empty: add a citation note saying why (e.g. the text names none)".into(),
        ));
    }
    Ok(Citation {
        title: spec.title,
        authors: spec.authors.into_inner(),
        venue: spec.venue,
        year: spec.year,
        identifiers: spec.identifiers,
        status: spec.status,
        checked_against: spec.checked_against,
        note: spec.note,
    })
}

fn dataset(spec: DatasetSpec, text: &str, at: &At) -> Result<Dataset, ClinicalError> {
    let quantity = quantity(spec.quantity.get_ref()).map_err(|m| at(spec.quantity.span(), m))?;
    let unit =
        Unit::for_quantity(spec.unit.get_ref(), quantity).map_err(|m| at(spec.unit.span(), m))?;
    let n = spec.n.map(|n| positive(&n, at)).transpose()?;
    if spec.rows.get_ref().is_empty() {
        return Err(at(spec.rows.span(), "rows is empty".into()));
    }
    let rows_span = spec.rows.span();
    let mut labels = HashSet::new();
    let mut rows = Vec::new();
    for r in spec.rows.into_inner() {
        if !labels.insert(r.label.get_ref().clone()) {
            return Err(at(
                r.label.span(),
                format!("row label {:?} is used twice", r.label.get_ref()),
            ));
        }
        rows.push(row(r, n, spec.statistic, &unit, text, at)?);
    }
    let any_sd = rows.iter().any(|r| r.sd.is_some());
    let spread = match (spec.sd_kind, spec.sd_over, any_sd) {
        (Some(kind), Some(over), true) => Some((kind.into_inner(), over)),
        (Some(kind), None, true) => {
            return Err(at(
                kind.span(),
                "sd_kind needs sd_over: what the SD spreads over".into(),
            ));
        }
        (Some(kind), _, false) => {
            return Err(at(
                kind.span(),
                "sd_kind is given but no row has an sd".into(),
            ));
        }
        (None, _, true) => {
            return Err(at(
                rows_span,
                "rows give an sd: say what it is with sd_kind (sample_sd, population_sd, sd_unspecified, not_stated) and sd_over".into(),
            ));
        }
        (None, _, false) => None,
    };
    Ok(Dataset {
        id: spec.id.into_inner(),
        location: spec.location,
        title: spec.title,
        quantity,
        unit,
        statistic: spec.statistic,
        spread,
        rows_are: spec.rows_are,
        n,
        note: spec.note,
        rows,
    })
}

fn row(
    r: RowSpec,
    n: Option<u32>,
    statistic: Statistic,
    unit: &Unit,
    text: &str,
    at: &At,
) -> Result<Row, ClinicalError> {
    let measure = |v: &Spanned<f64>, what: &str| -> Result<Measure, ClinicalError> {
        if !v.get_ref().is_finite() {
            return Err(at(v.span(), format!("{what} must be finite")));
        }
        let literal = text.get(v.span()).unwrap_or_default();
        Ok(Measure::new(*v.get_ref(), literal, unit))
    };
    let value = measure(&r.value, "value")?;
    let sd = match &r.sd {
        None => None,
        Some(sd) if statistic == Statistic::Value => {
            return Err(at(
                sd.span(),
                "a statistic = \"value\" row has no sd; use statistic = \"mean\"".into(),
            ));
        }
        Some(sd) if *sd.get_ref() < 0.0 => return Err(at(sd.span(), "sd must be ≥ 0".into())),
        Some(sd) => Some(measure(sd, "sd")?),
    };
    let row_n = r.n.as_ref().map(|k| positive(k, at)).transpose()?;
    if let (Some(k), Some(total), Some(span)) = (row_n, n, r.n.as_ref().map(Spanned::span))
        && k > total
    {
        return Err(at(
            span,
            format!("row n = {k} exceeds the dataset's n = {total}"),
        ));
    }
    Ok(Row {
        label: r.label.into_inner(),
        value,
        sd,
        n: row_n,
    })
}

fn positive(n: &Spanned<u32>, at: &At) -> Result<u32, ClinicalError> {
    match *n.get_ref() {
        0 => Err(at(n.span(), "n must be ≥ 1".into())),
        k => Ok(k),
    }
}
