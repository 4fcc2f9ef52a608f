"""Each curvature form in each back end (direct NumPy kernel, direct Numba kernel, FEniCSx UFL) against an
independent evaluation of the strain energy of a prescribed deformed shape.

The shape r(x, y) = (a x + s y, b y, c x^2 / 2 + d y^2 / 2 + e x y) is quadratic, hence in the element's
span: its nodal values (r, r_x, r_y) make every back end hold it exactly.  Here its derivatives are
written out, n = r_x x r_y, and kappa in the paper's three forms (exact [r_xx.n, r_yy.n, 2 r_xy.n] / |n|^3,
simplified / |n|, linear with n0 = e_z), eps_m = [(r_x.r_x - 1)/2, (r_y.r_y - 1)/2, r_x.r_y]; the energy
int 1/2 eps.A eps + 1/2 kappa.D kappa dA of a plain plate (A = Q h, D = Q h^3 / 12 by hand) is summed with
5 x 5 Gauss-Legendre points per element (NumPy's rule), as the back ends integrate.  The bending part alone
(A set to zero in the back end) is compared too: it is 1.5e-5 of the total here.
"""

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, PlateProblem
from tests.scene_data import piezo_plate
from verification.direct.model import System, build_model

E, NU, H = 70e9, 0.3, 1e-3  # piezo_plate's base layer
Q = E / (1 - NU**2) * np.array([[1, NU, 0], [NU, 1, 0], [0, 0, (1 - NU) / 2]])
SHAPE = dict(a=1.03, s=0.02, b=0.98, c=2.0, d=-1.5, e=0.8)
FORMS = ("exact", "simplified", "linear")


def derivatives(x, y, a, s, b, c, d, e):
    """r, r_x, r_y, r_xx, r_yy, r_xy of the shape at points (n,): each (n, 3)."""
    one, zero = np.ones_like(x), np.zeros_like(x)
    r = np.stack([a * x + s * y, b * y, c * x**2 / 2 + d * y**2 / 2 + e * x * y], -1)
    rx = np.stack([a * one, zero, c * x + e * y], -1)
    ry = np.stack([s * one, b * one, d * y + e * x], -1)
    rxx, ryy, rxy = (np.stack([zero, zero, v * one], -1) for v in (c, d, e))
    return r, rx, ry, rxx, ryy, rxy


def energy_by_hand(scene, form, bending_only=False):
    nx, ny = scene.mesh.nx, scene.mesh.ny
    l, w = scene.length / nx, scene.width / ny
    g, wg = np.polynomial.legendre.leggauss(5)
    g, wg = (g + 1) / 2, wg / 2
    total = 0.0
    for i in range(nx):
        for j in range(ny):
            X, Y = np.meshgrid(i * l + g * l, j * w + g * w, indexing="ij")
            _, rx, ry, rxx, ryy, rxy = derivatives(X.ravel(), Y.ravel(), **SHAPE)
            n = np.cross(rx, ry)
            nbar = np.linalg.norm(n, axis=-1)
            if form == "linear":
                kap = np.stack([rxx[:, 2], ryy[:, 2], 2 * rxy[:, 2]], -1)
            else:
                p = 3 if form == "exact" else 1
                kap = np.stack([np.sum(rxx * n, -1), np.sum(ryy * n, -1), 2 * np.sum(rxy * n, -1)], -1) / nbar[:, None] ** p
            eps = np.stack([(np.sum(rx * rx, -1) - 1) / 2, (np.sum(ry * ry, -1) - 1) / 2, np.sum(rx * ry, -1)], -1)
            dens = 0.5 * np.einsum("gi,ij,gj->g", kap, Q * H**3 / 12, kap)
            if not bending_only:
                dens += 0.5 * np.einsum("gi,ij,gj->g", eps, Q * H, eps)
            total += l * w * np.outer(wg, wg).ravel() @ dens
    return total


def nodal_values(xy):
    """(N, 9) r, r_x, r_y of the shape at the nodes."""
    r, rx, ry = derivatives(xy[:, 0], xy[:, 1], **SHAPE)[:3]
    return np.concatenate([r, rx, ry], axis=1)


def energy_in(backend, scene, form, bending_only=False):
    if backend in ("numpy", "numba"):
        model = build_model(scene, form=form)
        if bending_only:
            model.A[:] = 0.0
        return System(model, reduced=False).energy(nodal_values(model.mesh.nodes).ravel(), 0.0)
    problem = PlateProblem(scene, form=form)
    if bending_only:
        problem.data.A.x.array[:] = 0.0
    nv = problem.layout.n_vertices
    u = problem.initial()
    arr = u.getArray()
    arr[: 9 * nv] = nodal_values(problem.V9.tabulate_dof_coordinates()[:nv, :2]).ravel()
    u.setArray(arr)
    return problem.energy(u, 0.0)


KERNELS = ["numpy", "numba", *[b for b in BACKENDS if b != "direct"]]


@pytest.mark.parametrize("bending_only", [False, True], ids=["total", "bending"])
@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_energy_of_a_prescribed_shape(kernel, form, bending_only, monkeypatch):
    """Measured relative differences (total, bending part): direct kernels 1.8e-15, 3.3e-16; FEniCSx 1.6e-14,
    9.4e-15 (the forms differ from each other by 15-60 % in the bending part)."""
    if kernel in ("numpy", "numba"):
        monkeypatch.setenv("ANCF_KERNEL", kernel)
    scene = parse_scene(piezo_plate(patches=[], mesh={"nx": 3, "ny": 2}))
    ref = energy_by_hand(scene, form, bending_only)
    tol = {"numpy": (2e-14, 4e-15), "numba": (2e-14, 4e-15), "fenicsx": (2e-13, 1e-13)}[kernel][bending_only]
    assert energy_in(kernel, scene, form, bending_only) == pytest.approx(ref, rel=tol)


def test_the_three_forms_differ_on_this_shape():
    scene = parse_scene(piezo_plate(patches=[], mesh={"nx": 3, "ny": 2}))
    bend = {f: energy_by_hand(scene, f, True) for f in FORMS}
    assert min(abs(bend[f] / bend[g] - 1) for f in FORMS for g in FORMS if f < g) > 0.1
