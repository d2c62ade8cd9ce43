#!/usr/bin/env python3
"""Independent Pinocchio cross-check of flexlink's rigid robot (SPEC §1 "Rigid model", §4).

The rigid robot (link 2 with u = 0) is rebuilt here in Pinocchio, programmatically, from the
scene files alone; nothing of flexlink's code is used. Subcommands:

  check      (default) run flexlink's `rigid` and `Model.matrices` (the Python package, in this
             process) on every scene and compare with Pinocchio: FK, tip Jacobian, tip
             acceleration, joint forces, M, C·q̇, tip.
  golden     write golden/pinocchio/<stem>.json (reference states for `cargo test`).
  selftest   check the Pinocchio model itself against a SymPy Lagrangian of SPEC §1, the
             textbook closed forms (RR, PP mass matrices), finite differences and CRBA-vs-RNEA.
  workspace  check that each scene's trajectory stays inside the workspace for its duration.

Run from anywhere; paths default to the repository this file sits in (tools/..).

Trajectory derivatives: a circle is differentiated by hand (closed form); an `expr` trajectory
is parsed (Python's `ast`, no eval) into a SymPy expression and differentiated symbolically, so
χ̇ and χ̈ are exact up to the final floating-point evaluation.
"""

from __future__ import annotations

import argparse
import ast
import datetime
import json
import math
import sys
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import sympy as sp

REPO = Path(__file__).resolve().parent.parent
SCENE_GLOBS = ("golden/scenes/*.toml", "golden/scenes/pinocchio/*.toml")
GOLDEN_DIR = "golden/pinocchio"

# Relative tolerance of the CLI comparison (brief: fail above 1e-9 relative). The errors expected
# are rounding errors of two double-precision computations, ~1e-15 times the condition number of
# the tip Jacobian, so 1e-9 leaves six orders of magnitude for ill-conditioned poses.
REL_TOL = 1e-9
# Floor of every scale, in SI units, so that a column that is identically zero over a run (for
# instance f2 of a robot at rest) is compared absolutely at REL_TOL * TINY instead of dividing by 0.
TINY = 1e-12
# Selftest tolerance for two exact computations of the same quantity (SymPy Lagrangian vs
# Pinocchio, closed forms vs CRBA, CRBA vs RNEA columns): 1e-12 relative (≈ 5000 ε).
EXACT_TOL = 1e-12
# Central finite differences in the selftest: step h = 1e-6 (in s, rad or m) has truncation error
# O(h²) ≈ 1e-12 and rounding error O(ε/h) ≈ 1e-10 relative; tolerance 1e-7 relative.
FD_STEP = 1e-6
FD_TOL = 1e-7
# Number of golden states per scene and their seed (numpy PCG64 via default_rng).
GOLDEN_STATES = 8
GOLDEN_SEED = 20200


# ---------------------------------------------------------------------------------------------
# Scene reading (SPEC §3)
# ---------------------------------------------------------------------------------------------

@dataclass
class Scene:
    path: Path
    rel: str
    stem: str
    config: str
    L1: float
    m1: float
    L2: float
    m2: float
    elements: int
    mt: float
    alpha0: float
    beta0: float
    branch: str
    damping_alpha: float
    damping_beta: float
    damping_joints: bool
    has_damping: bool
    gravity: tuple[float, float] | None
    geometric_stiffening: bool
    trajectory: "Trajectory | None"
    duration: float | None
    steps: int | None

    @property
    def mb(self) -> float:
        """Mass of link 2 [kg] = m2·L2."""
        return self.m2 * self.L2

    @property
    def joint_alpha(self) -> float:
        """α added to the rigid joint forces: α·M·q̇ only when damping acts on the joints."""
        return self.damping_alpha if (self.has_damping and self.damping_joints) else 0.0


def load_scene(path: Path) -> Scene:
    with open(path, "rb") as fh:
        d = tomllib.load(fh)
    config = d["configuration"]
    if config not in ("RR", "RP", "PR", "PP"):
        raise ValueError(f"{path}: unknown configuration {config!r}")
    l1, l2 = d["link1"], d["link2"]
    joints = d.get("joints", {})
    damping = d.get("damping")
    grav = d.get("gravity")
    traj = d.get("trajectory")
    solver = d.get("solver", {})
    try:
        rel = str(path.resolve().relative_to(REPO))
    except ValueError:
        rel = str(path)
    return Scene(
        path=path,
        rel=rel,
        stem=path.stem,
        config=config,
        L1=float(l1["length"]),
        m1=float(l1["mass"]),
        L2=float(l2["length"]),
        m2=float(l2["mass_per_length"]),
        elements=int(l2["elements"]),
        mt=float(d.get("payload", {}).get("mass", 0.0)),
        alpha0=float(joints.get("alpha0", 0.0)),
        beta0=float(joints.get("beta0", 0.0)),
        branch=joints.get("branch", "positive"),
        damping_alpha=float(damping.get("alpha", 0.0)) if damping else 0.0,
        damping_beta=float(damping.get("beta", 0.0)) if damping else 0.0,
        damping_joints=bool(damping.get("joints", True)) if damping else True,
        has_damping=damping is not None,
        gravity=(float(grav[0]), float(grav[1])) if grav is not None else None,
        geometric_stiffening=bool(l2.get("geometric_stiffening", False)),
        trajectory=Trajectory.from_table(traj) if traj else None,
        duration=float(solver["duration"]) if "duration" in solver else None,
        steps=int(solver["steps"]) if "steps" in solver else None,
    )


def all_scenes(patterns=SCENE_GLOBS) -> list[Scene]:
    paths = []
    for pat in patterns:
        paths.extend(sorted(REPO.glob(pat)))
    scenes = [load_scene(p) for p in paths]
    stems = [s.stem for s in scenes]
    dup = {s for s in stems if stems.count(s) > 1}
    if dup:
        raise SystemExit("scene stems must be unique (golden/pinocchio/<stem>.json): "
                         f"{sorted(dup)}")
    return scenes


# ---------------------------------------------------------------------------------------------
# Trajectories: circle in closed form, expr through SymPy (SPEC §3 expression language)
# ---------------------------------------------------------------------------------------------

T_SYM = sp.Symbol("t", real=True)
_FUNCS1 = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "ln": sp.log,
    "sqrt": sp.sqrt, "abs": sp.Abs,
}
_FUNCS2 = {"min": sp.Min, "max": sp.Max}


def parse_expr(src) -> sp.Expr:
    """SPEC §3 expression (+ - * / ^, parentheses, sin cos tan exp ln sqrt abs min max, pi, t)
    into SymPy. `^` becomes Python's `**`, which has the same precedence (above unary minus, so
    -t^2 = -(t^2)) and associativity (right) as the SPEC's language. The Python AST is walked
    node by node; anything outside the language is refused, nothing is evaluated."""
    if isinstance(src, (int, float)) and not isinstance(src, bool):
        return sp.Float(float(src), 30)
    if not isinstance(src, str):
        raise ValueError(f"expression must be a string or a number, got {src!r}")
    tree = ast.parse(src.replace("^", "**"), mode="eval")

    def conv(node):
        if isinstance(node, ast.Expression):
            return conv(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            # the literal's double, exactly (as flexlink parses it into an f64)
            return sp.Rational(node.value) if isinstance(node.value, float) \
                else sp.Integer(node.value)
        if isinstance(node, ast.Name):
            if node.id == "t":
                return T_SYM
            if node.id == "pi":
                return sp.pi
            raise ValueError(f"unknown identifier {node.id!r} in {src!r}")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = conv(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            a, b = conv(node.left), conv(node.right)
            op = type(node.op)
            if op is ast.Add:
                return a + b
            if op is ast.Sub:
                return a - b
            if op is ast.Mult:
                return a * b
            if op is ast.Div:
                return a / b
            if op is ast.Pow:
                return a ** b
            raise ValueError(f"operator {op.__name__} is not in the language: {src!r}")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
            name, args = node.func.id, [conv(a) for a in node.args]
            if name in _FUNCS1 and len(args) == 1:
                return _FUNCS1[name](args[0])
            if name in _FUNCS2 and len(args) == 2:
                return _FUNCS2[name](*args)
            raise ValueError(f"unknown function or wrong arity {name}/{len(args)} in {src!r}")
        raise ValueError(f"{type(node).__name__} is not in the expression language: {src!r}")

    return conv(tree)


def _lambdify(e):
    extra = {
        "Heaviside": lambda x, h0=0.5: 0.0 if x < 0 else (1.0 if x > 0 else h0),
        "sign": lambda x: math.copysign(1.0, x) if x != 0 else 0.0,
        "DiracDelta": lambda x, k=0: 0.0,
    }
    return sp.lambdify(T_SYM, e, modules=[extra, "math"])


@dataclass
class Trajectory:
    kind: str
    params: dict
    fns: list = field(default_factory=list)  # expr: [x, x', x'', y, y', y''] as callables

    @staticmethod
    def from_table(t: dict) -> "Trajectory":
        kind = t["kind"]
        if kind == "circle":
            return Trajectory("circle", {
                "center": (float(t["center"][0]), float(t["center"][1])),
                "radius": float(t["radius"]),
                "omega": float(t["omega"]),
                "phase": float(t.get("phase", 0.0)),
            })
        if kind == "expr":
            fns = []
            srcs = {}
            for key in ("x", "y"):
                e = parse_expr(t[key])
                srcs[key] = t[key]
                d1 = sp.diff(e, T_SYM)
                d2 = sp.diff(d1, T_SYM)
                fns.extend(_lambdify(x) for x in (e, d1, d2))
            return Trajectory("expr", srcs, fns)
        raise ValueError(f"unknown trajectory kind {kind!r}")

    def eval(self, t: float):
        """(χ, χ̇, χ̈) at time t [s], each a length-2 numpy array [m, m/s, m/s²]."""
        if self.kind == "circle":
            (cx, cy), r, w, ph = (self.params[k] for k in ("center", "radius", "omega", "phase"))
            a = w * t + ph
            c, s = math.cos(a), math.sin(a)
            return (np.array([cx + r * c, cy + r * s]),
                    np.array([-r * w * s, r * w * c]),
                    np.array([-r * w * w * c, -r * w * w * s]))
        x, xd, xdd, y, yd, ydd = (float(f(t)) for f in self.fns)
        return np.array([x, y]), np.array([xd, yd]), np.array([xdd, ydd])


# ---------------------------------------------------------------------------------------------
# The rigid robot in Pinocchio
# ---------------------------------------------------------------------------------------------

def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rod_inertia(mass: float, length: float, com_x: float) -> pin.Inertia:
    """Uniform slender rod along the body x axis, COM at (com_x, 0, 0): rotational inertia
    m·L²/12 about the COM's y and z axes, 0 about its own axis (motion is planar, only Izz
    enters)."""
    i = mass * length * length / 12.0
    return pin.Inertia(mass, np.array([com_x, 0.0, 0.0]), np.diag([0.0, i, i]))


@dataclass
class PinRobot:
    model: pin.Model
    data: pin.Data
    tip: int  # frame id of "tip"

    def fk(self, q):
        """Tip position (x, y) [m]."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.data.oMf[self.tip].translation[:2].copy()

    def jacobian(self, q):
        """2×2 tip Jacobian ∂χ/∂q in the base frame (LOCAL_WORLD_ALIGNED, linear rows)."""
        q = np.asarray(q, float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.tip, pin.LOCAL_WORLD_ALIGNED)
        return J[:2, :].copy()

    def tip_motion(self, q, qd, qdd):
        """Tip (position, velocity, classical acceleration) in the base frame."""
        q, qd, qdd = (np.asarray(v, float) for v in (q, qd, qdd))
        pin.forwardKinematics(self.model, self.data, q, qd, qdd)
        pin.updateFramePlacements(self.model, self.data)
        pos = self.data.oMf[self.tip].translation[:2].copy()
        vel = pin.getFrameVelocity(self.model, self.data, self.tip,
                                   pin.LOCAL_WORLD_ALIGNED).linear[:2].copy()
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.tip,
                                                pin.LOCAL_WORLD_ALIGNED).linear[:2].copy()
        return pos, vel, acc

    def mass_matrix(self, q):
        M = pin.crba(self.model, self.data, np.asarray(q, float)).copy()
        return np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle

    def rnea(self, q, qd, qdd):
        return pin.rnea(self.model, self.data, *(np.asarray(v, float) for v in (q, qd, qdd))).copy()

    def gravity(self, q):
        """Generalized gravity force g(q) = rnea(q, 0, 0) [N or N·m]."""
        z = np.zeros(2)
        return self.rnea(q, z, z)

    def nle_no_gravity(self, q, qd):
        """C(q, q̇)·q̇ without gravity = rnea(q, q̇, 0) − rnea(q, 0, 0)."""
        return self.rnea(q, qd, np.zeros(2)) - self.gravity(q)


def build_robot(sc: Scene) -> PinRobot:
    """The rigid robot of SPEC §1 (u ≡ 0).

    Joint 1 frame: at the base origin O, unrotated. P: JointModelPY (slides along base Y);
    R: JointModelRZ (θ1 about z). Link 1 points along the unit vector e1 = (cos α0, sin α0) of the
    joint-1 frame (α0 = 0 for an R joint 1) and ends at O1 = L1·e1.
    Joint 2 frame: at O1, rotated by α0 (+ β0 for a P joint 2) about z. R: JointModelRZ (θ2);
    the rod spans x ∈ [0, L2] of the joint frame, tip at x = L2. P: JointModelPX (d2 along X2);
    with joint value d2 the tip is d2 beyond the hub, so the rod spans x ∈ [−L2, 0] of the moving
    joint frame and the tip is its origin.
    """
    p_joint1 = sc.config[0] == "P"
    p_joint2 = sc.config[1] == "P"
    a0 = sc.alpha0 if p_joint1 else 0.0
    b0 = sc.beta0 if p_joint2 else 0.0

    model = pin.Model()
    model.name = f"flexlink-rigid-{sc.config}"
    R1 = rot_z(a0)
    j1 = model.addJoint(0, pin.JointModelPY() if p_joint1 else pin.JointModelRZ(),
                        pin.SE3.Identity(), "joint1")
    # Link 1: rod of mass m1 and length L1 along e1. Built along x in a body frame rotated by α0.
    model.appendBodyToJoint(j1, rod_inertia(sc.m1, sc.L1, sc.L1 / 2.0),
                            pin.SE3(R1, np.zeros(3)))
    o1 = R1 @ np.array([sc.L1, 0.0, 0.0])
    j2 = model.addJoint(j1, pin.JointModelPX() if p_joint2 else pin.JointModelRZ(),
                        pin.SE3(R1 @ rot_z(b0), o1), "joint2")
    tip_x = 0.0 if p_joint2 else sc.L2
    com2 = -sc.L2 / 2.0 if p_joint2 else sc.L2 / 2.0
    model.appendBodyToJoint(j2, rod_inertia(sc.mb, sc.L2, com2), pin.SE3.Identity())
    if sc.mt > 0.0:
        model.appendBodyToJoint(j2, pin.Inertia(sc.mt, np.array([tip_x, 0.0, 0.0]),
                                                np.zeros((3, 3))), pin.SE3.Identity())
    tip = model.addFrame(pin.Frame("tip", j2, pin.SE3(np.eye(3), np.array([tip_x, 0.0, 0.0])),
                                   pin.FrameType.OP_FRAME))
    g = sc.gravity or (0.0, 0.0)
    model.gravity = pin.Motion(np.array([g[0], g[1], 0.0]), np.zeros(3))
    return PinRobot(model, model.createData(), tip)


# ---------------------------------------------------------------------------------------------
# Workspace (brief: the trajectory must stay inside for the whole duration)
# ---------------------------------------------------------------------------------------------

# Margins required of the scenes written for this check (golden/scenes/pinocchio, rr, pp), as a
# fraction of the length named: they keep the Jacobian well conditioned, so that the 1e-9 check
# measures the code and not the pose.
SINGULAR_MARGIN = 0.02


def workspace_report(sc: Scene, samples: int = 4000):
    """(ok, text): the least margin to each workspace limit over [0, T] (dense samples plus the
    solver grid). Paper scenes (cpr, crp) may touch d2 = 0 (SPEC §1: to within rounding)."""
    T, m = sc.duration, sc.steps
    ts = sorted(set(np.linspace(0.0, T, samples + 1).tolist() + [i * T / m for i in range(m + 1)]))
    L1, L2, a0, b0 = sc.L1, sc.L2, sc.alpha0, sc.beta0
    rows = []
    ok = True
    round_tol = 1e-12 * (L1 + L2)
    if sc.config == "RR":
        r = np.array([np.linalg.norm(sc.trajectory.eval(t)[0]) for t in ts])
        inner = r.min() - abs(L1 - L2)
        outer = (L1 + L2) - r.max()
        need = SINGULAR_MARGIN * (L1 + L2)
        ok = inner > need and outer > need
        rows.append(f"|chi| in [{r.min():.4f}, {r.max():.4f}] vs ({abs(L1-L2):.4f}, {L1+L2:.4f}), "
                    f"margins {inner:.4f}, {outer:.4f} (need > {need:.4f})")
    elif sc.config == "PR":
        x = np.array([sc.trajectory.eval(t)[0][0] for t in ts])
        u = np.abs(x - L1 * math.cos(a0))
        margin = L2 - u.max()
        need = SINGULAR_MARGIN * L2
        ok = margin > need
        rows.append(f"|x - L1 cos a0| <= {u.max():.4f} vs L2 = {L2:.4f}, margin {margin:.4f} "
                    f"(need > {need:.4f})")
    elif sc.config == "RP":
        chi = np.array([sc.trajectory.eval(t)[0] for t in ts])
        rad2 = (chi ** 2).sum(1) - (L1 * math.sin(b0)) ** 2
        rad = np.sqrt(np.maximum(rad2, 0.0))
        d2 = -L1 * math.cos(b0) + rad
        need = SINGULAR_MARGIN * L1
        ok = rad2.min() > 0 and rad.min() > need and d2.min() >= -round_tol \
            and d2.max() <= L2 + round_tol
        rows.append(f"d2 in [{d2.min():.6f}, {d2.max():.4f}] vs [0, {L2}], "
                    f"sqrt(|chi|^2 - L1^2 sin^2 b0) >= {rad.min():.4f} (need > {need:.4f})")
    else:  # PP
        c = math.cos(a0 + b0)
        x = np.array([sc.trajectory.eval(t)[0][0] for t in ts])
        d2 = (x - L1 * math.cos(a0)) / c
        ok = abs(c) > 0.05 and d2.min() >= -round_tol and d2.max() <= L2 + round_tol
        rows.append(f"cos(a0+b0) = {c:.4f}, d2 in [{d2.min():.4f}, {d2.max():.4f}] vs [0, {L2}]")
    return ok, "; ".join(rows)


# ---------------------------------------------------------------------------------------------
# check: run flexlink and compare
# ---------------------------------------------------------------------------------------------

RIGID_COLUMNS = ["t", "q1", "q2", "q1d", "q2d", "q1dd", "q2dd", "f1", "f2"]


class Failures:
    def __init__(self):
        self.items = []

    def add(self, scene, column, where, err):
        self.items.append((scene, column, where, err))


def flexlink_package():
    """The flexlink Python package (`pip install .`), imported only by `check`: the other
    subcommands check the Pinocchio model alone."""
    import flexlink
    return flexlink


def rigid_table(fx, sc: Scene) -> np.ndarray:
    """flexlink's `rigid` rows of the scene as an array with the columns RIGID_COLUMNS."""
    cols = fx.rigid(fx.Scene.from_file(sc.path))
    missing = [c for c in RIGID_COLUMNS if c not in cols]
    if missing:
        raise ValueError(f"rigid() has no columns {missing}")
    return np.column_stack([np.asarray(cols[c], dtype=float) for c in RIGID_COLUMNS])


def check_rigid(sc: Scene, robot: PinRobot, fx, fails: Failures):
    """(a)–(d) of the brief on every row of flexlink's `rigid` (the package's, the same rows as
    `flexlink rigid`). Returns {column: max rel error}."""
    try:
        data = rigid_table(fx, sc)
    except Exception as e:  # noqa: BLE001 - report any error or malformed output as a failure
        fails.add(sc.stem, "rigid", "call", str(e)[:300])
        return {}
    T, m = sc.duration, sc.steps
    errs = {}
    if data.shape[0] != m + 1:
        fails.add(sc.stem, "rows", "-", f"{data.shape[0]} rows, expected steps + 1 = {m + 1}")
    t = data[:, 0]
    grid = np.arange(data.shape[0]) * (T / m)
    # scale of t: the duration T [s]
    errs["t"] = np.max(np.abs(t - grid)) / T
    chi, chid, chidd, pos, vel, acc, force = [], [], [], [], [], [], []
    for row in data:
        ti, q, qd, qdd = row[0], row[1:3], row[3:5], row[5:7]
        c, cd, cdd = sc.trajectory.eval(ti)
        p, v, a = robot.tip_motion(q, qd, qdd)
        fpin = robot.rnea(q, qd, qdd) + sc.joint_alpha * (robot.mass_matrix(q) @ qd)
        chi.append(c); chid.append(cd); chidd.append(cdd)
        pos.append(p); vel.append(v); acc.append(a); force.append(fpin)
    chi, chid, chidd, pos, vel, acc, force = map(np.array, (chi, chid, chidd, pos, vel, acc, force))
    # Scales: tip position, velocity, acceleration: max over the run of |χ|, |χ̇|, |χ̈| (Euclidean
    # norm, so both components share one scale and a coordinate that stays near 0 is not blown
    # up); forces: max over the run of |f_k| from Pinocchio, per column (f1 and f2 differ in unit
    # for PR and RP).
    checks = [
        ("tip_x", pos[:, 0], chi[:, 0], np.max(np.linalg.norm(chi, axis=1))),
        ("tip_y", pos[:, 1], chi[:, 1], np.max(np.linalg.norm(chi, axis=1))),
        ("tipd_x", vel[:, 0], chid[:, 0], np.max(np.linalg.norm(chid, axis=1))),
        ("tipd_y", vel[:, 1], chid[:, 1], np.max(np.linalg.norm(chid, axis=1))),
        ("tipdd_x", acc[:, 0], chidd[:, 0], np.max(np.linalg.norm(chidd, axis=1))),
        ("tipdd_y", acc[:, 1], chidd[:, 1], np.max(np.linalg.norm(chidd, axis=1))),
        ("f1", data[:, 7], force[:, 0], np.max(np.abs(force[:, 0]))),
        ("f2", data[:, 8], force[:, 1], np.max(np.abs(force[:, 1]))),
    ]
    for name, got, want, scale in checks:
        rel = np.abs(got - want) / max(scale, TINY)
        rel = np.where(np.isnan(rel), np.inf, rel)  # NaN always fails
        errs[name] = float(rel.max())
        if errs[name] > REL_TOL:
            i = int(np.argmax(rel))
            fails.add(sc.stem, name, f"t={t[i]:.6g}", f"rel {rel[i]:.3e} (flexlink "
                      f"{float(got[i])!r}, pinocchio {float(want[i])!r}, scale {scale:.3e})")
    if errs["t"] > REL_TOL:
        i = int(np.argmax(np.abs(t - grid)))
        fails.add(sc.stem, "t", f"row {i}",
                  f"t = {float(t[i])!r}, expected i*T/m = {float(grid[i])!r}")
    # Branch and bounds (SPEC §1): RR positive = θ2 ∈ (0, π) (sin θ2 > 0); PR positive =
    # sin(α0 + θ2) > 0; P joint 2: d2 ∈ [0, L2] to within rounding.
    if sc.config in ("RR", "PR"):
        ang = data[:, 2] + (sc.alpha0 if sc.config == "PR" else 0.0)
        sgn = 1.0 if sc.branch == "positive" else -1.0
        bad = np.where(sgn * np.sin(ang) <= 0.0)[0]
        errs["branch"] = float(len(bad))
        if len(bad):
            fails.add(sc.stem, "branch", f"t={t[bad[0]]:.6g}",
                      f"q2 = {float(data[bad[0], 2])!r} is not on the {sc.branch} branch")
    else:
        tol = 1e-12 * sc.L2
        bad = np.where((data[:, 2] < -tol) | (data[:, 2] > sc.L2 + tol))[0]
        errs["d2_bounds"] = float(len(bad))
        if len(bad):
            fails.add(sc.stem, "d2_bounds", f"t={t[bad[0]]:.6g}",
                      f"d2 = {float(data[bad[0], 2])!r} outside [0, {sc.L2}]")
    return errs


def golden_states(sc: Scene):
    """GOLDEN_STATES pseudo-random joint states (q, q̇, q̈), numpy default_rng (PCG64) seeded with
    [GOLDEN_SEED, crc32(stem)]: R joint angle uniform in [−π, π) rad; P joint 1 d1 uniform in
    [−0.5, 0.5) m; P joint 2 d2 uniform in [0, L2) m; q̇ uniform in [−2, 2), q̈ in [−5, 5)
    (rad/s, m/s; rad/s², m/s²). Drawn in that order per state: q1, q2, q̇1, q̇2, q̈1, q̈2."""
    rng = np.random.default_rng([GOLDEN_SEED, zlib.crc32(sc.stem.encode())])
    states = []
    for _ in range(GOLDEN_STATES):
        q1 = rng.uniform(-0.5, 0.5) if sc.config[0] == "P" else rng.uniform(-math.pi, math.pi)
        q2 = rng.uniform(0.0, sc.L2) if sc.config[1] == "P" else rng.uniform(-math.pi, math.pi)
        qd = rng.uniform(-2.0, 2.0, 2)
        qdd = rng.uniform(-5.0, 5.0, 2)
        states.append((np.array([q1, q2]), qd, qdd))
    return states


GOLDEN_METHOD = (
    f"{GOLDEN_STATES} states from numpy.random.default_rng([{GOLDEN_SEED}, zlib.crc32(stem)]) "
    "(PCG64); per state in this order: q1, q2, qd (2 values), qdd (2 values); an R joint angle "
    "uniform in [-pi, pi) rad, a P joint 1 d1 uniform in [-0.5, 0.5) m, a P joint 2 d2 uniform in "
    "[0, L2) m; qd uniform in [-2, 2), qdd uniform in [-5, 5) (SI)")


def check_matrices(sc: Scene, robot: PinRobot, fx, fails: Failures, n_states: int = 3):
    """flexlink's `Model.matrices` (the package's, `flexlink matrices` in one call) at u = 0, u̇ = 0 and the first golden states: joint block of M vs CRBA,
    coriolis[0:2] vs C·q̇ (RNEA without gravity), tip vs FK, and the joint blocks of K (0: the
    beam's strain energy does not depend on q) and D (α·M_jj with damping on the joints, else 0;
    β·K_jj = 0)."""
    n = sc.elements
    size = 2 * n + 4
    got = {"M": [], "coriolis": [], "tip": [], "D": [], "K": []}
    want = {"M": [], "coriolis": [], "tip": [], "D": [], "K": []}
    kscale = 0.0
    try:
        model = fx.Model(fx.Scene.from_file(sc.path))
    except Exception as e:  # noqa: BLE001
        fails.add(sc.stem, "matrices", "Model", str(e)[:300])
        return {}
    for k, (q, qd, _) in enumerate(golden_states(sc)[:n_states]):
        try:
            out = model.matrices(np.concatenate([q, np.zeros(size - 2)]),
                                 np.concatenate([qd, np.zeros(size - 2)]))
            M = np.array(out["M"], float)
            if M.shape != (size, size):
                raise ValueError(f"M is {M.shape}, expected ({size}, {size})")
            D = np.array(out["D"], float)
            K = np.array(out["K"], float)
            cor = np.array(out["coriolis"], float)
            tip = np.array(out["tip"], float)
        except Exception as e:  # noqa: BLE001
            fails.add(sc.stem, "matrices", f"state {k}", f"error or bad output: {e}")
            return {}
        Mp = robot.mass_matrix(q)
        got["M"].append(M[:2, :2]); want["M"].append(Mp)
        got["coriolis"].append(cor[:2]); want["coriolis"].append(robot.nle_no_gravity(q, qd))
        got["tip"].append(tip[:2]); want["tip"].append(robot.fk(q))
        got["D"].append(D[:2, :2]); want["D"].append(sc.joint_alpha * Mp)
        got["K"].append(K[:2, :2]); want["K"].append(np.zeros((2, 2)))
        kscale = max(kscale, float(np.abs(K).max()))
    # Scales, over the states checked: M and D: max |M_ij| of Pinocchio's joint block (D's joint
    # block is α·M_jj ≤ M_jj in size, and is compared on M's scale so that D = 0 vs 1e-30 passes);
    # coriolis: max |C·q̇|; tip: max |tip|; K: max |K_ij| of the whole K flexlink prints (its
    # elastic block), since K's joint block must vanish (the strain energy ½uᵀKu has no q).
    errs = {}
    mscale = max(np.abs(x).max() for x in want["M"])
    scales = {"M": mscale, "D": mscale,
              "coriolis": max(np.abs(x).max() for x in want["coriolis"]),
              "tip": max(np.linalg.norm(x) for x in want["tip"]),
              "K": kscale}
    for key in ("M", "coriolis", "tip", "D", "K"):
        worst, where = 0.0, 0
        for k, (g, w) in enumerate(zip(got[key], want[key])):
            scale = scales[key]
            e = float(np.max(np.abs(g - w))) / max(scale, TINY)
            e = math.inf if math.isnan(e) else e
            if e > worst:
                worst, where = e, k
        errs["mat_" + key] = worst
        if worst > REL_TOL:
            fails.add(sc.stem, "matrices." + key, f"state {where}",
                      f"rel {worst:.3e}: flexlink {got[key][where].tolist()} "
                      f"pinocchio {want[key][where].tolist()}")
    return errs


def cmd_check(args) -> int:
    try:
        fx = flexlink_package()
    except ImportError as e:
        print(f"error: the flexlink Python package is not installed ({e}): "
              f"`pip install .` at the repository root", file=sys.stderr)
        return 2
    scenes = select(args)
    fails = Failures()
    if not args.no_selftest:
        # the reference itself first: a wrong Pinocchio model must not pass or fail flexlink
        print("== selftest (Pinocchio model vs SymPy Lagrangian, closed forms, FD)")
        if cmd_selftest(args) != 0:
            fails.add("selftest", "pinocchio-model", "-", "the Pinocchio model failed its selftest")
        print("== golden/pinocchio up to date")
        for sc in scenes:
            problem = golden_stale(sc)
            if problem:
                fails.add(sc.stem, "golden", GOLDEN_DIR, problem)
        print("== flexlink against Pinocchio")
    for sc in scenes:
        robot = build_robot(sc)
        n_before = len(fails.items)
        errs = {}
        if sc.trajectory is not None and sc.steps:
            errs.update(check_rigid(sc, robot, fx, fails))
        errs.update(check_matrices(sc, robot, fx, fails))
        status = "ok  " if len(fails.items) == n_before else "FAIL"
        cols = " ".join(f"{k}={v:.1e}" if k not in ("branch", "d2_bounds")
                        else f"{k}={'ok' if v == 0 else int(v)}" for k, v in errs.items())
        print(f"{status} {sc.rel} [{sc.config}] {cols}")
    for scene, column, where, err in fails.items:
        print(f"FAIL {scene}: column {column} at {where}: {err}", file=sys.stderr)
    failed = {f[0] for f in fails.items} & {sc.stem for sc in scenes}
    print(f"{len(scenes) - len(failed)} passed, {len(failed)} failed")
    return 1 if fails.items else 0


# ---------------------------------------------------------------------------------------------
# golden: reference JSON for cargo test
# ---------------------------------------------------------------------------------------------

def golden_document(sc: Scene) -> dict:
    robot = build_robot(sc)
    states = []
    for q, qd, qdd in golden_states(sc):
        pos, vel, acc = robot.tip_motion(q, qd, qdd)
        M = robot.mass_matrix(q)
        states.append({
            "q": q.tolist(),
            "qd": qd.tolist(),
            "qdd": qdd.tolist(),
            "M": M.tolist(),
            "nle": robot.nle_no_gravity(q, qd).tolist(),
            "gravity": robot.gravity(q).tolist(),
            "rnea": robot.rnea(q, qd, qdd).tolist(),
            "joint_damping": (sc.joint_alpha * (M @ qd)).tolist(),
            "tip": pos.tolist(),
            "tip_jacobian": robot.jacobian(q).tolist(),
            "tip_velocity": vel.tolist(),
            "tip_acceleration": acc.tolist(),
        })
    return {
        "pin_version": pin.__version__,
        "numpy_version": np.__version__,
        "generated": datetime.date.today().isoformat(),
        "generator": "tools/pinocchio_check.py golden",
        "scene": sc.rel,
        "model": {
            "configuration": sc.config,
            "L1": sc.L1, "m1": sc.m1, "L2": sc.L2, "m2": sc.m2, "mb": sc.mb, "mt": sc.mt,
            "alpha0": sc.alpha0 if sc.config[0] == "P" else 0.0,
            "beta0": sc.beta0 if sc.config[1] == "P" else 0.0,
            "gravity": list(sc.gravity or (0.0, 0.0)),
            "joint_damping_alpha": sc.joint_alpha,
        },
        "fields": {
            "q, qd, qdd": "joint state (q1, q2) of SPEC §1 and its first two time derivatives (SI)",
            "M": "2x2 rigid mass matrix at q (Pinocchio CRBA, symmetrized)",
            "nle": "C(q, qd)·qd without gravity = rnea(q, qd, 0) - rnea(q, 0, 0)",
            "gravity": "generalized gravity force rnea(q, 0, 0) (0 without a scene gravity)",
            "rnea": "M·qdd + C·qd + gravity = rnea(q, qd, qdd)",
            "joint_damping": "alpha·M·qd if the scene damps the joints (damping.joints true), "
                             "else 0",
            "tip": "tip position chi(q) [m]",
            "tip_jacobian": "d chi / d q, rows x, y (LOCAL_WORLD_ALIGNED linear part)",
            "tip_velocity": "J·qd [m/s]",
            "tip_acceleration": "J·qdd + Jdot·qd [m/s^2] (Pinocchio classical acceleration)",
        },
        "states_method": GOLDEN_METHOD,
        "suggested_tolerance": "1e-12 relative to the largest |value| of the same field over "
                               "this file's states (both sides are exact up to rounding)",
        "states": states,
    }


# keys of a golden document that may differ between two runs of the same code on the same data
GOLDEN_VOLATILE = ("generated",)


def golden_stale(sc: Scene) -> str | None:
    """None if golden/pinocchio/<stem>.json equals what `golden` writes now (the date aside)."""
    path = REPO / GOLDEN_DIR / f"{sc.stem}.json"
    if not path.is_file():
        return f"{path.relative_to(REPO)} is missing: run `pinocchio_check.py golden`"
    have = json.loads(path.read_text())
    want = json.loads(json.dumps(golden_document(sc)))
    for key in GOLDEN_VOLATILE:
        have.pop(key, None)
        want.pop(key, None)
    if have != want:
        diff = sorted(k for k in set(have) | set(want) if have.get(k) != want.get(k))
        return (f"{path.relative_to(REPO)} differs from a fresh `golden` run in {diff}: "
                "regenerate it (and give the reason in the commit)")
    return None


def cmd_golden(args) -> int:
    out_dir = REPO / GOLDEN_DIR
    out_dir.mkdir(parents=True, exist_ok=True)
    for sc in select(args):
        doc = golden_document(sc)
        path = out_dir / f"{sc.stem}.json"
        path.write_text(json.dumps(doc, indent=1) + "\n")
        print(f"wrote {path.relative_to(REPO)} ({len(doc['states'])} states)")
    return 0


# ---------------------------------------------------------------------------------------------
# selftest: the Pinocchio model against the SPEC's energies and textbook cases
# ---------------------------------------------------------------------------------------------

def sympy_lagrangian(sc: Scene):
    """M(q), C(q, q̇)·q̇, g(q) and χ(q) from SPEC §1's energies by SymPy, with no Pinocchio:
    T = ½∫₀^L1 (m1/L1)|ṙ1(σ)|² dσ + ½∫₀^L2 m2|ṙ2(s)|² ds + ½ mt|χ̇|², V = −∫ρ g·r; material points
    r1(σ) = O + σ·e1 (P joint 1: O = (0, d1), e1 at α0; R: O = 0, e1 at θ1), and
    r2(s) = O1 + ξ(s)·e2 with ξ = s (R joint 2, e2 at α0+θ2 or θ1+θ2) or ξ = s − L2 + d2 (P joint 2,
    e2 at θ1+β0 or α0+β0); χ = r2(L2). Returns lambdified functions of (q1, q2, q1d, q2d)."""
    q1, q2, v1, v2, sig, s = sp.symbols("q1 q2 v1 v2 sigma s", real=True)
    # every parameter as the exact rational value of its double
    L1, L2, a0, b0, m1, m2, mt = (sp.Rational(x) for x in
                                  (sc.L1, sc.L2, sc.alpha0, sc.beta0, sc.m1, sc.m2, sc.mt))
    gx, gy = (sp.Rational(x) for x in (sc.gravity or (0.0, 0.0)))

    def e(a):
        return sp.Matrix([sp.cos(a), sp.sin(a)])

    if sc.config[0] == "P":
        base, e1 = sp.Matrix([0, q1]), e(a0)
    else:
        base, e1 = sp.Matrix([0, 0]), e(q1)
    r1 = base + sig * e1
    o1 = base + L1 * e1
    ang1 = a0 if sc.config[0] == "P" else q1
    if sc.config[1] == "R":
        e2, xi = e(ang1 + q2), s
    else:
        e2, xi = e(ang1 + b0), s - L2 + q2
    r2 = o1 + xi * e2
    tip = r2.subs(s, L2)
    qs, vs = sp.Matrix([q1, q2]), sp.Matrix([v1, v2])

    def vel(r):
        return r.jacobian(qs) * vs

    T = (sp.Rational(1, 2) * (m1 / L1) * sp.integrate(vel(r1).dot(vel(r1)), (sig, 0, L1))
         + sp.Rational(1, 2) * m2 * sp.integrate(vel(r2).dot(vel(r2)), (s, 0, L2))
         + sp.Rational(1, 2) * mt * vel(tip).dot(vel(tip)))
    g = sp.Matrix([gx, gy])
    V = -((m1 / L1) * sp.integrate(g.dot(r1), (sig, 0, L1))
          + m2 * sp.integrate(g.dot(r2), (s, 0, L2)) + mt * g.dot(tip))
    M = sp.hessian(T, vs)
    Mdot_v = sp.Matrix([sum(sp.diff(M[i, j], qs[k]) * vs[k] * vs[j]
                            for j in range(2) for k in range(2)) for i in range(2)])
    quad = (vs.T * M * vs)[0, 0]
    Cv = Mdot_v - sp.Rational(1, 2) * sp.Matrix([sp.diff(quad, x) for x in qs])
    G = sp.Matrix([sp.diff(V, x) for x in qs])
    args = (q1, q2, v1, v2)
    return {k: sp.lambdify(args, v.tolist(), "math")
            for k, v in {"M": M, "Cv": Cv, "G": G, "tip": tip, "J": tip.jacobian(qs)}.items()}


def closed_form_M(sc: Scene, q):
    """Textbook mass matrices (brief): RR and PP; None for the others."""
    L1, L2, m1, mb, mt = sc.L1, sc.L2, sc.m1, sc.mb, sc.mt
    if sc.config == "RR":
        c2 = math.cos(q[1])
        m11 = m1 * L1**2 / 3 + mb * (L1**2 + L2**2 / 3 + L1 * L2 * c2) \
            + mt * (L1**2 + L2**2 + 2 * L1 * L2 * c2)
        m12 = mb * (L2**2 / 3 + L1 * L2 * c2 / 2) + mt * (L2**2 + L1 * L2 * c2)
        m22 = mb * L2**2 / 3 + mt * L2**2
        return np.array([[m11, m12], [m12, m22]])
    if sc.config == "PP":
        s = math.sin(sc.alpha0 + sc.beta0)
        return np.array([[m1 + mb + mt, (mb + mt) * s], [(mb + mt) * s, mb + mt]])
    return None


def closed_form_tip(sc: Scene, q):
    """χ(q) from the paper's appendix H01·H12 (SPEC §1 reading of the mis-typeset RR and PP)."""
    L1, L2, a0, b0 = sc.L1, sc.L2, sc.alpha0, sc.beta0
    c = sc.config
    if c == "RR":
        th1, th2 = q
        return np.array([L1 * math.cos(th1) + L2 * math.cos(th1 + th2),
                         L1 * math.sin(th1) + L2 * math.sin(th1 + th2)])
    if c == "PR":
        d1, th2 = q
        return np.array([L1 * math.cos(a0) + L2 * math.cos(a0 + th2),
                         d1 + L1 * math.sin(a0) + L2 * math.sin(a0 + th2)])
    if c == "RP":
        th1, d2 = q
        return np.array([L1 * math.cos(th1) + d2 * math.cos(th1 + b0),
                         L1 * math.sin(th1) + d2 * math.sin(th1 + b0)])
    d1, d2 = q
    return np.array([L1 * math.cos(a0) + d2 * math.cos(a0 + b0),
                     d1 + L1 * math.sin(a0) + d2 * math.sin(a0 + b0)])


def rel_err(a, b, scale=None):
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = scale if scale is not None else max(np.abs(b).max(), TINY)
    e = float(np.max(np.abs(a - b))) / max(s, TINY)
    return math.inf if math.isnan(e) else e


def cmd_selftest(args) -> int:
    """Pinocchio model and API use against independent computations, on every scene's robot at
    its golden states. Each comparison is relative to the largest |value| of that quantity over
    the scene's states (the same "scale over the run" rule as `check`), floored at TINY."""
    scenes = select(args)
    bad = []
    z = np.zeros(2)
    for sc in scenes:
        robot = build_robot(sc)
        lag = sympy_lagrangian(sc)
        pairs = {}  # name -> (list of Pinocchio values, list of reference values, tolerance)

        def add(name, got, want, tol=EXACT_TOL):
            g, w, _ = pairs.setdefault(name, ([], [], tol))
            g.append(np.asarray(got, float))
            w.append(np.asarray(want, float))

        for q, qd, qdd in golden_states(sc):
            a4 = (q[0], q[1], qd[0], qd[1])
            M = robot.mass_matrix(q)
            # (1) SymPy Lagrangian of SPEC §1's energies (no Pinocchio in it)
            add("sympy.M", M, lag["M"](*a4))
            add("sympy.Cv", robot.nle_no_gravity(q, qd), np.ravel(lag["Cv"](*a4)))
            add("sympy.G", robot.gravity(q), np.ravel(lag["G"](*a4)))
            add("sympy.tip", robot.fk(q), np.ravel(lag["tip"](*a4)))
            add("sympy.J", robot.jacobian(q), lag["J"](*a4))
            # (2) textbook closed forms: RR and PP mass matrices, the appendix's H01·H12 tip
            Mc = closed_form_M(sc, q)
            if Mc is not None:
                add("closed.M", M, Mc)
            add("closed.tip", robot.fk(q), closed_form_tip(sc, q))
            # (3) Pinocchio against itself: CRBA column by column from RNEA,
            #     M e_i = rnea(q, 0, e_i) − rnea(q, 0, 0), and rnea = M q̈ + C q̇ + g
            add("crba_vs_rnea", np.column_stack(
                [robot.rnea(q, z, np.eye(2)[i]) - robot.gravity(q) for i in range(2)]), M)
            add("rnea_split", robot.rnea(q, qd, qdd),
                M @ qdd + robot.nle_no_gravity(q, qd) + robot.gravity(q))
            # (4) the API use of `check`: frame Jacobian vs central FD of FK; frame velocity vs
            #     J q̇; classical acceleration vs central FD of J(q(t)) q̇(t) along
            #     q(t) = q + q̇ t + ½ q̈ t²
            J = robot.jacobian(q)
            add("fd.J", J, np.column_stack(
                [(robot.fk(q + FD_STEP * e) - robot.fk(q - FD_STEP * e)) / (2 * FD_STEP)
                 for e in np.eye(2)]), FD_TOL)
            _, vel, acc = robot.tip_motion(q, qd, qdd)
            add("J_qd", vel, J @ qd)

            def v_at(h, q=q, qd=qd, qdd=qdd):
                return robot.jacobian(q + qd * h + 0.5 * qdd * h * h) @ (qd + qdd * h)
            add("fd.acc", acc, (v_at(FD_STEP) - v_at(-FD_STEP)) / (2 * FD_STEP), FD_TOL)
        # (5) trajectory derivatives (closed form or SymPy) vs central FD of χ and χ̇
        if sc.trajectory is not None and sc.duration:
            tr = sc.trajectory
            for t in np.linspace(0.05 * sc.duration, 0.95 * sc.duration, 7):
                _, cd, cdd = tr.eval(t)
                (p0, p1, _), (m0, m1, _) = tr.eval(t + FD_STEP), tr.eval(t - FD_STEP)
                add("fd.chid", cd, (p0 - m0) / (2 * FD_STEP), FD_TOL)
                add("fd.chidd", cdd, (p1 - m1) / (2 * FD_STEP), FD_TOL)
            ok, text = workspace_report(sc)
            if not ok:
                bad.append(f"{sc.stem} workspace: {text}")
        worst = {}
        for name, (got, want, tol) in pairs.items():
            scale = max(float(np.abs(w).max()) for w in want)
            if name == "sympy.G" and sc.gravity is None:
                scale = 1.0  # no gravity: g(q) must be 0 to within TINY·REL, absolutely
            errs = [float(np.abs(g - w).max()) / max(scale, TINY) for g, w in zip(got, want)]
            errs = [math.inf if math.isnan(e) else e for e in errs]
            worst[name] = max(errs)
            if not worst[name] <= tol:
                k = int(np.argmax(errs))
                bad.append(f"{sc.stem} {name} (sample {k}): {worst[name]:.3e} > {tol:.0e}: "
                           f"pinocchio {got[k].tolist()} reference {want[k].tolist()}")
        print(f"{sc.rel} [{sc.config}] " + " ".join(f"{k}={v:.1e}" for k, v in worst.items()))
    # expression parser: precedence and safety
    for src, want in (("-t^2", -4.0), ("2^3^2", 512.0), ("2^-t", 0.25), ("ln(exp(t))", 2.0),
                      ("min(t, 1) + max(t, 1)", 3.0), ("abs(-t) * pi", 2 * math.pi),
                      ("sqrt(t^2) / 2", 1.0), ("tan(0)", 0.0), (3, 3.0)):
        got = float(parse_expr(src).subs(T_SYM, 2))
        if abs(got - want) > 1e-15 * max(1.0, abs(want)):
            bad.append(f"parse_expr({src!r}) at t=2 = {got}, expected {want}")
    for src in ("__import__('os')", "t.real", "[t]", "t if t else 1", "f(t)", "2t", "t % 2", "e"):
        try:
            parse_expr(src)
            bad.append(f"parse_expr accepted {src!r}")
        except (ValueError, SyntaxError):
            pass
    for b in bad:
        print("FAIL", b, file=sys.stderr)
    print(f"selftest: {len(scenes)} scenes, pin {pin.__version__}, numpy {np.__version__}, "
          f"sympy {sp.__version__}: {'ok' if not bad else f'{len(bad)} failures'}")
    return 1 if bad else 0


def cmd_workspace(args) -> int:
    status = 0
    for sc in select(args):
        if sc.trajectory is None or not sc.duration:
            print(f"skip {sc.rel}: no trajectory")
            continue
        ok, text = workspace_report(sc)
        print(f"{'ok  ' if ok else 'FAIL'} {sc.rel} [{sc.config}] {text}")
        status |= 0 if ok else 1
    return status


def select(args) -> list[Scene]:
    if getattr(args, "scenes", None):
        return [load_scene(Path(p)) for p in args.scenes]
    return all_scenes()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("command", nargs="?", default="check",
                    choices=["check", "golden", "selftest", "workspace"])
    ap.add_argument("--scene", dest="scenes", action="append",
                    help="only this scene file (repeatable); default golden/scenes/*.toml and "
                         "golden/scenes/pinocchio/*.toml")
    ap.add_argument("--no-selftest", action="store_true",
                    help="check: skip the selftest and the golden-freshness test")
    args = ap.parse_args(argv)
    return {"check": cmd_check, "golden": cmd_golden, "selftest": cmd_selftest,
            "workspace": cmd_workspace}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
