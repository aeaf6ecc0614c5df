"""FEniCSx reference for the `hertz-contact` case: the paraboloid-tipped
quarter block pressed on a rigid flat, on the graded meshes `vv export`
wrote, with the contact as a penalty term of the weak form.

Conditions, as `vv` imposes them (vv/src/verification/contact/hertz.rs):
u_x = 0 on `x0`, u_y = 0 on `y0`, u = (0, 0, -d) on `z1`; on the tip
surface `z0` the rigid plane z = 0 pushes back with the penalty pressure
eps_N <-(z + u_z)>_+, written in UFL as a conditional and integrated with
a degree-2 facet rule (the consistent penalty; `vv` lumps it at the nodes,
so the two are different discretisations of the same penalised problem).
Newton's method (dolfinx NewtonSolver, MUMPS LU) on the exact Gateaux
derivative of the conditional: a semi-smooth Newton iteration, as in `vv`.

Scalars, defined as in `vv`: the total force F (four times the quarter's
assembled penalty force), the contact radius from the second moment
a^2 = (5/2) sum f_i r_i^2 / sum f_i of the nodal penalty forces
f_i = int p N_i ds, the tip pressure f_tip / int N_tip ds, and the approach
u_z(0) - u_z(0, 0, z*).

    /usr/bin/python3 reference/fenicsx/hertz_contact.py reference/fenicsx/hertz-contact
"""

import time

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

import dolfinx.fem.petsc
import dolfinx.nls.petsc
from dolfinx import fem, geometry

import common


def solve_level(problem, level, path):
    timer = {"setup_s": 0.0}
    start = time.perf_counter()
    msh, facets, names = common.build_mesh(path)
    hertz, material = problem["hertz"], problem["material"]
    lam, mu = common.lame_parameters(material)
    V = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    fdim = msh.topology.dim - 1
    bcs = []

    def fix(name, component, value):
        dofs = fem.locate_dofs_topological(
            V.sub(component), fdim, facets.find(common.tag_number(name, names, path)))
        bcs.append(fem.dirichletbc(np.float64(value), dofs, V.sub(component)))

    fix("x0", 0, 0.0)
    fix("y0", 1, 0.0)
    for component, value in ((0, 0.0), (1, 0.0), (2, -hertz["indentation"])):
        fix("z1", component, value)
    u = fem.Function(V)
    v = ufl.TestFunction(V)
    x = ufl.SpatialCoordinate(msh)
    gap = x[2] + u[2]
    pressure = hertz["penalty"] * ufl.conditional(ufl.lt(gap, 0.0), -gap, 0.0)
    tip = common.tag_number("z0", names, path)
    ds = ufl.Measure("ds", domain=msh, subdomain_data=facets,
                     metadata={"quadrature_degree": 2})
    residual = (ufl.inner(common.sigma(u, lam, mu), common.epsilon(v)) * ufl.dx
                - pressure * v[2] * ds(tip))
    nonlinear = dolfinx.fem.petsc.NonlinearProblem(residual, u, bcs)
    newton = dolfinx.nls.petsc.NewtonSolver(MPI.COMM_WORLD, nonlinear)
    newton.convergence_criterion = "residual"
    newton.rtol = 1e-10
    newton.atol = 1e-12
    newton.max_it = 50
    newton.error_on_nonconvergence = False
    ksp = newton.krylov_solver
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    timer["setup_s"] = time.perf_counter() - start
    solve_start = time.perf_counter()
    iterations, converged = newton.solve(u)
    if not converged:
        raise SystemExit(f"{path}: Newton did not converge in {iterations} iterations")
    u.x.scatter_forward()
    timer["assembly_s"] = 0.0
    timer["solve_s"] = time.perf_counter() - solve_start
    timer["newton_iterations"] = iterations
    # The final residual, relative to the reaction scale.
    r = fem.petsc.assemble_vector(fem.form(residual))
    fem.petsc.set_bc(r, bcs, x0=u.vector, scale=-1.0)
    force = fem.petsc.assemble_vector(fem.form(pressure * v[2] * ds(tip)))
    timer["relative_residual"] = r.norm() / force.norm()
    timer["total_s"] = time.perf_counter() - start
    return u, *measure(u, problem, msh, v, ds(tip), pressure), timer


def measure(u, problem, msh, v, ds_tip, pressure):
    x, disp = common.nodal_table(u)
    f = fem.petsc.assemble_vector(fem.form(pressure * v[2] * ds_tip)).array.reshape(-1, 3)[:, 2]
    area = fem.petsc.assemble_vector(fem.form(v[2] * ds_tip)).array.reshape(-1, 3)[:, 2]
    n = len(x)
    f, area = f[:n], area[:n]
    r2 = x[:, 0] ** 2 + x[:, 1] ** 2
    tip = np.flatnonzero(np.all(x == 0.0, axis=1))
    if len(tip) != 1:
        raise SystemExit("the tip node (0, 0, 0) is not a node of the mesh")
    depth = problem["hertz"]["probe_depth"]
    tree = geometry.BoundingBoxTree(msh, msh.topology.dim)
    point = np.array([[0.0, 0.0, depth]])
    cells = geometry.compute_colliding_cells(msh, geometry.compute_collisions(tree, point), point)
    below = u.eval(point, cells.links(0)[:1])[2]
    scalars = {
        "force": float(4.0 * f.sum()),
        "contact_radius": float(np.sqrt(2.5 * np.dot(f, r2) / f.sum())),
        "peak_pressure": float(f[tip[0]] / area[tip[0]]),
        "approach": float(disp[tip[0], 2] - below),
    }
    units = {"force": "N", "contact_radius": "m", "peak_pressure": "Pa", "approach": "m"}
    return scalars, units


if __name__ == "__main__":
    common.main(__doc__.splitlines()[0], solve_level,
                linear_solver="dolfinx NewtonSolver, MUMPS sparse LU through PETSc KSP preonly")
