"""The names of the nodal coordinates, checked against what the shape functions make of them.

A name u_i (u_i,j) says: component i of r (of its x_j-derivative) at the node.  The checks read the
name as index notation, independently of the table, and look at the field the element builds from it.
"""

import re

import numpy as np
import pytest

from formulation.physics import shape
from formulation.physics.dofnames import (
    KINDS,
    NODAL_DOFS,
    coordinate,
    dof_name,
    kind_names,
    nodal_dofs,
    nodal_index,
    nodal_indices,
    reference_coordinates,
)
from formulation.physics.scene import SYMMETRY_DOFS, Fix

L, W = 0.5, 0.2  # a non-square element: a slope along x and one along y scale differently


def parse(name):
    """(component 0..2, derivative "" | "x" | "y") of a name read as index notation u_i or u_i,j."""
    m = re.fullmatch(r"u_([xyz])(?:,([xy]))?", name)
    assert m, f"{name!r} is not u_i or u_i,j"
    return "xyz".index(m[1]), m[2] or ""


def element_field(q, points):
    """r and its x, y derivatives at reference points (n, 2) of the element with coordinates q (36,): the
    element's order, shape function 3 node + kind times component."""
    tab = shape.tabulate(points[:, 0], points[:, 1], L, W)
    qe = q.reshape(12, 3)
    return {d: tab[d][0] @ qe for d in ("", "x", "y")}


@pytest.mark.parametrize("node", range(4))
@pytest.mark.parametrize("name", NODAL_DOFS)
def test_each_name_is_the_derivative_it_says_at_its_node(name, node):
    """A unit coordinate "u_i,j" at node k makes dr_i/dx_j = 1 there and every other value and slope 0."""
    q = np.zeros(36)
    q[nodal_dofs([node], [name])] = 1.0
    comp, deriv = parse(name)
    field = element_field(q, shape.NODES[node][None, :])
    for d, got in field.items():
        want = np.eye(3)[comp] if d == deriv else np.zeros(3)
        assert np.abs(got[0] - want).max() < 1e-12, (name, node, d, got[0])


def test_the_names_are_the_nine_of_the_scalar_element():
    assert len(set(NODAL_DOFS)) == 9
    assert tuple("u" + suffix for suffix in KINDS.values()) == shape.DOFNAMES[:3]
    assert kind_names("r", "r_x", "r_y") == NODAL_DOFS


def test_lookups_by_kind_and_component():
    assert coordinate("r_x", "z") == nodal_index("u_z,x") == 5
    assert coordinate("r", 1) == 1 and coordinate("r_y", "x") == 6
    assert dof_name("r_y", 2) == "u_z,y"
    assert kind_names("r") == ("u_x", "u_y", "u_z")
    for bad in (lambda: nodal_index("u_w"), lambda: coordinate("r_z", "x"), lambda: dof_name("r", "w")):
        with pytest.raises(KeyError):
            bad()


def test_nodal_dofs_number_node_by_node():
    got = nodal_dofs(np.array([2, 5]), ("u_y", "u_x,y"), offset=100)
    assert got.dtype == np.int64 and got.tolist() == [[119, 124], [146, 151]]
    assert nodal_dofs(np.array([[0, 1]])).shape == (1, 2, 9)
    assert nodal_dofs(np.array([3])).ravel().tolist() == list(range(27, 36))
    assert nodal_dofs(np.zeros(0, dtype=np.int64), ("u_z",)).shape == (0, 1)


def test_reference_coordinates_reproduce_the_flat_plate():
    """Interpolated by the shape functions, the reference nodal coordinates give r = X, r_x = e_x, r_y = e_y."""
    corners = shape.NODES * (L, W)
    q = reference_coordinates(corners).ravel()
    points = np.random.default_rng(3).random((7, 2))
    field = element_field(q, points)
    X = np.column_stack([points * (L, W), np.zeros(len(points))])
    assert np.abs(field[""] - X).max() < 1e-14
    assert np.abs(field["x"] - [1.0, 0.0, 0.0]).max() < 1e-13
    assert np.abs(field["y"] - [0.0, 1.0, 0.0]).max() < 1e-13


def mirrored_field(axis):
    """A displacement field mirror-symmetric about the plane x_axis = 0: u_axis odd in x_axis, the others even."""
    rng = np.random.default_rng(7)
    coef = rng.standard_normal((3, 4, 4))

    def poly(i, x, y):
        return sum(coef[i, a, b] * x**a * y**b for a in range(4) for b in range(4))

    def u(x, y):
        p = np.array([x, y], dtype=float)
        m = p.copy()
        m[axis] = -m[axis]
        return np.array([poly(i, *p) + (-1 if i == axis else 1) * poly(i, *m) for i in range(3)])

    return u


def nodal_values(u, point, h=1e-3):
    """{name: the value of the named coordinate of the field u at the point}, read from the name."""
    x, y = point
    derivative = {"": u(x, y), "x": (u(x + h, y) - u(x - h, y)) / (2 * h), "y": (u(x, y + h) - u(x, y - h)) / (2 * h)}
    return {name: derivative[parse(name)[1]][parse(name)[0]] for name in NODAL_DOFS}


@pytest.mark.parametrize("axis, plane", [(0, "x"), (1, "y")])
def test_symmetry_planes_fix_what_a_mirrored_field_has_zero(axis, plane):
    """The coordinates a symmetry plane fixes are exactly those every mirrored field has zero on the plane."""
    point = np.array([0.3, 0.3])
    point[axis] = 0.0
    values = nodal_values(mirrored_field(axis), point)
    assert {n for n, v in values.items() if v == 0.0} == set(SYMMETRY_DOFS[plane])
    assert min(abs(v) for n, v in values.items() if n not in SYMMETRY_DOFS[plane]) > 1e-3


def test_symmetry_planes_select_the_same_coordinates_as_before():
    assert tuple(nodal_indices(SYMMETRY_DOFS["x"])) == (0, 4, 5, 6)
    assert tuple(nodal_indices(SYMMETRY_DOFS["y"])) == (1, 4, 6, 8)


@pytest.mark.parametrize("edge, kinds, along", [(None, (0,), ""), ("x=0", (0, 2), "y"), ("y=W", (0, 1), "x")])
def test_a_fix_holds_its_components_and_their_derivative_along_the_edge(edge, kinds, along):
    fx = Fix((0, 2), (0.0, 1e-3), edge=edge, at=None if edge else (0.1, 0.1))
    assert tuple(nodal_indices(fx.dof_names())) == tuple(3 * k + c for k in kinds for c in (0, 2))
    assert {parse(n) for n in fx.dof_names()} == {(c, d) for d in {"", along} for c in (0, 2)}
    assert fx.prescribed() == {"u_z": 1e-3}
