"""The weak-form extension point: a user's term of the total potential, linearised by UFL.

    Pi_total(u) = Pi(u) + Pi_extra(u),     Pi_extra = f(ctx)  (a UFL form, an integrand times ctx.dA)

The residual and tangent gain

    R_extra(v) = d/ds Pi_extra(u + s v) at s = 0,      K_extra(w, v) = d/ds R_extra(u + s w; v) at s = 0

(``ufl.derivative``), so any differentiable expression of the position field works: an elastic foundation
1/2 k w^2, a thermal membrane strain, a custom load -F.r.  ``ctx`` (:class:`EnergyContext`) names the fields in
the notation of the paper; :meth:`EnergyContext.constant` makes a named number that
``Simulation.set("extra.NAME", value)`` changes without compiling again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import ufl
from dolfinx import fem

from formulation.fenicsx import ufl_plate as up


@dataclass
class EnergyContext:
    """What an extra-energy function sees.

    r         the position field r(X) in R^3 (reference state r = X): r = X + displacement
    r_x, r_y  its derivatives along the reference axes x, y (the ANCF slopes)
    X         the reference coordinates (x, y) on the plate (UFL SpatialCoordinate)
    u         the displacement r - (x, y, 0); u[2] is the deflection w
    phi       the sensor voltages per cell slot (() without sensor layers)
    dA        the plate's measure (the n x n Gauss rule of the potential; reference area)
    scene     the Scene (formulation.physics.scene)
    mesh      the dolfinx mesh
    """

    r: object
    r_x: object
    r_y: object
    X: object
    u: object
    phi: object
    dA: object
    scene: object
    mesh: object
    constants: dict = field(default_factory=dict)

    def constant(self, name, value):
        """A named real number in the form (a dolfinx Constant): ``Simulation.set("extra." + name, v)`` changes it."""
        if name not in self.constants:
            self.constants[name] = fem.Constant(self.mesh, float(value))
        return self.constants[name]


def context(problem):
    """The EnergyContext of a PlateProblem's unknown field."""
    r, phi = up.position(problem.u)
    X = ufl.SpatialCoordinate(problem.dmesh)
    u = r - ufl.as_vector([X[0], X[1], 0.0])
    return EnergyContext(r=r, r_x=r.dx(0), r_y=r.dx(1), X=X, u=u, phi=phi,
                         dA=up.gauss_measure(problem.dmesh, problem.n_gauss), scene=problem.scene, mesh=problem.dmesh)


class ExtraEnergy:
    """Pi_extra = f(ctx) and its first and second variations (see the module docstring)."""

    def __init__(self, problem, f):
        self.ctx = context(problem)
        energy = f(self.ctx)
        if not isinstance(energy, ufl.Form) or energy.arguments():
            raise TypeError(f"extra_energy: must return a UFL functional (an expression times ctx.dA), got {type(energy).__name__}")
        V = problem.V
        self.energy = energy
        # R_extra(v) = d/ds Pi_extra(u + s v) at s = 0
        self.residual = ufl.derivative(energy, problem.u, ufl.TestFunction(V))
        # K_extra(w, v) = d/ds R_extra(u + s w; v) at s = 0
        self.tangent = ufl.derivative(self.residual, problem.u, ufl.TrialFunction(V))

    @property
    def constants(self):
        return self.ctx.constants
