"""FEniCSx reference for the `lame-cylinder` case: a thick tube under internal
pressure p in plane strain, on the meshes `vv export` wrote.

Conditions, as `vv` imposes them (vv/src/verification/lame.rs): u_z = 0 on
the `bottom` and `top` faces, u_x = 0 on the nodes with |x| <= 1e-9 b,
u_y = 0 on those with |y| <= 1e-9 b, traction -p n on `inner`, `outer` free.

Scalars, defined as in `vv`: the mean of u.e_r over the nodes of the inner
wall, the mean over the same nodes of e_t.sigma e_t with sigma the
volume-weighted average of the (constant) stresses of the cells around the
node, and the L2 and H1 errors against Lame's plane-strain solution.

    /usr/bin/python3 reference/fenicsx/lame_cylinder.py reference/fenicsx/lame-cylinder
"""

import time

import numpy as np
import ufl
from dolfinx import fem

import common


def exact_displacement(lame, material):
    """Lame's u(x) as a UFL expression of the spatial coordinate."""
    a, b, p = lame["inner_radius"], lame["outer_radius"], lame["pressure"]
    e, nu = material["youngs_modulus"], material["poissons_ratio"]
    c = (1 + nu) * p * a * a / (e * (b * b - a * a))

    def u(x):
        r = ufl.sqrt(x[0] ** 2 + x[1] ** 2)
        ur = c * ((1 - 2 * nu) * r + b * b / r)
        return ufl.as_vector([ur * x[0] / r, ur * x[1] / r, 0.0])
    return u


def solve_level(problem, level, path):
    timer = {"setup_s": 0.0}
    start = time.perf_counter()
    msh, facets, names = common.build_mesh(path)
    lame, material = problem["lame"], problem["material"]
    lam, mu = common.lame_parameters(material)
    V = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    fdim = msh.topology.dim - 1
    b_out = lame["outer_radius"]
    bcs = []
    for end in ("bottom", "top"):
        tag = common.tag_number(end, names, path)
        dofs = fem.locate_dofs_topological(V.sub(2), fdim, facets.find(tag))
        bcs.append(fem.dirichletbc(np.float64(0.0), dofs, V.sub(2)))
    on_plane = 1e-9 * b_out
    for component in (0, 1):
        Vc, _ = V.sub(component).collapse()
        dofs = fem.locate_dofs_geometrical(
            (V.sub(component), Vc), lambda x, c=component: np.abs(x[c]) <= on_plane)
        zero = fem.Function(Vc)
        bcs.append(fem.dirichletbc(zero, dofs, V.sub(component)))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    n = ufl.FacetNormal(msh)
    ds = ufl.Measure("ds", domain=msh, subdomain_data=facets)
    inner = common.tag_number("inner", names, path)
    a_form = ufl.inner(common.sigma(u, lam, mu), common.epsilon(v)) * ufl.dx
    l_form = ufl.dot(-lame["pressure"] * n, v) * ds(inner)
    timer["setup_s"] = time.perf_counter() - start
    uh = common.solve(V, a_form, l_form, bcs, timer)
    timer["total_s"] = time.perf_counter() - start
    return uh, *measure(uh, problem, msh, lam, mu), timer


def measure(uh, problem, msh, lam, mu):
    lame = problem["lame"]
    a = lame["inner_radius"]
    x, u = common.nodal_table(uh)
    r = np.hypot(x[:, 0], x[:, 1])
    inner = np.abs(r - a) <= 1e-9 * a
    e_r = np.stack([x[:, 0] / r, x[:, 1] / r], axis=1)
    e_t = np.stack([-x[:, 1] / r, x[:, 0] / r], axis=1)
    radial = np.mean(np.sum(u[inner, :2] * e_r[inner], axis=1))
    # Cell stresses (constant for P1), averaged at the nodes by volume.
    cells = uh.function_space.dofmap.list.array.reshape(-1, 4)
    xc = x[cells]
    jac = np.stack([xc[:, 1] - xc[:, 0], xc[:, 2] - xc[:, 0], xc[:, 3] - xc[:, 0]], axis=1)
    volume = np.abs(np.linalg.det(jac)) / 6.0
    # Rows of jac are the edges e_k = x_k - x_0; u_k - u_0 = G e_k with
    # G_ij = du_i/dx_j, so du = jac G^T and G^T = jac^-1 du.
    du = np.stack([u[cells[:, k]] - u[cells[:, 0]] for k in (1, 2, 3)], axis=1)
    grads = np.linalg.solve(jac, du).transpose(0, 2, 1)
    strain = 0.5 * (grads + grads.transpose(0, 2, 1))
    trace = np.trace(strain, axis1=1, axis2=2)
    stress = lam * trace[:, None, None] * np.eye(3) + 2 * mu * strain
    total = np.zeros((len(x), 3, 3))
    weight = np.zeros(len(x))
    for k in range(4):
        np.add.at(total, cells[:, k], stress * volume[:, None, None])
        np.add.at(weight, cells[:, k], volume)
    s = total[inner, :2, :2] / weight[inner, None, None]
    hoop = np.mean(np.einsum("ni,nij,nj->n", e_t[inner], s, e_t[inner]))
    u_exact = exact_displacement(lame, problem["material"])(ufl.SpatialCoordinate(msh))
    degree = problem["solver"]["error_quadrature"]
    dx = ufl.dx(metadata={"quadrature_degree": degree})
    err = uh - u_exact
    l2 = np.sqrt(fem.assemble_scalar(fem.form(ufl.inner(err, err) * dx)))
    h1 = np.sqrt(fem.assemble_scalar(fem.form(ufl.inner(ufl.grad(err), ufl.grad(err)) * dx)))
    scalars = {
        "inner_radial_displacement": float(radial),
        "inner_hoop_stress": float(hoop),
        "error.L2": float(l2),
        "error.H1": float(h1),
    }
    units = {"inner_radial_displacement": "m", "inner_hoop_stress": "Pa",
             "error.L2": "m", "error.H1": "1"}
    return scalars, units


if __name__ == "__main__":
    common.main(__doc__.splitlines()[0], solve_level)
