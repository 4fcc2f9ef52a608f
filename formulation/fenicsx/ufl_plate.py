"""The ANCF (Adini) piezo-laminated plate in UFL: element, kinematics, total potential.

Element.  The 12-DOF Adini rectangle of formulation.physics.shape on the reference square, as one custom
basix element: per vertex (basix order (0,0),(1,0),(0,1),(1,1)) the DOFs value, d/dxi, d/deta.
It is *discontinuous* (every cell has its own 12 coefficients per component, blocked 3 times for
r in R^3): dolfinx holds the element-local coordinates q_e, and the physical vertex coordinates
q = [r, r_x, r_y per vertex] (a dolfinx vertex space) map onto them by the paper's Boolean assembly
with slope scaling (eqs. 49-53), read from each cell's edge vectors e1, e2,

    q_e = P_e q,   (d/dxi, d/deta DOFs) = (e1 . grad r, e2 . grad r) = (l r_x, w r_y) for xi along +x,

which is exact on graded meshes too, where shared reference-scaled slopes would not be.  The
mapping P lives in formulation/fenicsx/dofs.py; here the cell is just the Adini element.  Why one
discontinuous element and not value / d/dxi / d/deta sub-elements: FFCx generates code per
(argument component, derivative) pair, and the split element's tangent of the exact curvature
became 4.3 MB of C that gcc -O2 had not compiled after 14 CPU minutes; this one is 0.7 MB and
compiles in 15-30 s (verification/bench/compile.py measures it).

A DG0 field with one value per sensor slot holds the sensor voltages (one per element electrode;
P ties a patch electrode's cells to one unknown).

Potential (per unit reference area, DIGEST secs. 3-6; the direct back end, verification/direct/, computes
the same potential with its own code):

    Pi = int [ psi(eps_m, kappa; lam, phi) + lam^2 w_act - 1/2 sum_j (perm/h)_j phi_j^2 ] dA - lam F.q

The point loads F.q are added to the assembled vectors (UFL has no point measure on quads).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem

from formulation.fenicsx import fem_compat as fc
from formulation.physics import shape
from formulation.physics.scene import CURVATURE_FORMS

#: basix quadrilateral vertex v = (0,0),(1,0),(0,1),(1,1) is paper node BASIX_TO_PAPER[v] + 1
BASIX_TO_PAPER = (0, 1, 3, 2)
#: reference vertex coordinates in basix order
BASIX_VERTICES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])


# --------------------------------------------------------------------------- element
def adini_wcoeffs():
    """The 12 reference Adini functions (l = w = 1) in basix's orthonormal Q3 polyset, in local DOF
    order 3 v + kind (v basix vertex, kind 0 value, 1 d/dxi, 2 d/deta); rows orthonormalised."""
    pts, wts = fc.quadrature(8)  # exact for products of Q3 functions
    polys = fc.tabulate_legendre(3, pts)  # (16, npts), orthonormal on the reference square
    ref = shape.reference_basis(pts[:, 0], pts[:, 1])  # (npts, 12) in paper order S1..S12
    funcs = ref[:, [3 * node + kind for node in BASIX_TO_PAPER for kind in range(3)]].T  # (12, npts)
    q, _ = np.linalg.qr(((funcs * wts) @ polys.T).T)
    return q.T


def adini_element():
    """Scalar discontinuous custom element: DOF 3 v + k = (value, d/dxi, d/deta)_k at basix vertex v.

    Discontinuous elements take interior DOFs only, so the 4 vertex points sit on the cell interior
    entity.  The span P3 + {xi^3 eta, xi eta^3} contains Q1 (complete degree 1) and lies in Q3 (degree 3).
    """
    M = np.zeros((12, 1, 4, 3))  # (dof, value, point, derivative: value, d/dxi, d/deta)
    for v in range(4):
        for kind in range(3):
            M[3 * v + kind, 0, v, kind] = 1.0
    none_x, none_m = np.zeros((0, 2)), np.zeros((0, 1, 0, 3))
    x = [[none_x] * 4, [none_x] * 4, [BASIX_VERTICES]]
    Ms = [[none_m] * 4, [none_m] * 4, [M]]
    return fc.custom_element(adini_wcoeffs(), x, Ms, 1, 1, 3, discontinuous=True)


def plate_element(slots):
    """Mixed element [r in R^3 (Adini, cellwise), sensor voltages (DG0, one per slot)]."""
    return fc.mixed_element([fc.blocked_element(adini_element(), 3), fc.standard_element("DG", 0, (slots,))])


# --------------------------------------------------------------------------- coefficients
@dataclass
class PlateData:
    """Per-cell data (DG0) and the load factor: every scene-dependent number of the form.

    Filled from formulation.physics.section_data per cell, so one compiled form serves every scene.
    """

    A: object  # (3, 3) membrane stiffness
    B: object  # (3, 3) membrane-bending coupling
    D: object  # (3, 3) bending stiffness
    n_act: object  # (3,) actuator membrane resultant at full load
    m_act: object  # (3,) actuator moment resultant at full load
    w_act: object  # actuator electric energy density at full load
    cs: object  # (slots,) sign * e31 of each sensor layer
    zs: object  # (slots,) sensor mid-height
    ks: object  # (slots,) sensor permittivity / thickness
    lam: object  # load factor (Constant)

    #: name -> value shape of the DG0 functions
    SHAPES = {"A": (3, 3), "B": (3, 3), "D": (3, 3), "n_act": (3,), "m_act": (3,), "w_act": (), "cs": None,
              "zs": None, "ks": None}

    def functions(self):
        return {k: getattr(self, k) for k in self.SHAPES}


def plate_data(mesh, slots):
    """Zero-initialised DG0 functions (scalar, vector, 3x3, per sensor slot) and the load factor."""
    shapes = {k: (s if s is not None else (slots,)) for k, s in PlateData.SHAPES.items()}
    spaces = {s: fc.function_space(mesh, fc.standard_element("DG", 0, s)) for s in set(shapes.values())}
    funcs = {k: fem.Function(spaces[s], name=k) for k, s in shapes.items()}
    return PlateData(lam=fem.Constant(mesh, 0.0), **funcs)


# --------------------------------------------------------------------------- kinematics
def position(u):
    """Position field r (R^3) and the sensor voltages phi (slots) from the mixed unknown."""
    # u = (r, phi): r = sum_a S_a q_a on each cell (Adini), phi_j constant per cell
    r, phi = ufl.split(u)
    return r, phi


def epsilon_m(r):
    """Green-Lagrange membrane strain, Voigt with engineering shear (DIGEST sec. 5)."""
    rx, ry = r.dx(0), r.dx(1)
    # eps_m = [ (r_x.r_x - 1)/2, (r_y.r_y - 1)/2, r_x.r_y ]
    return ufl.as_vector([(ufl.dot(rx, rx) - 1.0) / 2.0, (ufl.dot(ry, ry) - 1.0) / 2.0, ufl.dot(rx, ry)])


def kappa(r, form, n0):
    """Curvature vector in one of the three forms (paper eqs. 29-31); n0 = undeformed unit normal."""
    rx, ry = r.dx(0), r.dx(1)
    rxx, ryy, rxy = r.dx(0).dx(0), r.dx(1).dx(1), r.dx(0).dx(1)
    if form == "linear":
        # kappa = [ n0.r_xx, n0.r_yy, 2 n0.r_xy ]      (eq. 31, projected on n0: linear in q)
        return ufl.as_vector([ufl.dot(n0, rxx), ufl.dot(n0, ryy), 2.0 * ufl.dot(n0, rxy)])
    # n = r_x x r_y,  nbar = |n|
    n = ufl.cross(rx, ry)
    nbar = ufl.sqrt(ufl.dot(n, n))
    # exact: p = 3 (eq. 29); simplified: p = 1 (eq. 30)
    p = {"exact": 3, "simplified": 1}[form]
    # kappa = [ r_xx.n, r_yy.n, 2 r_xy.n ] / nbar^p
    return ufl.as_vector([ufl.dot(rxx, n), ufl.dot(ryy, n), 2.0 * ufl.dot(rxy, n)]) / nbar**p


def psi(eps, kap, A, B, D, n_e, m_e):
    """Mechanical + piezo-coupling enthalpy per unit area (formulation.physics.section_data gives the data)."""
    # psi = 1/2 eps.A eps - eps.B kappa + 1/2 kappa.D kappa - eps.N_E + kappa.M_E
    return (0.5 * ufl.dot(eps, A * eps) - ufl.dot(eps, B * kap) + 0.5 * ufl.dot(kap, D * kap)
            - ufl.dot(eps, n_e) + ufl.dot(kap, m_e))


def piezo_resultants(data, phi, slots):
    """Membrane force and moment of all piezo layers: actuators ramped by lam, sensors at phi."""
    m = ufl.as_vector([1.0, 1.0, 0.0])  # e31 = e32 coupling picks eps_xx + eps_yy
    lam = data.lam
    # N_E = lam n_act + sum_j cs_j phi_j m,   cs_j = sign e31_j  (E3 = sign phi / h)
    n_e = lam * data.n_act + sum(data.cs[j] * phi[j] for j in range(slots)) * m
    # M_E = lam m_act + sum_j cs_j z_j phi_j m
    m_e = lam * data.m_act + sum(data.cs[j] * data.zs[j] * phi[j] for j in range(slots)) * m
    return n_e, m_e


def electric_energy(data, phi, slots):
    """Pure electric part of the enthalpy per unit area (actuators at lam V, sensors at phi)."""
    # w_el = lam^2 w_act - 1/2 sum_j (perm/h)_j phi_j^2,  w_act = -1/2 sum_act perm V^2 / h
    return data.lam**2 * data.w_act - 0.5 * sum(data.ks[j] * phi[j] ** 2 for j in range(slots))


def gauss_measure(mesh, n):
    """dx with the n x n Gauss-Legendre rule of the direct back end (basix: degree 2n-1 -> n points)."""
    return ufl.dx(domain=mesh, metadata={"quadrature_degree": 2 * n - 1, "quadrature_rule": "default"})


def internal_potential(u, data, form, n, slots):
    """Pi without the point loads: int [psi + w_el] dA over the reference plate."""
    if form not in CURVATURE_FORMS:
        raise ValueError(f"curvature: unknown form {form!r} (one of {', '.join(CURVATURE_FORMS)})")
    r, phi = position(u)
    n0 = ufl.as_vector([0.0, 0.0, 1.0])  # undeformed normal of the flat plate
    eps, kap = epsilon_m(r), kappa(r, form, n0)
    n_e, m_e = piezo_resultants(data, phi, slots)
    # Pi_int = int [ psi(eps_m, kappa) + lam^2 w_act - 1/2 sum_j (perm/h)_j phi_j^2 ] dA   (n x n Gauss points)
    integrand = psi(eps, kap, data.A, data.B, data.D, n_e, m_e) + electric_energy(data, phi, slots)
    return integrand * gauss_measure(u.function_space.mesh, n)


def residual_and_tangent(Pi, u):
    """R = dPi/du (UFL Gateaux derivative) and K = dR/du."""
    V = u.function_space
    # R(v) = d/ds Pi(u + s v) at s = 0
    R = ufl.derivative(Pi, u, ufl.TestFunction(V))
    # K(du, v) = d/ds R(u + s du; v) at s = 0
    K = ufl.derivative(R, u, ufl.TrialFunction(V))
    return R, K


def mass_form(V, rho_A, n):
    """M(du, v) = int rho_A du_r . v_r dA: the constant ANCF mass (verification.direct.model.element_mass).

    rho_A = sum_k rho_k h_k per cell (DG0), no rotary inertia (paper eq. 19); the sensor voltages
    have no inertia (their rows are zero).  Same n x n Gauss rule as the potential (exact: Q3 x Q3).
    """
    r_du, _ = ufl.split(ufl.TrialFunction(V))
    r_v, _ = ufl.split(ufl.TestFunction(V))
    # M(du, v) = int rho_A (sum_a S_a du_a) . (sum_b S_b v_b) dA
    return rho_A * ufl.dot(r_du, r_v) * gauss_measure(V.mesh, n)
