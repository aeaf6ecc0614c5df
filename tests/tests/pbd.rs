//! The position-based dynamics cases as a user runs them: the deployed
//! domain read back from the files `vv` writes and checked again here,
//! the same case twice giving the same numbers and the same files, bad
//! aorta meshes named by file without taking the other cases down, and
//! bad placements of a batch reported with their errors while the rest of
//! the batch stays valid.

use std::path::{Path, PathBuf};
use tavi_solver::anatomy::aorta::{AortaParams, generate};
use tavi_solver::mesh::surface::{TriMesh, check_closed, read_stl, self_intersections, write_stl};
use tavi_solver::mesh::vtu::read_surface_vtu;
use tavi_tests::{case, repo_root, results, vv_run, write};

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo_root().join(format!("cases/pbd/{name}.toml"))).unwrap()
}

/// Runs the case `text` alone as a user would; it must pass. Returns the
/// temporary folder (to keep it), the run folder and the case's record.
fn run_passing(text: &str, name: &str) -> (tempfile::TempDir, PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), &format!("{name}.toml"), text);
    let out = dir.path().join("run");
    assert_eq!(vv_run(&[&file], &out), 0);
    let c = case(&results(&out), name).clone();
    assert_eq!(c["status"], "passed", "{c:#}");
    (dir, out, c)
}

fn quantity(c: &serde_json::Value, name: &str) -> f64 {
    c["quantities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == name)
        .unwrap_or_else(|| panic!("no quantity {name} in {c:#}"))["value"]
        .as_f64()
        .unwrap()
}

/// The domain `vv` writes (STL and VTU) reads back as the same closed,
/// manifold, self-intersection-free surface, checked here by the mesh
/// module independently of the case's own verdicts.
#[test]
fn the_deployed_domain_reads_back_closed_and_free_of_intersections() {
    let (_dir, out, _) = run_passing(&shipped("deployment"), "pbd-deployment");
    let stl = read_stl(&out.join("fields/pbd-deployment-domain.stl")).unwrap();
    let vtu = read_surface_vtu(&out.join("fields/pbd-deployment-domain.vtu")).unwrap();
    assert_eq!(check_closed(&stl), Ok(()));
    assert!(self_intersections(&stl).is_empty());
    // STL stores f32 and welds equal coordinates; the VTU keeps f64 and the
    // numbering: the same triangles either way.
    assert_eq!(stl.n_triangles(), vtu.n_triangles());
    assert_eq!(stl.n_vertices(), vtu.n_vertices());
    assert_eq!(check_closed(&vtu), Ok(()));
    // The lumen's volume: positive (outward normals) and within the
    // parametric aorta's.
    let aorta = generate(&AortaParams::default()).unwrap();
    let v = vtu.enclosed_volume();
    assert!(
        v > 0.9 * aorta.wall.enclosed_volume() && v < aorta.wall.enclosed_volume(),
        "{v}"
    );
    assert!(out.join("figures/pbd-deployment-domains.png").exists());
}

/// Two runs of the same case: the same quantities to the last bit and the
/// same domain file, byte for byte.
#[test]
fn the_same_deployment_twice_gives_the_same_numbers_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "deployment.toml", &shipped("deployment"));
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    vv_run(&[&file], &a);
    vv_run(&[&file], &b);
    let (ra, rb) = (results(&a), results(&b));
    assert_eq!(
        case(&ra, "pbd-deployment")["quantities"],
        case(&rb, "pbd-deployment")["quantities"]
    );
    let read = |d: &Path| std::fs::read(d.join("fields/pbd-deployment-domain.stl")).unwrap();
    assert_eq!(read(&a), read(&b));
}

/// The shipped deployment case on an aorta given as files.
fn from_files(name: &str, mesh: &str) -> String {
    shipped("deployment")
        .replace("name = \"pbd-deployment\"", &format!("name = \"{name}\""))
        .replace(
            "[deployment.aorta]\n# 64 vertices per ring: 12 418 vertices.\naround = 64",
            &format!("[deployment.aorta]\nmesh = \"{mesh}\"\ncentreline = \"centreline.csv\""),
        )
}

/// An aorta surface that is open (its inlet cap removed) or non-manifold
/// (a fin on one edge) is refused with an error naming the file and what
/// is wrong; the same aorta closed, from an STL file, deploys and passes;
/// a good case in the same run is untouched.
#[test]
fn bad_aorta_meshes_are_named_and_the_rest_of_the_run_passes() {
    let dir = tempfile::tempdir().unwrap();
    let aorta = generate(&AortaParams::default()).unwrap();
    let mut csv = String::from("x,y,z\n");
    for p in aorta.centreline.points() {
        csv.push_str(&format!("{:e},{:e},{:e}\n", p.x, p.y, p.z));
    }
    write(dir.path(), "centreline.csv", &csv);
    write_stl(&dir.path().join("closed.stl"), &aorta.wall).unwrap();
    let inlet_centre = *aorta.inlet.last().unwrap();
    // STL keeps only the vertices its triangles use, so the cap's centre
    // goes with them.
    let open = TriMesh {
        vertices: aorta.wall.vertices.clone(),
        triangles: aorta
            .wall
            .triangles
            .iter()
            .copied()
            .filter(|t| !t.contains(&inlet_centre))
            .collect(),
    };
    write_stl(&dir.path().join("open.stl"), &open).unwrap();
    let mut fin = aorta.wall.clone();
    let [a, b, _] = fin.triangles[0];
    let mut tip = fin.vertices[a];
    tip.x += 0.01;
    fin.vertices.push(tip);
    fin.triangles.push([a, b, fin.vertices.len() - 1]);
    write_stl(&dir.path().join("fin.stl"), &fin).unwrap();

    let files = [
        write(
            dir.path(),
            "closed.toml",
            &from_files("closed", "closed.stl"),
        ),
        write(dir.path(), "open.toml", &from_files("open", "open.stl")),
        write(dir.path(), "fin.toml", &from_files("fin", "fin.stl")),
        write(dir.path(), "chain.toml", &shipped("chain")),
    ];
    let out = dir.path().join("run");
    let refs: Vec<&Path> = files.iter().map(|f| f.as_path()).collect();
    assert_ne!(vv_run(&refs, &out), 0);
    let r = results(&out);
    assert_eq!(case(&r, "pbd-chain")["status"], "passed");
    assert_eq!(
        case(&r, "closed")["status"],
        "passed",
        "{:#}",
        case(&r, "closed")
    );
    for (name, what) in [("open", "not closed"), ("fin", "shared by 3 triangles")] {
        let c = case(&r, name);
        assert_eq!(c["status"], "errored", "{c:#}");
        let e = c["error"].as_str().unwrap();
        assert!(
            e.contains(&format!("{name}.stl")) && e.contains("closed, manifold"),
            "{e}"
        );
        assert!(e.to_lowercase().contains(what), "{e}");
    }
}

/// A batch of three drawn placements and two bad extra ones: one off the
/// centre-line (s = 1.2) and one with a valve too large for the aorta
/// (40 mm). The bad ones fail with errors that say so, recorded in the
/// batch table; the drawn ones stay valid and the case's verdicts pass.
#[test]
fn bad_placements_fail_alone_and_the_batch_stays_valid() {
    let text = shipped("batch")
        .replace("count = 50", "count = 3")
        .replace("resolutions = [48, 96, 128]", "resolutions = []")
        .replace("reference = 50.0", "reference = 3.0")
        + r#"
[[deployment.batch.extra]]
s = 1.2

[[deployment.batch.extra]]
size = "40 mm"

[[expect]]
quantity = "extra.failed"
reference = 2.0
source = "both extra placements are bad"
abs_tolerance = 0.5
why = "A count."
"#;
    let (_dir, out, c) = run_passing(&text, "pbd-batch");
    assert_eq!(quantity(&c, "batch.valid"), 3.0);
    let table = std::fs::read_to_string(out.join("pbd-batch-batch.csv")).unwrap();
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 1 + 5, "{table}");
    assert!(rows[1..4].iter().all(|r| r.contains(",valid,")), "{table}");
    assert!(
        rows[4].starts_with("extra 0,") && rows[4].contains("outside the centre-line"),
        "{}",
        rows[4]
    );
    assert!(
        rows[5].starts_with("extra 1,") && rows[5].contains("too large"),
        "{}",
        rows[5]
    );
}

/// The shipped batch as the default suite runs it: fifty drawn placements,
/// every one a valid domain in the table, a picture, and the scaling study
/// reaching a wall of about 50k vertices.
#[test]
fn the_shipped_batch_gives_fifty_valid_domains() {
    let (_dir, out, c) = run_passing(&shipped("batch"), "pbd-batch");
    assert_eq!(quantity(&c, "batch.valid"), 50.0);
    let table = std::fs::read_to_string(out.join("pbd-batch-batch.csv")).unwrap();
    assert_eq!(
        table.lines().filter(|l| l.contains(",valid,")).count(),
        50,
        "{table}"
    );
    assert!(out.join("figures/pbd-batch-domains.png").exists());
    let levels = c["studies"][0]["levels"].as_array().unwrap();
    let vertices: Vec<u64> = levels
        .iter()
        .map(|l| l["nodes"].as_u64().unwrap())
        .collect();
    assert!(
        vertices.windows(2).all(|w| w[0] < w[1]) && vertices[2] > 45_000,
        "{vertices:?}"
    );
}
