//! Outputs of an external code (FEniCSx) that solved a case's problem on the
//! same meshes, and their agreement with ours.
//!
//! An outputs folder holds `results.json` (per level: label, node and cell
//! counts, the scalars the code measured with their units, its timings, and
//! the file of nodal displacements), `PROVENANCE.toml` (versions, command,
//! date, mesh hashes) and one `displacement-<level>.csv.gz` per level with
//! columns `x,y,z,ux,uy,uz`. Both codes read the same mesh file, whose
//! coordinates are written in shortest round-trip form, so every external
//! node must coincide with one of ours to the last bit: nodes are matched by
//! their exact coordinates, and one that does not match is an error naming
//! the file and line.
//!
//! With P1 elements on identical meshes, and loads integrated by the same
//! rules, both codes assemble the same discrete system and their solutions
//! differ by the linear solvers' rounding only; with different rules, by
//! the quadrature error of the loads as well. The case states how close
//! that must be.

use crate::case::External;
use crate::compare::Measured;
use crate::results::{ExternalAgreement, Level, LevelAgreement, ScalarAgreement};
use crate::verification::convergence::least_squares_order;
use flate2::read::GzDecoder;
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use tavi_solver::mesh::TetMesh;

/// An outputs folder, loaded.
pub struct ExternalOutputs {
    pub code: String,
    pub dir: PathBuf,
    /// The folder as the case names it, for the report.
    pub shown: String,
    pub results: ExternalResults,
    pub provenance: Provenance,
}

/// What `vv` reads of an outputs folder's `results.json` (the file also
/// names its case and holds the script's timings and residuals, for
/// readers; a variant of a case may share its outputs, level by level).
#[derive(Debug, Deserialize)]
pub struct ExternalResults {
    pub levels: Vec<ExternalLevel>,
}

#[derive(Debug, Deserialize)]
pub struct ExternalLevel {
    pub label: String,
    pub nodes: usize,
    pub cells: usize,
    /// File of nodal displacements, relative to the folder.
    pub displacement: String,
    pub scalars: BTreeMap<String, f64>,
    pub units: BTreeMap<String, String>,
}

/// What `vv` reads of an outputs folder's `PROVENANCE.toml`.
#[derive(Debug, Deserialize)]
pub struct Provenance {
    pub versions: BTreeMap<String, String>,
    pub command: String,
    pub date: String,
}

/// Why an outputs folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ExternalError {
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    #[error("{path}:{line}: {message}")]
    Line {
        path: PathBuf,
        line: usize,
        message: String,
    },
}

fn file_error(path: &Path, message: impl Into<String>) -> ExternalError {
    ExternalError::File {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl ExternalOutputs {
    /// Reads the folder's `results.json` and `PROVENANCE.toml`.
    pub fn load(spec: &External) -> Result<Self, ExternalError> {
        let dir = spec.outputs.clone();
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read_to_string(&path)
                .map_err(|e| {
                    file_error(
                        &path,
                        format!(
                            "cannot read: {e} (regenerate with reference/fenicsx/regenerate.sh)"
                        ),
                    )
                })
                .map(|text| (path, text))
        };
        let (path, text) = read("results.json")?;
        let results: ExternalResults = serde_json::from_str(&text)
            .map_err(|e| file_error(&path, format!("not an outputs file: {e}")))?;
        let (path, text) = read("PROVENANCE.toml")?;
        let provenance: Provenance = toml::from_str(&text)
            .map_err(|e| file_error(&path, format!("not a provenance file: {}", e.message())))?;
        Ok(Self {
            code: spec.code.as_str().to_string(),
            shown: spec.outputs.display().to_string(),
            dir,
            results,
            provenance,
        })
    }

    /// Labels of the levels the outputs hold.
    pub fn labels(&self) -> Vec<&str> {
        self.results
            .levels
            .iter()
            .map(|l| l.label.as_str())
            .collect()
    }

    /// The external level of label `label`.
    pub fn level(&self, label: &str) -> Option<&ExternalLevel> {
        self.results.levels.iter().find(|l| l.label == label)
    }

    /// Compares our solution `u` on `mesh` (level `ours`) with the external
    /// level `theirs` (one of [`Self::level`]); `exact_nodal` is the exact
    /// field at our nodes, for the discretisation error beside the
    /// difference.
    pub fn compare_level(
        &self,
        theirs: &ExternalLevel,
        mesh: &TetMesh,
        u: &[f64],
        exact_nodal: &[f64],
        ours: &Level,
    ) -> Result<LevelAgreement, ExternalError> {
        let results_path = self.dir.join("results.json");
        let label = &ours.label;
        if theirs.nodes != mesh.n_nodes() || theirs.cells != mesh.n_tets() {
            return Err(file_error(
                &results_path,
                format!(
                    "level {label}: the external mesh has {} nodes and {} cells, ours {} and {}: not the same mesh",
                    theirs.nodes,
                    theirs.cells,
                    mesh.n_nodes(),
                    mesh.n_tets()
                ),
            ));
        }
        let path = self.dir.join(&theirs.displacement);
        let external = read_displacement(&path, mesh)?;
        let mut max_abs = 0.0f64;
        let mut max_ours = 0.0f64;
        let (mut diff2, mut ours2, mut err2, mut exact2) = (0.0, 0.0, 0.0, 0.0);
        for ((a, b), e) in u.iter().zip(&external).zip(exact_nodal) {
            max_abs = max_abs.max((a - b).abs());
            max_ours = max_ours.max(a.abs());
            diff2 += (a - b) * (a - b);
            ours2 += a * a;
            err2 += (a - e) * (a - e);
            exact2 += e * e;
        }
        let mut scalars = Vec::new();
        for (name, &value) in &theirs.scalars {
            let mine = match name.strip_prefix("error.") {
                Some(norm) => ours.errors.get(norm),
                None => ours.scalars.get(name),
            };
            let Some(&mine) = mine else {
                return Err(file_error(
                    &results_path,
                    format!("level {label}: scalar {name:?} is not one this case measures"),
                ));
            };
            scalars.push(ScalarAgreement {
                name: name.clone(),
                unit: theirs
                    .units
                    .get(name)
                    .cloned()
                    .unwrap_or_else(|| "1".into()),
                ours: mine,
                theirs: value,
                rel_diff: if value == 0.0 {
                    (mine - value).abs()
                } else {
                    ((mine - value) / value).abs()
                },
            });
        }
        Ok(LevelAgreement {
            label: label.clone(),
            nodes: mesh.n_nodes(),
            max_abs,
            rel_max: max_abs / max_ours,
            rel_l2: (diff2 / ours2).sqrt(),
            exact_rel_l2: (err2 / exact2).sqrt(),
            scalars,
        })
    }

    /// The agreement record for the results.
    pub fn summary(
        self,
        levels: Vec<LevelAgreement>,
        not_in_outputs: Vec<String>,
    ) -> ExternalAgreement {
        ExternalAgreement {
            code: self.code,
            versions: self.provenance.versions,
            date: self.provenance.date,
            command: self.provenance.command,
            outputs: self.shown,
            levels,
            not_in_outputs,
        }
    }
}

/// Worst-level agreement as measured quantities: `<code>.displacement.
/// {rel_l2, rel_max}.max` and `<code>.<scalar>.rel_diff.max`, with `code`
/// in lower case (`fenicsx.displacement.rel_l2.max`); and, over two or more
/// levels of sizes `h`, `<code>.displacement.rel_l2.order`, the
/// least-squares slope of the difference against h. Where the two codes
/// differ only by the quadrature of a smooth load (rules of degree q on
/// different points), that slope is q + 1; a lower one means the codes
/// solve different discrete problems.
pub fn measure(
    outputs: &ExternalOutputs,
    levels: &[LevelAgreement],
    h: &[f64],
    measured: &mut BTreeMap<String, Measured>,
) {
    let code = outputs.code.to_lowercase();
    let differences: Vec<f64> = levels.iter().map(|l| l.rel_l2).collect();
    if levels.len() >= 2
        && let Ok(order) = least_squares_order(h, &differences)
    {
        measured.insert(
            format!("{code}.displacement.rel_l2.order"),
            Measured {
                value: order,
                unit: "1".into(),
                exact: None,
                reference_kind: "theory",
            },
        );
    }
    let mut put = |name: String, value: f64| {
        let entry = measured.entry(name).or_insert(Measured {
            value: 0.0,
            unit: "1".into(),
            exact: None,
            reference_kind: "external",
        });
        entry.value = entry.value.max(value);
    };
    for level in levels {
        put(format!("{code}.displacement.rel_l2.max"), level.rel_l2);
        put(format!("{code}.displacement.rel_max.max"), level.rel_max);
        for s in &level.scalars {
            put(format!("{code}.{}.rel_diff.max", s.name), s.rel_diff);
        }
    }
}

/// Reads `x,y,z,ux,uy,uz` (gzip) and returns the displacement in our node
/// order, matching nodes by exact coordinates.
fn read_displacement(path: &Path, mesh: &TetMesh) -> Result<Vec<f64>, ExternalError> {
    let file =
        std::fs::File::open(path).map_err(|e| file_error(path, format!("cannot open: {e}")))?;
    let reader = BufReader::new(GzDecoder::new(file));
    let key = |x: f64, y: f64, z: f64| [x.to_bits(), y.to_bits(), z.to_bits()];
    let index: HashMap<[u64; 3], usize> = mesh
        .nodes
        .iter()
        .enumerate()
        .map(|(i, p)| (key(p.x, p.y, p.z), i))
        .collect();
    let mut u = vec![f64::NAN; 3 * mesh.n_nodes()];
    let mut seen = vec![false; mesh.n_nodes()];
    let line_error = |line: usize, message: String| ExternalError::Line {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut count = 0;
    for (i, line) in reader.lines().enumerate() {
        let number = i + 1;
        let line = line.map_err(|e| line_error(number, format!("cannot read: {e}")))?;
        if number == 1 {
            if line.trim() != "x,y,z,ux,uy,uz" {
                return Err(line_error(
                    1,
                    format!("expected the header x,y,z,ux,uy,uz, found {line:?}"),
                ));
            }
            continue;
        }
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| line_error(number, format!("expected six numbers: {e}")))?;
        let [x, y, z, ux, uy, uz] = <[f64; 6]>::try_from(values)
            .map_err(|v| line_error(number, format!("expected six numbers, found {}", v.len())))?;
        let node = *index.get(&key(x, y, z)).ok_or_else(|| {
            line_error(
                number,
                format!("node ({x:e}, {y:e}, {z:e}) is not a node of our mesh: the meshes differ"),
            )
        })?;
        if std::mem::replace(&mut seen[node], true) {
            return Err(line_error(
                number,
                format!("node ({x:e}, {y:e}, {z:e}) appears twice"),
            ));
        }
        u[3 * node..3 * node + 3].copy_from_slice(&[ux, uy, uz]);
        count += 1;
    }
    if count != mesh.n_nodes() {
        return Err(file_error(
            path,
            format!("{count} nodes, our mesh has {}", mesh.n_nodes()),
        ));
    }
    Ok(u)
}
