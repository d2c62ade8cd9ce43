"""flexlink: dynamics of two-link planar flexible robots (My & Bien, IJARS 2020).

The same scene reader, AD model and runs as the `flexlink` command line (SPEC §5), with numpy
arrays in and out and the same results bit for bit on the same settings:

    import flexlink
    scene = flexlink.Scene.from_file("golden/scenes/cpr.toml")
    model = flexlink.Model(scene)
    m = model.matrices(q, qd)          # M, K, D, coriolis, tip, dofs, active
    inv = flexlink.inverse(scene)      # the CSV's columns and "summary"
    sim = flexlink.simulate(scene, forces=inv, substeps=inv["summary"]["substeps"])

Units are SI (m, kg, s, rad, N, N·m). Bad input raises ValueError with the CLI's one-line
message; a run that stops early returns the rows it has, with the reason in
summary["stopped"].
"""

from ._native import Model, Scene, __version__, inverse, modes, paper_check, rigid, simulate

__all__ = [
    "Model",
    "Scene",
    "__version__",
    "inverse",
    "modes",
    "paper_check",
    "rigid",
    "simulate",
]
