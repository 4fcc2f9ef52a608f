"""Counterparts of the paper's figures for cases 2, 3b and 3c (direct back end).

    python -m verification.paper.figures [--out reports] [--only fig7,fig10,fig12]

fig7:  case 2, corner force 0-100 N against the corner deflection, linear and exact curvature;
fig10: case 3b, actuator voltage 0-1000 V against the deflection of point A;
fig12: case 3c, the deformed plate at 500 V (3D surface, matplotlib; pyvista is not packaged
       for Debian 12, so the off-screen picture is drawn with matplotlib's 3D axes).
Each writes a PNG and returns its data (also written as JSON).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from formulation.physics.scene import load_scene
from formulation.results import write_json
from verification.direct.run import run_direct

SCENES = Path(__file__).parent / "scenes"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _curve(result, point=0, component=2):
    lam = np.array([s["load_factor"] for s in result["steps"]])
    u = np.array([s["points"][point]["displacement"][component] for s in result["steps"]])
    return lam, u


def fig7(out):
    """Case 2: force against corner deflection, linear and exact curvature."""
    data = {}
    for form in ("exact", "linear"):
        result, ok = run_direct(load_scene(SCENES / "case2.toml", {"analysis": {"curvature": form}}), progress=False)
        if not ok:
            raise RuntimeError(result["solver"]["message"])
        lam, uz = _curve(result)
        data[form] = {"force_N": (100.0 * lam).tolist(), "uz_m": uz.tolist()}
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for form, d in data.items():
        ax.plot(-np.array(d["uz_m"]), d["force_N"], "o-", ms=3, label=f"{form} curvature")
    ax.set_xlabel("corner deflection -u_z (m)")
    ax.set_ylabel("corner force (N)")
    ax.set_title("Case 2: force against deflection (paper Fig. 7)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig7_case2.png", dpi=120)
    plt.close(fig)
    return data


def fig10(out):
    """Case 3b: actuator voltage against the deflection of point A."""
    result, ok = run_direct(load_scene(SCENES / "case3b.toml"), progress=False)
    if not ok:
        raise RuntimeError(result["solver"]["message"])
    lam, uz = _curve(result)
    data = {"voltage_V": (1000.0 * lam).tolist(), "uz_m": uz.tolist(), "linear_extrapolation_of_first_step": (uz[0] / lam[0] * lam).tolist()}
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(data["voltage_V"], 1e3 * uz, "o-", ms=3, label="exact curvature, 24 x 12")
    ax.plot(data["voltage_V"], 1e3 * np.array(data["linear_extrapolation_of_first_step"]), "--", label="linear response (first step)")
    ax.set_xlabel("actuator voltage (V)")
    ax.set_ylabel("u_z of point A (mm)")
    ax.set_title("Case 3b: voltage against deflection (paper Fig. 10)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig10_case3b.png", dpi=120)
    plt.close(fig)
    return data


def fig12(out, sub=4):
    """Case 3c: the deformed plate at 500 V, sampled sub x sub per element."""
    from formulation.physics import shape
    from verification.direct.model import build_model
    from verification.direct.static import solve_static

    scene = load_scene(SCENES / "case3c.toml")
    model = build_model(scene)
    res = solve_static(scene, model, progress=False)
    q = res.system.split(res.u)[0]
    mesh = model.mesh
    s = np.linspace(0.0, 1.0, sub + 1)
    xi, eta = np.meshgrid(s, s, indexing="ij")
    N = shape.tabulate(xi.ravel(), eta.ravel(), mesh.l, mesh.w)[""]  # (E, P, 12)
    qe = q[(9 * mesh.elements[:, :, None] + np.arange(9)).reshape(-1, 36)].reshape(-1, 12, 3)
    r = np.einsum("epa,eai->epi", N, qe)  # deformed positions
    plt = _plt()
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection="3d")
    for e in range(mesh.num_elements):
        R = r[e].reshape(sub + 1, sub + 1, 3)
        ax.plot_surface(R[..., 0], R[..., 1], 1e3 * R[..., 2], color="tab:blue" if model.element_cover[e] else "lightgray",
                        linewidth=0, antialiased=False, shade=True)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (mm)")
    ax.set_title("Case 3c at 500 V (paper Fig. 12); blue: patches")
    fig.tight_layout()
    fig.savefig(out / "fig12_case3c.png", dpi=120)
    plt.close(fig)
    corner = r[-1, -1, 2]
    centre = [p for p in scene.outputs if p.name == "centre"]
    return {"corner_uz_m": float(corner), "outputs": [p.name for p in scene.outputs], "centre_at": list(centre[0].at) if centre else None}


FIGURES = {"fig7": fig7, "fig10": fig10, "fig12": fig12}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.paper.figures", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports")
    ap.add_argument("--only", default=",".join(FIGURES))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in args.only.split(","):
        data = FIGURES[name](out)
        write_json(out / f"{name}.json", data)
        print(f"wrote {out}/{name}*.png and {name}.json")


if __name__ == "__main__":
    main()
