"""Shared pieces of the FEniCSx reference scripts.

Each script solves, with dolfinx, the problem `vv export` wrote for one
case (`problem.json` and one Gmsh MSH 2.2 file per level), on exactly those
meshes, and writes what `vv` compares with:

- `results.json`: per level the node and cell counts, the scalars the case
  measures (with units), and the script's own timer readings (set-up,
  assembly, solve, total);
- `displacement-<level>.csv.gz`: nodal displacements with the nodes'
  coordinates, `x,y,z,ux,uy,uz`, every number in round-trip precision;
- `PROVENANCE.toml`: dolfinx, PETSc, UFL, FFCx, basix and Python versions,
  the command, the date, the wall time and the SHA-256 of every mesh file.

P1 Lagrange elements, linear elasticity sigma = lambda tr(eps) I + 2 mu eps,
the same Dirichlet nodes and load quadrature degree as `vv`; the linear
system is solved by MUMPS's sparse Cholesky factorisation through PETSc.
"""

import argparse
import datetime
import gzip
import hashlib
import io
import json
import logging
import os
import platform
import sys
import time

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

import dolfinx
import dolfinx.fem.petsc
from dolfinx import cpp, fem, mesh as dmesh

# FFCx logs every JIT compilation at INFO on the root logger.
logging.disable(logging.INFO)

GMSH_TRIANGLE = 2
GMSH_TETRAHEDRON = 4


def read_msh22(path):
    """Nodes, tetrahedra, tagged triangles and physical names of an ASCII
    Gmsh MSH 2.2 file as `vv export` writes it. Returns (x [n,3] float64,
    tets [m,4] int64 zero-based, tris [k,3] int64, tri_tags [k] int32,
    names {name: (dim, tag)})."""
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    names = {}
    x = tets = None
    tris, tri_tags = [], []
    while i < len(lines):
        line = lines[i].strip()
        if line == "$MeshFormat":
            version = lines[i + 1].split()[0]
            if version != "2.2":
                raise SystemExit(f"{path}:{i + 2}: expected MSH 2.2, found {version}")
            i += 3
        elif line == "$PhysicalNames":
            count = int(lines[i + 1])
            for j in range(count):
                dim, tag, name = lines[i + 2 + j].split(maxsplit=2)
                names[name.strip('"')] = (int(dim), int(tag))
            i += count + 3
        elif line == "$Nodes":
            count = int(lines[i + 1])
            block = np.loadtxt(io.StringIO("\n".join(lines[i + 2:i + 2 + count])), ndmin=2)
            if not np.array_equal(block[:, 0], np.arange(1, count + 1)):
                raise SystemExit(f"{path}: nodes must be numbered 1..{count} in order")
            x = block[:, 1:4].copy()
            i += count + 3
        elif line == "$Elements":
            count = int(lines[i + 1])
            cells = []
            for j in range(count):
                fields = [int(v) for v in lines[i + 2 + j].split()]
                kind, ntags = fields[1], fields[2]
                nodes = fields[3 + ntags:]
                if kind == GMSH_TETRAHEDRON:
                    cells.append(nodes)
                elif kind == GMSH_TRIANGLE:
                    tris.append(nodes)
                    tri_tags.append(fields[3])
            tets = np.asarray(cells, dtype=np.int64) - 1
            i += count + 3
        else:
            i += 1
    if x is None or tets is None:
        raise SystemExit(f"{path}: no $Nodes or $Elements section")
    return (x, tets, np.asarray(tris, dtype=np.int64) - 1,
            np.asarray(tri_tags, dtype=np.int32), names)


def build_mesh(path):
    """The dolfinx mesh of a MSH 2.2 file and its facet tags."""
    x, tets, tris, tri_tags, names = read_msh22(path)
    domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.tetrahedron, 1))
    msh = dmesh.create_mesh(MPI.COMM_WORLD, tets, x, domain)
    fdim = msh.topology.dim - 1
    entities, values = cpp.io.distribute_entity_data(msh._mesh, fdim, tris, tri_tags)
    msh.topology.create_connectivity(fdim, msh.topology.dim)
    facets = dmesh.meshtags_from_entities(
        msh, fdim, cpp.graph.AdjacencyList_int32(entities), values.astype(np.int32))
    return msh, facets, names


def tag_number(tag, names, path):
    """A boundary tag as the case writes it (number or name) as a number."""
    if isinstance(tag, int):
        return tag
    if tag not in names or names[tag][0] != 2:
        raise SystemExit(f"{path}: no surface physical group named {tag!r}")
    return names[tag][1]


def lame_parameters(material):
    e, nu = material["youngs_modulus"], material["poissons_ratio"]
    return e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))


def epsilon(u):
    return ufl.sym(ufl.grad(u))


def sigma(u, lam, mu):
    return lam * ufl.tr(epsilon(u)) * ufl.Identity(3) + 2 * mu * epsilon(u)


def solve(V, a_form, l_form, bcs, timer):
    """Assembles and solves a(u, v) = L(v) with Dirichlet `bcs` by MUMPS
    Cholesky; records assembly and solve times in `timer`."""
    start = time.perf_counter()
    a = fem.form(a_form)
    L = fem.form(l_form)
    timer["setup_s"] += time.perf_counter() - start
    start = time.perf_counter()
    A = dolfinx.fem.petsc.assemble_matrix(a, bcs=bcs)
    A.assemble()
    b = dolfinx.fem.petsc.assemble_vector(L)
    dolfinx.fem.petsc.apply_lifting(b, [a], bcs=[bcs])
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    dolfinx.fem.petsc.set_bc(b, bcs)
    timer["assembly_s"] = time.perf_counter() - start
    start = time.perf_counter()
    A.setOption(PETSc.Mat.Option.SPD, True)
    ksp = PETSc.KSP().create(V.mesh.comm)
    ksp.setOperators(A)
    ksp.setType("preonly")
    ksp.getPC().setType("cholesky")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setFromOptions()
    uh = fem.Function(V)
    ksp.solve(b, uh.vector)
    uh.x.scatter_forward()
    timer["solve_s"] = time.perf_counter() - start
    r = b.duplicate()
    A.mult(uh.vector, r)
    r.axpy(-1.0, b)
    timer["relative_residual"] = r.norm() / b.norm()
    return uh


def nodal_table(uh):
    """(coordinates [n,3], displacement [n,3]) at the P1 nodes.

    The coordinates are the mesh geometry's, which are the mesh file's
    numbers unchanged; `tabulate_dof_coordinates` recomputes them through
    the coordinate map and may differ in the last bits."""
    V = uh.function_space
    msh = V.mesh
    n = V.dofmap.index_map.size_local
    x = np.empty((n, 3))
    dofs = V.dofmap.list.array.reshape(-1, 4)
    nodes = msh.geometry.dofmap.array.reshape(-1, 4)
    x[dofs] = msh.geometry.x[nodes]
    return x, uh.x.array.reshape(-1, 3)[:n]


def write_displacement(path, uh):
    x, u = nodal_table(uh)
    buf = io.StringIO()
    buf.write("x,y,z,ux,uy,uz\n")
    np.savetxt(buf, np.hstack([x, u]), fmt="%.17g", delimiter=",")
    # mtime 0: the same solution gives the same bytes.
    with open(path, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as f:
        f.write(buf.getvalue().encode())


def blas():
    """The BLAS this process loaded (Debian picks it by alternatives:
    reference BLAS unless OpenBLAS is installed), from its memory map."""
    with open("/proc/self/maps") as f:
        paths = {line.split()[-1] for line in f
                 if os.path.basename(line.split()[-1]).startswith(("libblas", "libopenblas"))}
    return ", ".join(sorted(paths)) or "unknown"


def versions():
    return {
        "blas": blas(),
        "dolfinx": dolfinx.__version__,
        "petsc": ".".join(str(v) for v in PETSc.Sys.getVersion()),
        "ufl": ufl.__version__,
        "ffcx": __import__("ffcx").__version__,
        "basix": __import__("basix").__version__,
        "python": platform.python_version(),
    }


def peak_rss_mib():
    """This process's peak resident set size (VmHWM) [MiB]."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    raise SystemExit("/proc/self/status has no VmHWM line")


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def arguments(description):
    p = argparse.ArgumentParser(description=description)
    p.add_argument("folder", help="outputs folder holding problem.json and meshes/ (from `vv export`)")
    p.add_argument("--level", help="solve only this level")
    p.add_argument("--bench", action="store_true",
                   help="time one level and print its timings as JSON; write nothing")
    return p.parse_args()


def main(description, solve_level,
         linear_solver="MUMPS sparse Cholesky through PETSc KSP preonly"):
    """Runs `solve_level(problem, level, path) -> (uh, scalars, units, timer)`
    (timer: setup_s, assembly_s, solve_s, total_s from the mesh file to the
    solution, relative_residual) over the problem's levels and writes the outputs (or, with --bench,
    prints one level's timings)."""
    args = arguments(description)
    wall = time.perf_counter()
    folder = args.folder
    with open(os.path.join(folder, "problem.json")) as f:
        problem = json.load(f)
    if problem.get("regions"):
        raise SystemExit(
            f"{folder}/problem.json: materials by region ([[region]]) are not "
            "implemented in these scripts; they solve one material"
        )
    levels = problem["levels"]
    if args.level is not None:
        levels = [l for l in levels if l["label"] == args.level]
        if not levels:
            raise SystemExit(f"{folder}/problem.json: no level {args.level!r}")
    out = []
    for level in levels:
        path = os.path.join(folder, level["mesh"])
        uh, scalars, units, timer = solve_level(problem, level, path)
        nodes = uh.function_space.dofmap.index_map.size_local
        dofs = 3 * nodes
        if args.bench:
            print(json.dumps({"label": level["label"], "dofs": dofs,
                              "peak_rss_mib": peak_rss_mib(), **timer}))
            continue
        name = "displacement-" + os.path.basename(level["mesh"])[:-len(".msh")] + ".csv.gz"
        write_displacement(os.path.join(folder, name), uh)
        out.append({
            "label": level["label"],
            "mesh": level["mesh"],
            "nodes": nodes,
            "cells": uh.function_space.mesh.topology.index_map(3).size_local,
            "dofs": dofs,
            "displacement": name,
            "scalars": scalars,
            "units": units,
            "timing": {k: timer[k] for k in ("setup_s", "assembly_s", "solve_s", "total_s")},
            "relative_residual": timer["relative_residual"],
        })
        print(f"{problem['case']} level {level['label']}: {dofs} dofs, "
              f"assembly {timer['assembly_s']:.3f} s, solve {timer['solve_s']:.3f} s", file=sys.stderr)
    if args.bench:
        return
    with open(os.path.join(folder, "results.json"), "w") as f:
        json.dump({"case": problem["case"], "levels": out}, f, indent=2)
        f.write("\n")
    date = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()
    command = " ".join(["/usr/bin/python3", os.path.relpath(sys.argv[0])] + sys.argv[1:])
    lines = [
        'code = "FEniCSx"',
        f'command = "{command}"',
        f'date = "{date}"',
        f"wall_time_s = {time.perf_counter() - wall:.3f}",
        'installed_with = "apt-get install -y python3-dolfinx libopenblas0-openmp (Debian 12)"',
        f'linear_solver = "{linear_solver}"',
        "",
        "[versions]",
    ] + [f'{k} = "{v}"' for k, v in versions().items()]
    for level in levels:
        path = os.path.join(folder, level["mesh"])
        lines += ["", "[[mesh]]", f'label = "{level["label"]}"', f'file = "{level["mesh"]}"',
                  f'sha256 = "{sha256(path)}"']
    with open(os.path.join(folder, "PROVENANCE.toml"), "w") as f:
        f.write("\n".join(lines) + "\n")
