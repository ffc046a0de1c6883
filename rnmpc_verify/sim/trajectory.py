"""One closed-loop run as arrays (:class:`Trajectory`), and its file: ``STEM.npz`` + ``STEM.json``.

The JSON half is a :class:`rnmpc_verify.documents.trajectory.TrajectoryDocument` (versioned,
validated on reading); the arrays are those of :data:`ARRAY_DOC`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..control.base import Circle
from ..documents.trajectory import ARRAY_DOC, EventDoc, SolverStats, TrajectoryDocument
from ..errors import SimulationError

__all__ = ["ARRAY_DOC", "Event", "Trajectory", "load_trajectory"]

#: arrays stored as codes into a list of names in the JSON document
_CODED = {"status_code": ("status", "status_names"), "stage_code": ("stage", "stage_names")}


@dataclass(frozen=True)
class Event:
    t: float
    kind: str
    detail: str = ""


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Trajectory:
    """One closed-loop run. Arrays as in :data:`ARRAY_DOC`; see :meth:`save`."""

    controller: str
    world: str
    design_name: str
    t: np.ndarray
    states: np.ndarray
    disturbance: np.ndarray
    clearance: np.ndarray
    altimeter: np.ndarray
    waypoint: np.ndarray
    t_ctrl: np.ndarray
    states_ctrl: np.ndarray
    inputs: np.ndarray
    solve_time: np.ndarray
    status: tuple[str, ...]
    plans: np.ndarray
    plan_inputs: np.ndarray
    circles: np.ndarray
    waypoint_reach_t: np.ndarray
    events: tuple[Event, ...]
    end_reason: str
    waypoints: tuple[tuple[float, float], ...]
    dt: float
    info: dict = field(default_factory=dict)
    stage: tuple[str, ...] = ()  # what produced each input ("" unknown)
    solves: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    solver_time: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def completed(self) -> bool:
        """True when every waypoint was reached."""
        return bool(np.all(np.isfinite(self.waypoint_reach_t)))

    def circles_at(self, k: int) -> tuple[Circle, ...]:
        rows = self.circles[self.circles[:, 0] == k] if self.circles.size else self.circles
        return tuple(Circle(float(r[1]), float(r[2]), float(r[3])) for r in rows)

    def solver_stats(self) -> SolverStats:
        """The run's :class:`SolverStats` (from the per-call arrays and the events)."""
        from .metrics import solver_stats

        return solver_stats(self)

    def document(self) -> TrajectoryDocument:
        """The JSON half of the file (:class:`TrajectoryDocument`)."""
        from .. import __version__

        return TrajectoryDocument(
            toolkit_version=__version__,
            controller=self.controller,
            world=self.world,
            design_name=self.design_name,
            end_reason=self.end_reason,
            completed=self.completed,
            dt=self.dt,
            waypoints=[(x, z) for x, z in self.waypoints],
            status_names=sorted(set(self.status)),
            stage_names=sorted(set(self.stage)),
            events=[EventDoc(t=e.t, kind=e.kind, detail=e.detail) for e in self.events],
            solver=self.solver_stats(),
            info=_plain(self.info),
        )

    def save(self, directory: str | Path, stem: str = "trajectory") -> tuple[Path, Path]:
        """Write ``STEM.npz`` (arrays) and ``STEM.json`` (the :class:`TrajectoryDocument`)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        doc = self.document()
        arrays = {k: getattr(self, k) for k in ARRAY_DOC if k not in _CODED}
        arrays["status_code"] = _codes(self.status, doc.status_names)
        arrays["stage_code"] = _codes(self.stage, doc.stage_names)
        npz = d / f"{stem}.npz"
        np.savez_compressed(npz, **arrays)
        js = d / f"{stem}.json"
        js.write_text(doc.model_dump_json(indent=2) + "\n", encoding="utf-8")
        return npz, js


def _codes(names: tuple[str, ...], table: list[str]) -> np.ndarray:
    return np.array([table.index(s) for s in names], dtype=np.int64)


def _plain(o: Any) -> Any:
    """``info`` as plain JSON values (numpy scalars and arrays, tuples)."""
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, np.generic):
        return o.item()
    return o


def load_trajectory(directory: str | Path, stem: str = "trajectory") -> Trajectory:
    """Read a trajectory written by :meth:`Trajectory.save` (the document is validated)."""
    from ..documents.files import load_json

    d = Path(directory)
    try:
        # a regular file within the size limit, no duplicate key, bounded nesting (one guard)
        doc = TrajectoryDocument.model_validate(load_json(d / f"{stem}.json", SimulationError))
        with np.load(d / f"{stem}.npz") as npz:
            arr = {k: npz[k] for k in ARRAY_DOC}
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(document)"
        raise SimulationError(f"trajectory {d / stem}.json: {where}: {first['msg']}") from None
    except (OSError, ValueError, KeyError) as exc:
        raise SimulationError(f"cannot read trajectory {d / stem}.{{npz,json}}: {exc}") from None
    coded: dict[str, Any] = {}  # Trajectory fields by name (tuples of names)
    for key, (attr, names_key) in _CODED.items():
        names = getattr(doc, names_key)
        codes = arr[key]
        if codes.size and not (0 <= int(codes.min()) and int(codes.max()) < len(names)):
            raise SimulationError(f"trajectory {d / stem}.npz: {key} indexes past {names_key}")
        coded[attr] = tuple(names[i] for i in codes)
    return Trajectory(
        controller=doc.controller,
        world=doc.world,
        design_name=doc.design_name,
        **{k: arr[k] for k in ARRAY_DOC if k not in _CODED},
        **coded,
        events=tuple(Event(e.t, e.kind, e.detail) for e in doc.events),
        end_reason=doc.end_reason,
        waypoints=tuple((x, z) for x, z in doc.waypoints),
        dt=doc.dt,
        info=doc.info,
    )
