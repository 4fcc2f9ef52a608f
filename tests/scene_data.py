"""Small scene dicts for the tests (validated by formulation.physics.scene.parse_scene like any file)."""

import copy

PIEZO_PLATE = {
    "title": "test: small piezo plate",
    "plate": {"length": 0.3, "width": 0.2},
    "materials": {
        "base": {"youngs_modulus": 70e9, "poisson_ratio": 0.3, "density": 2700.0},
        "pzt": {"youngs_modulus": 100e9, "poisson_ratio": 0.3, "density": 7500.0, "e31": -6.5, "permittivity": 3e-8},
    },
    "laminate": {"base": {"material": "base", "thickness": 1e-3}},
    "patches": [
        {"name": "p1", "x": [0.1, 0.2], "y": [0.0, 0.1],
         "top": {"material": "pzt", "thickness": 0.4e-3, "role": "actuator", "voltage": 150.0},
         "bottom": {"material": "pzt", "thickness": 0.5e-3, "role": "sensor"}},
        {"name": "p2", "x": [0.2, 0.3], "y": [0.1, 0.2],
         "bottom": {"material": "pzt", "thickness": 0.3e-3, "role": "sensor", "electrode": "patch"}},
    ],
    "mesh": {"nx": 3, "ny": 2},
    "boundary": {"encastre": ["x=0"]},  # the paper's clamp (the numbers of the tests that use it)
    "loads": {"point": [{"at": [0.3, 0.2], "force": [0.0, 0.0, -5.0]}]},
    "analysis": {"load_steps": 2},
    "outputs": {"points": [{"name": "corner", "at": [0.3, 0.2]}]},
}


def piezo_plate(**changes):
    """A deep copy of PIEZO_PLATE with top-level tables replaced/merged from ``changes``."""
    data = copy.deepcopy(PIEZO_PLATE)
    for key, val in changes.items():
        if isinstance(val, dict) and isinstance(data.get(key), dict):
            data[key].update(val)
        else:
            data[key] = val
    return data


def gmsh_piezo_plate():
    """PIEZO_PLATE on a graded gmsh mesh with an off-node point load (every FEniCSx data path at once)."""
    data = piezo_plate(loads={"point": [{"at": [0.27, 0.13], "force": [0.0, 1.0, -5.0]}]})
    data["mesh"] = {"mesher": "gmsh", "size": 0.05, "grading": [0.5, 2.0]}
    return data
