"""Type stubs of flexlink's native module (units: SI; arrays: numpy float64 unless stated)."""

from os import PathLike
from typing import Any, Callable, Optional, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Progress = Callable[[int, int], object]
"""progress(done, total): grid steps, or iterations of the stable or horizon solver."""

__version__: str

class Scene:
    """A scene file (SPEC §3), read and checked as the CLI reads it."""

    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> "Scene":
        """Reads a scene; ValueError naming the key and the file on bad input."""
    @staticmethod
    def from_str(text: str, source: str = "<string>") -> "Scene":
        """Reads a scene from TOML text; `source` names it in errors."""
    @property
    def source(self) -> str: ...
    def check(self) -> dict[str, Any]:
        """`flexlink check --json`: coordinates, terms included and left out."""

class Model:
    """The flexible model of a scene: Q = [q1, q2, u1 … u_{2n+2}], size 2n + 4."""

    def __init__(self, scene: Scene) -> None: ...
    @property
    def dofs(self) -> int:
        """2n + 4 (2 for the rigid robot)."""
    def matrices(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> dict[str, Any]:
        """`flexlink matrices` at (q, q̇), each of size 2n + 4: "M", "K", "D" ((2n+4, 2n+4)),
        "coriolis" (C·Q̇, (2n+4,)), "tip" ([x, y] m), "dofs" (names), "active" (int64 indices
        of the free coordinates)."""

def rigid(scene: Scene) -> dict[str, Array]:
    """`flexlink rigid`: columns t [s], q1, q2 [m or rad], q1d, q2d, q1dd, q2dd, f1, f2 [N or N·m]."""

def simulate(
    scene: Scene,
    forces: Union[None, str, PathLike[str], dict[str, Any], Array] = None,
    substeps: Optional[int] = None,
    interp: str = "hold",
    progress: Optional[Progress] = None,
) -> dict[str, Any]:
    """`flexlink simulate`: columns t, q1, q2, q1d, q2d, f1, f2, tip_x, tip_y [m], w_tip [m],
    slope_tip [rad], energy [J]; "summary" (steps_written, steps_total, substeps, and "stopped"
    where the run stopped early) and "warnings".
    `forces`: a CSV path, a dict with "t", "f1", "f2" (an inverse result) or an (N, 3) array."""

def inverse(
    scene: Scene, solver: Optional[str] = None, progress: Optional[Progress] = None
) -> dict[str, Any]:
    """`flexlink inverse --solver SOLVER` ("stable", default, "horizon" or "bisection"): columns
    t, q1, q2, q1_rigid, q2_rigid, f1, f2, f1_rigid, f2_rigid, tip_x, tip_y, w_tip, slope_tip,
    delta [m], tip_error [m], iterations (the stable inverse's rows from t = -T_pre to
    T + T_post); "summary" (the --json dict), "warnings", "pre" (the horizon solver's
    pre-actuation forces t, f1, f2)."""

def modes(scene: Scene, q1: Optional[float] = None, q2: Optional[float] = None) -> dict[str, Array]:
    """`flexlink modes`: "omega" [rad/s] and "hz", ascending, joints locked at (q1, q2)."""

def paper_check() -> list[dict[str, Any]]:
    """`flexlink paper-check --json`: entries with "name", "status", the paper's and the
    derived value."""
