"""Equivalent-single-layer laminate constants (DIGEST secs. 3-4): pure functions of the stack.

The reference surface is the mid-plane of the base layer (z = 0).  Layers above it ("top")
stack outward from z = h_p/2, layers below it ("bottom") outward from z = -h_p/2.  With the
strain at height z, eps(z) = eps_m - z kappa (paper eq. 25), the elastic energy per unit area is

    psi_el = 1/2 eps_m.A eps_m - eps_m.B kappa + 1/2 kappa.D kappa,
    (A, B, D) = sum_k C_k int_k (1, z, z^2) dz.

The paper drops B; it is kept here (it vanishes for stacks symmetric in stiffness).
Piezo layers couple through e31 (= e32) only, in Voigt form e31 * m with m = [1, 1, 0].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Voigt vector picking eps_xx + eps_yy (the e31 = e32 coupling)
M_VOIGT = np.array([1.0, 1.0, 0.0])


def plane_stress_stiffness(youngs_modulus, poisson_ratio):
    """c^E of paper eq. (10): plane-stress stiffness in Voigt form, engineering shear."""
    E, nu = youngs_modulus, poisson_ratio
    return E / (1.0 - nu**2) * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])


def thickness_moments(z0, z1):
    """int_{z0}^{z1} (1, z, z^2) dz."""
    return z1 - z0, (z1**2 - z0**2) / 2.0, (z1**3 - z0**3) / 3.0


@dataclass(frozen=True)
class PlacedLayer:
    """A layer with its position in the stack and its material data."""

    name: str  # e.g. "base", "skins/top/0"
    role: str  # "base" | "passive" | "actuator" | "sensor"
    z0: float
    z1: float
    youngs_modulus: float
    poisson_ratio: float
    density: float | None
    e31: float = 0.0
    permittivity: float = 0.0
    voltage: float = 0.0  # prescribed, actuators only
    electrode: str = "element"  # sensors only
    patch: str = ""
    history: str = "constant"  # actuators: name of the voltage's time history

    @property
    def thickness(self):
        return self.z1 - self.z0

    @property
    def z_mid(self):
        return 0.5 * (self.z0 + self.z1)


def place_layers(base, top=(), bottom=()):
    """Stack layers: base centred on z = 0, ``top`` outward upward, ``bottom`` outward downward.

    Each argument item is a dict of PlacedLayer fields without z0/z1 plus ``thickness``.
    """
    placed = []
    hb = base["thickness"]
    placed.append(_place(base, -hb / 2.0, hb / 2.0))
    z = hb / 2.0
    for lay in top:
        placed.append(_place(lay, z, z + lay["thickness"]))
        z += lay["thickness"]
    z = -hb / 2.0
    for lay in bottom:
        placed.append(_place(lay, z - lay["thickness"], z))
        z -= lay["thickness"]
    return tuple(placed)


def _place(lay, z0, z1):
    data = {k: v for k, v in lay.items() if k != "thickness"}
    return PlacedLayer(z0=z0, z1=z1, **data)


@dataclass(frozen=True)
class Section:
    """Constants of one layer stack: A, B, D, mass per area, and its piezo layers."""

    layers: tuple
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    D: np.ndarray = field(repr=False)
    mass_per_area: float | None

    @property
    def actuators(self):
        return tuple(lay for lay in self.layers if lay.role == "actuator")

    @property
    def sensors(self):
        return tuple(lay for lay in self.layers if lay.role == "sensor")

    @property
    def is_plain(self):
        """A single elastic layer: no piezo terms."""
        return len(self.layers) == 1


def laminate_abd(layers):
    """A, B, D of placed layers (each contributing C_k int (1, z, z^2) dz)."""
    A, B, D = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))
    for lay in layers:
        c = plane_stress_stiffness(lay.youngs_modulus, lay.poisson_ratio)
        i0, i1, i2 = thickness_moments(lay.z0, lay.z1)
        A += c * i0
        B += c * i1
        D += c * i2
    return A, B, D


def make_section(layers):
    """Section constants of a placed stack."""
    A, B, D = laminate_abd(layers)
    densities = [lay.density for lay in layers]
    mass = None if any(d is None for d in densities) else sum(d * lay.thickness for d, lay in zip(densities, layers, strict=True))
    return Section(layers=tuple(layers), A=A, B=B, D=D, mass_per_area=mass)


def field_sign(convention):
    """s in E3 = s * V / h: "E3=-V/h" (default, V = top minus bottom electrode) or "E3=+V/h"."""
    return {"E3=-V/h": -1.0, "E3=+V/h": 1.0}[convention]


def piezo_resultants(layer, voltage, sign):
    """Membrane force and moment per unit area of one piezo layer at a given voltage.

    From the enthalpy term -int eps(z).e31 E3 m dz with E3 = sign * V / h:
    N_E = e31 * E3 * h * m and M_E = e31 * E3 * h * z_mid * m, entering the stress resultants as
    dpsi/deps_m = A eps_m - B kappa - N_E and dpsi/dkappa = D kappa - B eps_m + M_E.
    """
    e3 = sign * voltage / layer.thickness
    n_e = layer.e31 * e3 * layer.thickness * M_VOIGT
    return n_e, n_e * layer.z_mid


def sensor_voltage_closed_form(layer, eps_m_mean, kappa_mean, sign):
    """Open-circuit voltage of a sensor layer from its charge balance int D3 dA = 0.

    D3 = e31 m.(eps_m - z_mid kappa) + permittivity * E3 and E3 = sign * V / h give
    V = -sign * h * e31 * m.(eps_m - z_mid kappa) / permittivity  (area means of the strains).
    """
    strain = M_VOIGT @ (np.asarray(eps_m_mean) - layer.z_mid * np.asarray(kappa_mean))
    return -sign * layer.thickness * layer.e31 * strain / layer.permittivity
