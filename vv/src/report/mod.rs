//! The report: renders a run folder from its `results.json` alone.
//!
//! A report never re-runs physics; everything it shows is read from
//! [`RunResults`], so a reviewer can regenerate it (`vv report DIR`) and get
//! the same bytes. It writes
//!
//! - `figures/<case>-<study>.svg|png`: a log-log convergence plot per study
//!   ([`convergence_plot`]),
//! - `levels.parquet` and `quantities.parquet`: the run's numbers as tables
//!   for notebooks and cross-run diffs ([`write_parquet`]),
//! - `figures/<case>-cdf-<quantity>.svg|png`: the CDFs of each validation
//!   comparison with the area between them shaded ([`cdf_plot`]),
//! - `figures/<case>-work-precision.svg|png`: each code's error against
//!   its solve time, where a case's study judged both codes and `--bench`
//!   timed them (`work_precision`),
//! - `index.html`: a self-contained page with every case, verdict, table
//!   and figure, and the credibility assessments ([`write_index`]),
//! - `report.md`: the same as Markdown ([`write_markdown`]).
//!
//! [`render`] does all of it; [`render_from_dir`] reads `results.json` first.

mod bench;
mod cdf_plot;
mod credibility;
mod curve_plot;
mod external;
mod html;
mod markdown;
mod plot;
mod tables;
mod work_precision;

#[cfg(test)]
mod tests;

pub use bench::write_bench;
pub use cdf_plot::cdf_plot;
pub use curve_plot::curve_plot;
pub use html::write_index;
pub use markdown::write_markdown;
pub use plot::convergence_plot;
pub use tables::write_parquet;

use crate::results::{Artifact, RunResults};
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// Why a report could not be written; every variant names the file involved
/// so the message alone tells the user where to look.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or folder could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A file or folder could not be created, written or renamed into place.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// `results.json` does not parse as the results schema.
    #[error("{} is not a valid results file: {source}", path.display())]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// Polars could not build or write a table.
    #[error("cannot write table {}: {source}", path.display())]
    Table {
        path: PathBuf,
        source: polars::error::PolarsError,
    },
    /// Plotters could not draw a figure, or the study has nothing to plot.
    #[error("cannot draw figure {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    /// The embedded font (`vv/assets/DejaVuSans.ttf`) was rejected by the
    /// font loader; figures need it for every label.
    #[error("embedded font {} is not a usable font", path.display())]
    Font { path: PathBuf },
}

/// Renders the whole report for `run` into `dir`: one convergence plot per
/// study that has error norms, the parquet tables, and `index.html`.
///
/// Returns the artifacts written, with paths relative to `dir`, so the
/// runner can record them in `results.json`. Rendering the same `run` twice
/// gives byte-identical `index.html` and SVG files.
pub fn render(run: &RunResults, dir: &Path) -> Result<Vec<Artifact>, ReportError> {
    let mut artifacts = Vec::new();
    for (case, studies) in run.cases.iter().zip(figure_plan(run)) {
        for (study, stem) in case.studies.iter().zip(studies) {
            let Some(stem) = stem else { continue };
            let svg = format!("figures/{stem}.svg");
            let png = format!("figures/{stem}.png");
            convergence_plot(study, &dir.join(&svg), &dir.join(&png))?;
            let what = format!(
                "convergence of study '{}' of case '{}'",
                study.name, case.name
            );
            artifacts.extend(figure_artifacts(svg, png, &what));
        }
    }
    for case in &run.cases {
        for comparison in &case.comparisons {
            let stem = credibility::cdf_stem(&case.name, &comparison.quantity);
            let (svg, png) = (format!("figures/{stem}.svg"), format!("figures/{stem}.png"));
            cdf_plot(comparison, &dir.join(&svg), &dir.join(&png))?;
            let what = format!(
                "CDFs of {} in case '{}', area shaded",
                comparison.quantity, case.name
            );
            artifacts.extend(figure_artifacts(svg, png, &what));
        }
    }
    for case in &run.cases {
        for curve in &case.plots {
            let stem = curve_plot::curve_stem(&case.name, curve);
            let (svg, png) = (format!("figures/{stem}.svg"), format!("figures/{stem}.png"));
            curve_plot(curve, &dir.join(&svg), &dir.join(&png))?;
            let what = format!("{} (case '{}')", curve.title, case.name);
            artifacts.extend(figure_artifacts(svg, png, &what));
        }
    }
    for case in &run.cases {
        let Some(b) = &case.bench else { continue };
        let stem = bench::bench_stem(&case.name);
        let (svg, png) = (format!("figures/{stem}.svg"), format!("figures/{stem}.png"));
        if bench::bench_plot(b, &dir.join(&svg), &dir.join(&png))? {
            let what = format!(
                "time against unknowns, vv and {}, case '{}'",
                b.code, case.name
            );
            artifacts.extend(figure_artifacts(svg, png, &what));
        }
    }
    for case in &run.cases {
        let Some(w) = work_precision::WorkPrecision::of(case) else {
            continue;
        };
        let stem = work_precision::stem(&case.name);
        let (svg, png) = (format!("figures/{stem}.svg"), format!("figures/{stem}.png"));
        work_precision::plot(&w, &dir.join(&svg), &dir.join(&png))?;
        let what = format!(
            "error against solve time, vv and {}, case '{}'",
            w.code, case.name
        );
        artifacts.extend(figure_artifacts(svg, png, &what));
    }
    artifacts.extend(write_parquet(run, dir)?);
    write_index(run, dir)?;
    write_markdown(run, dir)?;
    artifacts.push(Artifact {
        kind: "md".into(),
        path: "report.md".into(),
        description: "the report as Markdown".into(),
    });
    Ok(artifacts)
}

/// The two files of one figure, as artifacts.
fn figure_artifacts(svg: String, png: String, what: &str) -> [Artifact; 2] {
    [
        Artifact {
            kind: "svg".into(),
            path: svg,
            description: format!("{what} (vector)"),
        },
        Artifact {
            kind: "png".into(),
            path: png,
            description: format!("{what} (raster)"),
        },
    ]
}

/// Reads `dir/results.json` and renders the report into `dir`, as
/// `vv report DIR` does; see [`render`].
pub fn render_from_dir(dir: &Path) -> Result<Vec<Artifact>, ReportError> {
    let path = dir.join("results.json");
    let text = fs::read_to_string(&path).map_err(|source| ReportError::Read {
        path: path.clone(),
        source,
    })?;
    let run: RunResults =
        serde_json::from_str(&text).map_err(|source| ReportError::Json { path, source })?;
    render(&run, dir)
}

/// True for values a logarithmic axis can show.
fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// File stems (without folder or extension) of the figure of every study,
/// indexed like `run.cases[i].studies[j]`; `None` for studies with nothing
/// to plot.
///
/// Stems are built from the case and study names restricted to
/// `[A-Za-z0-9._-]` and made unique with a numeric suffix, so names with
/// slashes or spaces cannot escape `figures/` and two cases cannot overwrite
/// each other's figures. The plot writer and the HTML page share this plan.
fn figure_plan(run: &RunResults) -> Vec<Vec<Option<String>>> {
    let mut taken = BTreeSet::new();
    run.cases
        .iter()
        .map(|case| {
            case.studies
                .iter()
                .map(|study| {
                    plot::plottable(study).then(|| {
                        let base = format!("{}-{}", file_safe(&case.name), file_safe(&study.name));
                        let mut stem = base.clone();
                        let mut n = 2;
                        while !taken.insert(stem.clone()) {
                            stem = format!("{base}-{n}");
                            n += 1;
                        }
                        stem
                    })
                })
                .collect()
        })
        .collect()
}

/// `name` with every character outside `[A-Za-z0-9._-]` replaced by `_`,
/// and a leading dot replaced too so no figure is a hidden file.
pub(crate) fn file_safe(name: &str) -> String {
    let safe: String = name
        .chars()
        .enumerate()
        .map(|(i, c)| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || (c == '.' && i > 0) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if safe.is_empty() { "_".into() } else { safe }
}

/// A figure that can be drawn on any plotters backend, so one description
/// gives both the SVG and the PNG.
trait Drawable {
    /// Draws on `root`; [`write_figure`] presents it.
    fn draw_on<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// Draws `figure` as SVG to `svg` and as PNG to `png` (800 × 600), each
/// through a temporary sibling renamed into place.
fn write_figure(figure: &impl Drawable, svg: &Path, png: &Path) -> Result<(), ReportError> {
    use plotters::prelude::*;
    let error = |path: &Path, message: String| ReportError::Plot {
        path: path.to_path_buf(),
        message,
    };
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, plot::SIZE).into_drawing_area();
        figure
            .draw_on(&root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|e| error(svg, e))?;
    }
    write_atomic(svg, text.as_bytes())?;
    create_parent(png)?;
    let tmp = temporary_path(png);
    // The bitmap backend writes its file when presented.
    let drawn = {
        let root = BitMapBackend::new(&tmp, plot::SIZE).into_drawing_area();
        figure
            .draw_on(&root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
    };
    if let Err(message) = drawn {
        let _ = fs::remove_file(&tmp);
        return Err(error(&tmp, message));
    }
    commit(&tmp, png)
}

/// Creates the parent folder of `path` if needed.
fn create_parent(path: &Path) -> Result<(), ReportError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => {
            fs::create_dir_all(parent).map_err(|source| ReportError::Write {
                path: parent.to_path_buf(),
                source,
            })
        }
        _ => Ok(()),
    }
}

/// The temporary sibling a file is written to before it is renamed into
/// place: `name.ext` becomes `name.tmp.ext`, keeping the extension because
/// the PNG encoder picks its format from it.
fn temporary_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    let name = match (stem, path.extension()) {
        (Some(stem), Some(ext)) => format!("{stem}.tmp.{}", ext.to_string_lossy()),
        (Some(stem), None) => format!("{stem}.tmp"),
        _ => ".tmp".into(),
    };
    path.with_file_name(name)
}

/// Moves a fully written temporary file onto `path`, so readers never see
/// a half-written report file.
fn commit(tmp: &Path, path: &Path) -> Result<(), ReportError> {
    fs::rename(tmp, path).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to `path` atomically (temporary sibling, then rename),
/// creating the parent folder.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    create_parent(path)?;
    let tmp = temporary_path(path);
    fs::write(&tmp, bytes).map_err(|source| ReportError::Write {
        path: tmp.clone(),
        source,
    })?;
    commit(&tmp, path)
}
