"""FEniCSx reference for the `linear-elastic-mms` cases: P1 linear elasticity
against the case's manufactured displacement, on the meshes `vv export`
wrote.

The case's expressions (`problem.json`, in vv's syntax: + - * / ^, sin cos
tan exp ln log sqrt sinh cosh tanh atan pow, x y z pi e and the case's named
constants) are evaluated twice: as UFL, for the body force -div sigma(u)
and the traction sigma(u) n that UFL differentiates itself, and as NumPy,
for the nodal Dirichlet values. Both use the case's load quadrature degree,
so the two codes integrate the same loads with rules of the same degree
(not the same points: FFCx's rules are not Grundmann-Moller's).

Scalars: the L2 and H1 errors (quadrature degree of the case) and the
strain energy 1/2 a(u_h, u_h).

    /usr/bin/python3 reference/fenicsx/linear_elastic_mms.py reference/fenicsx/mms-linear-elastic
"""

import math
import time

import numpy as np
import ufl
from dolfinx import fem

import common

UFL_FUNCTIONS = {
    "sin": ufl.sin, "cos": ufl.cos, "tan": ufl.tan, "exp": ufl.exp,
    "ln": ufl.ln, "log": ufl.ln, "sqrt": ufl.sqrt, "sinh": ufl.sinh,
    "cosh": ufl.cosh, "tanh": ufl.tanh, "atan": ufl.atan,
    "pow": lambda a, b: a ** b,
}
NUMPY_FUNCTIONS = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp,
    "ln": np.log, "log": np.log, "sqrt": np.sqrt, "sinh": np.sinh,
    "cosh": np.cosh, "tanh": np.tanh, "atan": np.arctan,
    "pow": lambda a, b: a ** b,
}


def field(manufactured, functions, x):
    """The three components of the manufactured displacement as expressions
    of the coordinates `x` (UFL or NumPy, by `functions`)."""
    names = dict(functions, pi=math.pi, e=math.e, x=x[0], y=x[1], z=x[2])
    names.update(manufactured["constants"])
    # vv's '^' is Python's '**', with the same precedence against unary
    # minus (-x^2 = -(x^2)) and the same right associativity.
    return [eval(manufactured[c].replace("^", "**"), {"__builtins__": {}}, names)
            for c in ("ux", "uy", "uz")]


def solve_level(problem, level, path):
    timer = {"setup_s": 0.0}
    start = time.perf_counter()
    msh, facets, names = common.build_mesh(path)
    lam, mu = common.lame_parameters(problem["material"])
    manufactured = problem["manufactured"]
    q = problem["solver"]["load_quadrature"]
    V = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    fdim = msh.topology.dim - 1
    x = ufl.SpatialCoordinate(msh)
    u_exact = ufl.as_vector(field(manufactured, UFL_FUNCTIONS, x))
    bcs = []
    ds = ufl.Measure("ds", domain=msh, subdomain_data=facets, metadata={"quadrature_degree": q})
    dx = ufl.dx(metadata={"quadrature_degree": q})
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    stress = common.sigma(u_exact, lam, mu)
    l_form = ufl.dot(-ufl.div(stress), v) * dx
    n = ufl.FacetNormal(msh)
    for boundary in problem["boundary"]:
        tags = [common.tag_number(t, names, path) for t in boundary["tags"]]
        if boundary["condition"] == "dirichlet":
            marked = np.unique(np.concatenate([facets.find(t) for t in tags]))
            for c in boundary["components"]:
                Vc, _ = V.sub(c).collapse()
                dofs = fem.locate_dofs_topological((V.sub(c), Vc), fdim, marked)
                g = fem.Function(Vc)
                g.interpolate(lambda p, c=c: field(manufactured, NUMPY_FUNCTIONS, p)[c]
                              + np.zeros(p.shape[1]))
                bcs.append(fem.dirichletbc(g, dofs, V.sub(c)))
        else:
            for t in tags:
                l_form += ufl.dot(ufl.dot(stress, n), v) * ds(t)
    a_form = ufl.inner(common.sigma(u, lam, mu), common.epsilon(v)) * ufl.dx
    timer["setup_s"] = time.perf_counter() - start
    uh = common.solve(V, a_form, l_form, bcs, timer)
    timer["total_s"] = time.perf_counter() - start

    degree = problem["solver"]["error_quadrature"]
    dq = ufl.dx(metadata={"quadrature_degree": degree})
    err = uh - u_exact
    scalars = {
        "error.L2": float(np.sqrt(fem.assemble_scalar(fem.form(ufl.inner(err, err) * dq)))),
        "error.H1": float(np.sqrt(fem.assemble_scalar(
            fem.form(ufl.inner(ufl.grad(err), ufl.grad(err)) * dq)))),
        "strain_energy": float(fem.assemble_scalar(fem.form(
            0.5 * ufl.inner(common.sigma(uh, lam, mu), common.epsilon(uh)) * ufl.dx))),
    }
    units = {"error.L2": "m", "error.H1": "1", "strain_energy": "J"}
    return uh, scalars, units, timer


if __name__ == "__main__":
    common.main(__doc__.splitlines()[0], solve_level)
