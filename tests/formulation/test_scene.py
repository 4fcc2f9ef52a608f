"""Scene validation: every bad input is one clear line naming the key; the CLI exits 2, writes nothing."""

import json

import pytest

from formulation import cli
from formulation.physics.scene import SceneError, load_scene, parse_scene
from meshes.structured import scene_mesh
from tests.scene_data import piezo_plate


def layer(**kw):
    return {"material": "pzt", "thickness": 0.5e-3, **kw}


BAD = [
    (dict(plate={"length": 0.3, "width": 0.2, "depth": 1.0}), r"plate\.depth: unknown key"),
    (dict(colour="red"), r"colour: unknown key"),
    (dict(laminate={"base": {"material": "steel", "thickness": 1e-3}}), r"laminate\.base\.material: unknown material 'steel'"),
    (dict(laminate={"base": {"material": "base", "thickness": -1e-3}}), r"laminate\.base\.thickness: must be > 0"),
    (dict(plate={"length": 0.0, "width": 0.2}), r"plate\.length: must be > 0"),
    (dict(materials={"base": {"youngs_modulus": 70e9, "poisson_ratio": 0.5}}), r"materials\.base\.poisson_ratio: must lie in \(-1, 0\.5\)"),
    (dict(patches=[{"name": "p", "x": [0.1, 0.4], "y": [0.0, 0.1], "top": layer()}]), r"patches\[0\]\.x: .* outside the plate"),
    (dict(patches=[{"name": "p", "x": [0.2, 0.1], "y": [0.0, 0.1], "top": layer()}]), r"patches\[0\]\.x: must be increasing"),
    (dict(patches=[{"name": "a", "x": [0.0, 0.2], "y": [0.0, 0.1], "top": layer()},
                   {"name": "b", "x": [0.1, 0.3], "y": [0.0, 0.2], "top": layer(thickness=1e-3)}]),
     r"patches: 'a' and 'b' overlap and both put layers on the top"),
    (dict(loads={"point": [{"at": [0.5, 0.1], "force": [0, 0, 1.0]}]}), r"loads\.point\[0\]\.at: point \(0\.5, 0\.1\) is outside the plate"),
    (dict(outputs={"points": [{"name": "o", "at": [0.1, -0.1]}]}), r"outputs\.points\[0\]\.at: .* outside the plate"),
    (dict(patches=[{"name": "p", "x": [0.1, 0.2], "y": [0.0, 0.1], "bottom": {"material": "base", "thickness": 1e-3, "role": "sensor"}}]),
     r"patches\[0\]\.bottom\.role: a sensor needs a piezo material, but materials\.base has no e31"),
    (dict(patches=[{"name": "p", "x": [0.1, 0.2], "y": [0.0, 0.1], "top": layer(role="actuator")}]), r"patches\[0\]\.top\.voltage: missing"),
    (dict(patches=[{"name": "p", "x": [0.1, 0.2], "y": [0.0, 0.1], "top": layer(role="sensor", voltage=3.0)}]),
     r"patches\[0\]\.top\.voltage: only an actuator"),
    (dict(analysis={"curvature": "cubic"}), r"analysis\.curvature: must be one of"),
    (dict(mesh={"nx": 0, "ny": 2}), r"mesh\.nx: must be >= 1"),
    (dict(boundary={"clamped": ["x=1"]}), r"boundary\.clamped: must be a list of edges"),
    (dict(boundary={"encastre": []}), r"boundary: no support given"),
    (dict(boundary={"encastre": []}, analysis={"kind": "buckling"}), r'boundary: no support given; .* \(kind = "buckling" needs one'),
    (dict(boundary={"encastre": []}, analysis={"kind": "dynamic", "end_time": 1.0, "time_step": 0.1, "initial": "static"}),
     r'boundary: no support given; .* \(analysis\.initial = "static" solves one'),
    (dict(boundary={"encastre": ["x=1"]}), r"boundary\.encastre: must be a list of edges"),
    (dict(boundary={"fix": [{"edge": "x=0", "components": ["uz", "rotation"], "displacement": [0.0, 0.1]}]}),
     r"boundary\.fix\[0\]\.displacement\[1\]: a fixed rotation is held at 0"),
    (dict(boundary={"fix": [{"edge": "x=0", "components": ["rz"]}]}), r"boundary\.fix\[0\]\.components\[0\]: unknown component 'rz' "
     r"\(one of 'ux', 'uy', 'uz', 'rotation'\)"),
    (dict(loads={"line": [{"edge": "x=L"}]}), r"loads\.line\[0\]: needs a force or a moment"),
    (dict(loads={"point": [{"at": [0.3, 0.2]}]}), r"loads\.point\[0\]: needs a force or a moment"),
    (dict(loads={"point": [{"at": [0.3, 0.2], "moment": [1.0, 0.0, 0.0]}]}), r"loads\.point\[0\]\.moment: must be a list of 2 numbers"),
    (dict(loads={"line": [{"edge": "x=L", "moment": [0.0, 1.0]}]}, analysis={"kind": "modal", "about": "static"}),
     r'loads\.line\[0\]\.moment: moments are for kind = "static"'),
    (dict(loads={"point": [{"at": [0.25, 0.1], "moment": [0.0, 1.0]}]}), r"loads\.point\[0\]\.at: 0\.25 is not on a node"),
    (dict(analysis={"initial_velocity": [0.0, 0.0, 1.0]}), r'analysis\.initial_velocity: only for kind = "dynamic"'),
    (dict(loads={"point": [{"at": [0.3, 0.2], "force": [0, 0]}]}), r"loads\.point\[0\]\.force: must be a list of 3 numbers"),
    (dict(materials={"base": {"youngs_modulus": "70e9", "poisson_ratio": 0.3}}), r"materials\.base\.youngs_modulus: must be a number"),
]


@pytest.mark.parametrize("changes,message", BAD)
def test_bad_scene_is_refused_with_the_key_named(changes, message):
    with pytest.raises(SceneError, match=message) as info:
        scene = parse_scene(piezo_plate(**changes))
        scene_mesh(scene)
    assert "\n" not in str(info.value)


def test_patch_off_the_structured_grid_names_the_gmsh_mesher():
    scene = parse_scene(piezo_plate(patches=[{"name": "p", "x": [0.13, 0.2], "y": [0.0, 0.1], "top": layer()}]))
    with pytest.raises(SceneError, match=r"patches\[0\]\.x: 0\.13 is not on an element edge .* gmsh mesher"):
        scene_mesh(scene)


def test_overlapping_patches_on_different_sides_are_allowed():
    scene = parse_scene(piezo_plate(patches=[
        {"name": "a", "x": [0.0, 0.2], "y": [0.0, 0.1], "top": layer()},
        {"name": "b", "x": [0.1, 0.3], "y": [0.0, 0.2], "bottom": layer()}]))
    assert scene.section_of(("a", "b")).layers[1].z0 == pytest.approx(0.5e-3)
    assert len(scene.section_of(("a", "b")).layers) == 3


def test_cli_bad_scene_exit_2_and_no_result_file(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    text = open("verification/paper/scenes/case1.toml").read().replace("width = 0.15", "width = -0.15")
    path.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plate.width: must be > 0" in err[0]
    assert not out.exists()


def test_cli_not_toml(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("title = \n")
    assert cli.main(["check", str(path)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_non_converging_solve_saves_the_last_converged_step(tmp_path, capsys):
    """Newton limited to 1 iteration and no cut-backs fails at the first step: exit 1, clear message,
    result.json with converged = false and no NaN."""
    import tomllib
    from pathlib import Path

    data = tomllib.loads(Path("verification/paper/scenes/case1.toml").read_text())
    data["analysis"].update(max_iterations=1, max_cutbacks=0)
    data["mesh"]["nx"] = 4
    scene_file = tmp_path / "s.toml"
    scene_file.write_text(_to_toml(data))
    assert cli.main(["run", str(scene_file), "--out", str(tmp_path), "--quiet"]) == 1
    assert "Newton failed at load factor 0.1" in capsys.readouterr().err
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["solver"]["converged"] is False and res["steps"] == []


def _to_toml(data, prefix=""):
    """Minimal TOML writer for the test (tables, arrays of tables, scalars, lists, inline tables)."""
    def val(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return json.dumps(v) if isinstance(v, str) else repr(v)
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict) and not prefix == "inline":
            tables.append((k, v))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {val(v)}")
    for k, v in tables:
        name = f"{prefix}{k}"
        if isinstance(v, list):
            for item in v:
                lines.append(f"[[{name}]]")
                lines += [f"{a} = {val(b)}" for a, b in item.items()]
        elif all(not isinstance(x, dict) for x in v.values()) or name == "laminate":
            lines.append(f"[{name}]")
            lines += [f"{a} = {val(b)}" for a, b in v.items() if not (isinstance(b, list) and b and isinstance(b[0], dict))]
            for a, b in v.items():
                if isinstance(b, list) and b and isinstance(b[0], dict):
                    for item in b:
                        lines.append(f"[[{name}.{a}]]")
                        lines += [f"{c} = {val(d)}" for c, d in item.items()]
        else:
            lines.append(_to_toml(v, prefix=f"{name}."))
    return "\n".join(lines) + "\n"


def test_case_scene_files_load():
    for case in ("case1", "case2", "case3a", "case3b", "case3c"):
        scene = load_scene(f"verification/paper/scenes/{case}.toml")
        scene_mesh(scene)
        assert scene.outputs
