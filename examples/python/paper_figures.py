#!/usr/bin/env python3
"""The paper's figures 4–6 for C_PR (My & Bien 2020, Table 2) from the flexlink package: the
inverse dynamics by the stable inverse (flexlink's default: pre- and post-actuation windows
shaded), then with matplotlib
  fig. 4: joint displacements d1 [m], θ2 [rad] of the flexible and the rigid model;
  fig. 5: joint forces F1 [N], τ2 [N·m] of both, and their difference;
  fig. 6: the tip's flexural displacement w_tip [m] and slope [rad].

    pip install .  &&  pip install matplotlib
    python examples/python/paper_figures.py [SCENE] [--out DIR]

SCENE defaults to golden/scenes/cpr.toml; the PNGs go to DIR (default paper_figures/).
"""

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import flexlink  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def panel(ax, t, series, ylabel, title):
    for label, y in series:
        ax.plot(t, y, label=label)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=str(REPO / "golden" / "scenes" / "cpr.toml"))
    ap.add_argument("--out", default="paper_figures")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    scene = flexlink.Scene.from_file(args.scene)
    tty = sys.stderr.isatty()

    def progress(k, n):
        if tty:
            print(f"\riteration {k}/{n}", end="", file=sys.stderr)

    inv = flexlink.inverse(scene, progress=progress)
    if tty:
        print(file=sys.stderr)
    s = inv["summary"]
    print(f"max tip error {s['max_tip_error']:.3e} m, self-check {s['self_check']:.3e} m, "
          f"{s['wall_s']:.1f} s")
    if s.get("stopped"):
        print(f"stopped: {s['stopped']}")
    t = inv["t"]
    model = flexlink.Model(scene)
    names = model.matrices([0.0] * model.dofs, [0.0] * model.dofs)["dofs"][:2]  # d1, θ2
    units = ["m" if n.startswith("d") else "rad" for n in names]
    forces = [("F" if u == "m" else "τ") + str(k + 1) for k, u in enumerate(units)]
    force_units = ["N" if u == "m" else "N·m" for u in units]

    figures = {
        "fig4_joints.png": [
            (f"{names[k]} ({units[k]})", f"({'ab'[k]}) joint {k + 1} displacement",
             [("rigid model", inv[f"q{k + 1}_rigid"]), ("flexible model", inv[f"q{k + 1}"]),
              ("deviation", inv[f"q{k + 1}"] - inv[f"q{k + 1}_rigid"])]) for k in range(2)],
        "fig5_forces.png": [
            (f"{forces[k]} ({force_units[k]})", f"({'ab'[k]}) joint {k + 1} force",
             [("rigid model", inv[f"f{k + 1}_rigid"]), ("flexible model", inv[f"f{k + 1}"]),
              ("difference", inv[f"f{k + 1}"] - inv[f"f{k + 1}_rigid"])]) for k in range(2)],
        "fig6_tip.png": [
            ("w_tip (m)", "(a) tip flexural displacement", [("u_{2n+1}", inv["w_tip"])]),
            ("slope (rad)", "(b) tip slope", [("u_{2n+2}", inv["slope_tip"])]),
        ],
    }
    duration = t[-1] - s["post_actuation"]
    for name, panels in figures.items():
        fig, axes = plt.subplots(2, 1, figsize=(9, 7), constrained_layout=True)
        for ax, (ylabel, title, series) in zip(axes, panels):
            panel(ax, t, series, ylabel, title)
            # the pre- and post-actuation windows (t < 0, t > T)
            if t[0] < 0:
                ax.axvspan(t[0], 0.0, color="0.85", zorder=0)
            if s["post_actuation"] > 0:
                ax.axvspan(duration, t[-1], color="0.85", zorder=0)
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        print(out / name)


if __name__ == "__main__":
    main()
