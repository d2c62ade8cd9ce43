"""The Python package `flexlink` (SPEC §5) against the `flexlink` binary it is built from: the
same results bit for bit on the golden scenes (matrices, rigid, simulate, inverse, modes,
paper_check), ValueError with the CLI's message, numpy arrays of the documented shapes and
dtypes, a progress callback, and the GIL released during a run.

Run by tools/test.sh after `pip install .`: `pytest tests/python`; the binary is
target/release/flexlink, or $FLEXLINK_BIN.
"""

import csv
import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import flexlink

REPO = Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXLINK_BIN", str(REPO / "target" / "release" / "flexlink"))
SCENES = REPO / "golden" / "scenes"
TABLE_2 = ["cpr.toml", "crp.toml", "rr.toml", "pp.toml"]
RIGID = TABLE_2 + sorted(p.name for p in (SCENES / "pinocchio").glob("*.toml"))


def scene_path(name: str) -> Path:
    return SCENES / name if (SCENES / name).exists() else SCENES / "pinocchio" / name


def cli(*args, ok=True):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    if ok:
        assert r.returncode == 0, r.stderr
    return r


def read_csv(path: Path) -> dict:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return {h: np.array([float(r[k]) for r in rows[1:]]) for k, h in enumerate(rows[0])}


def assert_same_columns(got: dict, want: dict):
    """Every CSV column equal to the last bit (the CSV's text reads back to the same f64)."""
    for name, col in want.items():
        assert name in got, name
        assert got[name].dtype == np.float64, name
        assert got[name].shape == col.shape, name
        assert np.array_equal(got[name], col), name


def short_scene(tmp_path: Path, name: str, duration: str, steps: str) -> Path:
    text = (SCENES / name).read_text()
    solver = text[text.index("[solver]"):]
    short = solver
    for line in solver.splitlines():
        if line.startswith("duration"):
            short = short.replace(line, f"duration = {duration}")
        if line.startswith("steps"):
            short = short.replace(line, f"steps = {steps}")
    p = tmp_path / name
    p.write_text(text.replace(solver, short))
    return p


@pytest.mark.parametrize("name", RIGID)
def test_matrices_equal_the_cli(name, tmp_path):
    path = scene_path(name)
    model = flexlink.Model(flexlink.Scene.from_file(path))
    rng = np.random.default_rng(7)
    n = model.dofs
    q, qd = rng.uniform(-0.3, 0.3, n), rng.uniform(-1.0, 1.0, n)
    q[1] = abs(q[1]) + 0.1  # a P joint 2 inside [0, L2]
    got = model.matrices(q, qd)
    state = tmp_path / "state.json"
    state.write_text(json.dumps({"q": q.tolist(), "qd": qd.tolist()}))
    want = json.loads(cli("matrices", path, "--state", state).stdout)
    for key in ("M", "K", "D"):
        assert got[key].dtype == np.float64 and got[key].shape == (n, n)
        assert np.array_equal(got[key], np.array(want[key])), key
    assert np.array_equal(got["coriolis"], np.array(want["coriolis"]))
    assert np.array_equal(got["tip"], np.array(want["tip"]))
    assert got["dofs"] == want["dofs"]
    assert got["active"].dtype == np.int64
    assert got["active"].tolist() == want["active"]


@pytest.mark.parametrize("name", RIGID)
def test_rigid_equals_the_cli(name, tmp_path):
    path = scene_path(name)
    out = tmp_path / "rigid.csv"
    cli("rigid", path, "-o", out)
    assert_same_columns(flexlink.rigid(flexlink.Scene.from_file(path)), read_csv(out))


@pytest.mark.parametrize("name", TABLE_2)
def test_simulate_equals_the_cli(name, tmp_path):
    path = SCENES / name
    out = tmp_path / "sim.csv"
    cli("simulate", path, "-o", out)
    sim = flexlink.simulate(flexlink.Scene.from_file(path))
    assert_same_columns(sim, read_csv(out))
    summary = sim["summary"]
    assert "stopped" not in summary
    assert summary["steps_written"] == summary["steps_total"] == len(sim["t"]) - 1
    assert isinstance(summary["substeps"], int) and isinstance(sim["warnings"], list)


def test_inverse_bisection_stops_like_the_cli(tmp_path):
    path = SCENES / "cpr.toml"
    out = tmp_path / "inv.csv"
    r = cli("inverse", path, "--solver", "bisection", "--json", "-o", out, ok=False)
    assert r.returncode == 1
    want = json.loads(r.stdout.strip().splitlines()[-1])
    inv = flexlink.inverse(flexlink.Scene.from_file(path), solver="bisection")
    assert_same_columns(inv, read_csv(out))
    got = inv["summary"]
    for key in set(want) - {"wall_s"}:
        assert got[key] == want[key], key
    assert got["stopped"] and got["stopped"] in r.stderr


@pytest.mark.parametrize("solver", [None, "horizon"])
def test_inverse_stable_and_horizon_and_their_replays_equal_the_cli(tmp_path, solver):
    path = short_scene(tmp_path, "cpr.toml", "0.2", "20")
    out = tmp_path / "inv.csv"
    args = [] if solver is None else ["--solver", solver]
    want = json.loads(
        cli("inverse", path, *args, "--json", "-o", out).stdout.strip().splitlines()[-1]
    )
    scene = flexlink.Scene.from_file(path)
    inv = flexlink.inverse(scene, solver=solver)
    assert_same_columns(inv, read_csv(out))
    got = inv["summary"]
    assert got["solver"] == (solver or "stable") and "stopped" not in got
    if solver is None:
        # the stable inverse's rows start before the path: the replay starts there too
        assert inv["t"][0] < 0 and got["pre_actuation"] > 0 and got["zeros"]
        # its cost in replays is a ratio of wall times
        got["stable"].pop("replays")
        want["stable"].pop("replays")
    for key in set(want) - {"wall_s"}:
        assert got[key] == want[key], key
    # the forces replay through simulate, from the dict as from the CSV
    k = got["substeps"]
    replay = tmp_path / "replay.csv"
    cli("simulate", path, "--forces", out, "--substeps", k, "-o", replay)
    sim = flexlink.simulate(scene, forces=inv, substeps=k)
    assert_same_columns(sim, read_csv(replay))
    rows = np.column_stack([inv["t"], inv["f1"], inv["f2"]])
    assert_same_columns(flexlink.simulate(scene, forces=rows, substeps=k), read_csv(replay))
    assert_same_columns(flexlink.simulate(scene, forces=str(out), substeps=k), read_csv(replay))
    # the replay is the solver's own run: the tip to rounding
    assert np.max(np.abs(sim["tip_x"] - inv["tip_x"])) < 1e-9


@pytest.mark.parametrize("name", TABLE_2)
def test_modes_equal_the_cli(name):
    path = SCENES / name
    want = json.loads(cli("modes", path).stdout)
    got = flexlink.modes(flexlink.Scene.from_file(path))
    assert np.array_equal(got["omega"], np.array(want["omega"]))
    assert np.array_equal(got["hz"], np.array(want["hz"]))
    assert np.all(np.diff(got["omega"]) > 0)


def test_paper_check_equals_the_cli():
    want = json.loads(cli("paper-check", "--json").stdout)
    got = flexlink.paper_check()
    assert got == want
    assert sum(e["status"] == "mismatch" for e in got) == 13


BAD = {
    "negative length": ("length = 0.8", "length = -0.8"),
    "unknown key": ("[payload]", "[payload]\ncolour = 1"),
    "unused angle": ("alpha0 = 0.0", "alpha0 = 0.0\nbeta0 = 0.1"),
    "bad solver value": ("kappa = 3", "kappa = -3"),
    "bad expression": ('kind = "circle"', 'kind = "expr"\nx = "0.5 + sin("\ny = "0"'),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_scene_is_a_value_error_with_the_clis_message(case, tmp_path):
    old, new = BAD[case]
    text = (SCENES / "cpr.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    r = cli("check", path, ok=False)
    message = r.stderr.strip().removeprefix("flexlink: error: ")
    with pytest.raises(ValueError) as e:
        flexlink.Model(flexlink.Scene.from_file(path))
    assert str(e.value) == message
    assert "bad.toml" in message and "key `" in message


def test_array_likes_are_taken_as_numpy_users_pass_them():
    """Slices, strides, int and float32 arrays and lists of lists convert to float64 (a copy
    where needed): each gives what the contiguous float64 array gives."""
    scene = flexlink.Scene.from_file(SCENES / "cpr.toml")
    model = flexlink.Model(scene)
    n = model.dofs
    q = np.zeros(n)
    q[:2] = [0.1, 1.0]
    want = model.matrices(q, np.zeros(n))
    strided = np.zeros(2 * n)
    strided[::2] = q
    as_ints = np.zeros(n, dtype=np.int64)
    for args in [(strided[::2], np.zeros(n)), (q.astype(np.float32).astype(np.float64), as_ints),
                 (q.tolist(), [0] * n)]:
        got = model.matrices(*args)
        assert np.array_equal(got["M"], want["M"])
    inv = flexlink.rigid(scene)  # the rigid forces over [0, T], columns t, f1, f2, ...
    rows = np.column_stack([inv["t"], inv["f1"], inv["f2"], inv["q1"]])
    contiguous = {"t": inv["t"], "f1": inv["f1"], "f2": inv["f2"]}
    want = flexlink.simulate(scene, forces=contiguous)
    for forces in [{"t": rows[:, 0], "f1": rows[:, 1], "f2": rows[:, 2]},
                   rows[:, :3],
                   rows[:, :3].tolist(),
                   {"t": inv["t"].tolist(), "f1": inv["f1"].astype(np.float32), "f2": inv["f2"]}]:
        got = flexlink.simulate(scene, forces=forces)
        assert np.array_equal(got["t"], want["t"])
    f32 = flexlink.simulate(scene, forces=contiguous | {"f1": inv["f1"].astype(np.float32)})
    assert np.max(np.abs(f32["q1"] - want["q1"])) < 1e-3
    with pytest.raises(ValueError, match="expected a 1-D array of numbers"):
        model.matrices("not numbers", np.zeros(n))


def test_bad_requests_are_value_errors(tmp_path):
    scene = flexlink.Scene.from_file(SCENES / "cpr.toml")
    model = flexlink.Model(scene)
    with pytest.raises(ValueError, match="state `q` has 3 values"):
        model.matrices(np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="solver"):
        flexlink.inverse(scene, solver="newton")
    with pytest.raises(ValueError, match="interp"):
        flexlink.simulate(scene, interp="cubic")
    with pytest.raises(ValueError, match="forces"):
        flexlink.simulate(scene, forces={"t": [0.0, 1.0], "f1": [0.0, 0.0]})
    with pytest.raises(ValueError, match="the forces cover t = 0"):
        flexlink.simulate(scene, forces=np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="not a finite number"):
        flexlink.modes(scene, q1=float("nan"))
    with pytest.raises(ValueError):
        flexlink.Scene.from_str("configuration = 'XX'")


def test_a_simulation_that_stops_returns_its_rows_and_the_reason(tmp_path):
    # d2_push drives link 2 out of its hub: the CLI stops with exit 1 and the rows it has.
    path = SCENES / "extreme" / "d2_push.toml"
    out = tmp_path / "push.csv"
    r = cli("simulate", path, "-o", out, ok=False)
    assert r.returncode == 1
    sim = flexlink.simulate(flexlink.Scene.from_file(path))
    assert_same_columns(sim, read_csv(out))
    stopped = sim["summary"]["stopped"]
    assert "ran out of link" in stopped and stopped in r.stderr


def test_progress_is_reported(tmp_path):
    scene = flexlink.Scene.from_file(short_scene(tmp_path, "cpr.toml", "0.2", "20"))
    seen = []
    inv = flexlink.inverse(scene, progress=lambda done, total: seen.append((done, total)))
    assert seen and all(0 <= done <= total for done, total in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    steps = []
    flexlink.simulate(scene, progress=lambda done, total: steps.append((done, total)))
    assert steps[-1] == (20, 20)
    # the stable inverse's rows: the 20 steps of the path and its windows
    s = inv["summary"]
    assert s["steps_written"] == s["steps_total"] > 20


def test_the_gil_is_released_during_a_run(tmp_path):
    # The solve runs in a thread with no Python code in it; the main thread keeps counting.
    # Were the GIL held through the solve, the count would stall for its whole duration.
    scene = flexlink.Scene.from_file(short_scene(tmp_path, "cpr.toml", "0.5", "50"))
    done = threading.Event()
    worker = threading.Thread(target=lambda: (flexlink.inverse(scene), done.set()))
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1
        done.wait(0.001)
    worker.join()
    assert ticks > 20, ticks
