"""Run a campaign on ``dask.distributed``: a LocalCluster (one single-threaded worker process per
core) by default, or an existing scheduler given its address; the same code either way.

Batches. Dask runs batches of rows (:func:`run_batch`, :func:`batch_size`: about four per worker,
at most :data:`MAX_BATCH` rows), not single runs: a worker runs a batch's rows one after the other
with the same per-row task, so the rows are the unbatched rows (the digests too), and a finished
batch's rows are streamed to disk together.

Faults. A scheduler that does not answer within :data:`CONNECT_TIMEOUT_S` is an
:class:`~rnmpc_verify.errors.RnmpcError` (exit 2). A worker that dies while running a row has the
row's batch re-run elsewhere by the scheduler (up to dask's ``allowed-failures``); the row records how
many times that happened (``retries``, from the scheduler's ``suspicious`` count of the task) and a
``worker_lost`` event. A row whose task fails for good (``KilledWorker`` or an exception outside
the run) is an error row, never a lost one. Ctrl-C (KeyboardInterrupt) stops submitting, writes
every finished row into ``rows.parquet`` and re-raises; ``--resume`` runs the rows still missing.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import RnmpcError
from .adversarial import ADVERSARIAL_DISTRIBUTION, adversarial_scenarios
from .adversarial import FAMILY as ADVERSARIAL_FAMILY
from .rows import error_row, run_row
from .scenario import DISTRIBUTION, UNCHARTED_DISTRIBUTION, Scenario, draw_scenario, draw_uncharted
from .specs import specifications, waypoint_time_bounds
from .store import FORMAT, META_FILE, CampaignStore, load_meta, load_rows

#: the ``--uncharted`` families: bump fields of the design's [world.unknown] class, at its limit or
#: 1.5 times outside it (:func:`.scenario.draw_uncharted`)
UNCHARTED_FAMILIES = ("uncharted", "uncharted_outside")

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "CampaignPlan",
    "campaign_metadata",
    "design_digest",
    "plan_campaign",
    "connect",
    "execute",
    "CampaignRun",
    "CONNECT_TIMEOUT_S",
    "RowTask",
    "run_batch",
    "batch_size",
    "MAX_BATCH",
]

#: seconds to wait for a scheduler given by address
CONNECT_TIMEOUT_S = 5.0
#: the most rows one dask task runs
MAX_BATCH = 8
_ADDRESS = re.compile(r"^(tcp|tls|inproc|ws|wss|ucx)://[^\s/]+(:\d+)?$|^[A-Za-z0-9_.\-\[\]:]+:\d+$")

RowTask = Callable[..., dict]


@dataclass(frozen=True)
class CampaignPlan:
    """What a campaign runs: the rows to run and the metadata written to ``campaign.json``."""

    directory: Path
    meta: dict[str, Any]
    scenarios: tuple[tuple[int, Scenario], ...]  # (row, scenario) still to run
    done: int  # rows already in the directory


def design_digest(raw: dict) -> str:
    """sha256 of a design's canonical JSON: campaign.json's ``design_sha256``."""
    import hashlib

    return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()


def campaign_metadata(
    design: Design, n: int, seed: int, controllers: tuple[str, ...], reading: str, family: str = "random"
) -> dict[str, Any]:
    """What ``campaign.json`` holds (see :mod:`.store`)."""
    from .. import __version__

    raw = design.raw
    sha = design_digest(raw)
    return {
        "format": FORMAT,
        "version": __version__,
        "campaign_id": f"{design.name}-{seed}-{sha[:12]}",
        "design_name": design.name,
        "design_sha256": sha,
        "design_raw": raw,
        "seed": int(seed),
        "scenarios": int(n),
        "controllers": list(controllers),
        "reading": reading,
        "family": family,
        "distribution": _distribution(family),
        "specifications": [
            {"name": s.name, "formula": s.formula, "meaning": s.meaning}
            for s in specifications(design, reading)
        ],
        "waypoint_time_bounds_s": list(waypoint_time_bounds(design)),
        "rows": "row = scenario index * len(controllers) + controller position; falsifier rows follow",
    }


def _distribution(family: str) -> dict[str, Any]:
    if family == "random":
        return DISTRIBUTION
    if family in UNCHARTED_FAMILIES:  # the random family's heave and start under the bumps
        return {**DISTRIBUTION, **UNCHARTED_DISTRIBUTION}
    return ADVERSARIAL_DISTRIBUTION


def plan_campaign(
    design: Design,
    directory: str | Path,
    *,
    scenarios: int,
    seed: int,
    controllers: tuple[str, ...],
    reading: str = "structural",
    resume: bool = False,
    family: str = "random",
) -> CampaignPlan:
    """Check the target directory and list the rows to run (all of them, or the missing ones);
    ``family``: "random" (i.i.d. scenarios, :mod:`.scenario`), "adversarial_heave"
    (:mod:`.adversarial`), or "uncharted" / "uncharted_outside" (i.i.d. bump fields of the design's
    [world.unknown] class, :func:`.scenario.draw_uncharted`)."""
    families = ("random", ADVERSARIAL_FAMILY, *UNCHARTED_FAMILIES)
    if family not in families:
        raise RnmpcError(f"campaign family must be one of {', '.join(families)}; got {family!r}")
    if family in UNCHARTED_FAMILIES and design.world.unknown is None:
        raise RnmpcError(
            "--uncharted: the design has no [world.unknown] (the class of uncharted terrain to draw "
            "bumps from); add one, e.g. max_slope_deg and max_height"
        )
    if family in UNCHARTED_FAMILIES:
        _bumps_stay_below_the_surface(design, family)
    d = Path(directory)
    meta = campaign_metadata(design, scenarios, seed, controllers, reading, family)
    done_rows: set[int] = set()
    if resume:
        old = load_meta(d)
        # rows scored by other specifications would not be one sample: refuse to mix them
        for key in ("design_sha256", "seed", "controllers", "reading", "specifications", "family"):
            if old.get(key, "random" if key == "family" else None) != meta[key]:
                what = (
                    "other STL specifications (another toolkit version?)"
                    if key == "specifications"
                    else f"{key} = {old.get(key)!r}, not {meta[key]!r}"
                )
                raise RnmpcError(
                    f"--resume {d}: the campaign there has {what}; resume with the same arguments"
                )
        if scenarios < old["scenarios"]:
            raise RnmpcError(
                f"--resume {d}: the campaign there has {old['scenarios']} scenarios; "
                f"--scenarios {scenarios} would drop some"
            )
        meta = {**old, "scenarios": int(scenarios)}
        done_rows = {int(r["row"]) for r in load_rows(d)}
    elif d.exists() and (not d.is_dir() or any(d.iterdir())):
        raise RnmpcError(
            f"-o {d}: exists and is not empty; choose a new directory, or add --resume to "
            "continue the campaign there"
        )
    todo = []
    fixed = (
        {c: adversarial_scenarios(design, scenarios, seed, c) for c in controllers}
        if family == ADVERSARIAL_FAMILY
        else {}
    )
    outside = family == "uncharted_outside"
    for i in range(scenarios):
        for j, c in enumerate(controllers):
            row = i * len(controllers) + j
            if row in done_rows:
                continue
            if fixed:
                scn = fixed[c][i]
            elif family in UNCHARTED_FAMILIES:
                scn = draw_uncharted(design, seed, i, c, outside)
            else:
                scn = draw_scenario(design, seed, i, c)
            todo.append((row, scn))
    return CampaignPlan(d, meta, tuple(todo), len(done_rows))


def _bumps_stay_below_the_surface(design: Design, family: str) -> None:
    """Refuse, before any row, a class whose bumps can lift the chart's seabed to the surface
    (every row's world would be invalid: a run of errors, not a sample)."""
    from ..sim import make_world
    from .scenario import uncharted_class

    un = design.world.unknown
    if un is None:
        return
    _, height = uncharted_class(design, family == "uncharted_outside")
    shallowest = float(make_world(design).seabed_z.min())  # z down: the least depth
    if height >= shallowest:
        scale = "1.5 times [world.unknown].max_height" if family == "uncharted_outside" else "its max_height"
        raise RnmpcError(
            f"--uncharted: [world.unknown].max_height = {un.max_height:g} m: bumps "
            f"of {height:g} m ({scale}) would lift the chart's shallowest seabed, {shallowest:g} m "
            "deep, to the surface; every uncharted world would be invalid (use a height below it)"
        )


def connect(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    """(client, cluster): a new LocalCluster (cluster is None for an existing scheduler)."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        if not _ADDRESS.match(scheduler):
            raise RnmpcError(f"--scheduler {scheduler!r}: not a scheduler address (e.g. tcp://host:8786)")
        try:
            return Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False), None
        except (OSError, TimeoutError) as exc:
            raise RnmpcError(
                f"--scheduler {scheduler}: no scheduler answered within "
                f"{CONNECT_TIMEOUT_S:.0f} s ({type(exc).__name__})"
            ) from None
    n = workers if workers is not None else (os.cpu_count() or 1)
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    )
    try:
        return Client(cluster, set_as_default=False), cluster
    except BaseException:
        cluster.close()
        raise


def check_workers(client: Any) -> None:
    """Refuse workers whose floating-point code paths differ from this process's (numpy's dispatch,
    OpenBLAS's kernels: rnmpc_verify._numerics): their rows would not re-run to the same digest
    here. A worker of an external scheduler that imported numpy before rnmpc_verify is uncapped."""
    from .._numerics import _cap, fingerprint

    here = fingerprint()
    try:
        there = client.run(fingerprint)
    except Exception as exc:  # a worker without rnmpc-verify, or one that died
        raise RnmpcError(
            f"dask workers: their floating-point settings could not be read ({exc!r:.120})"
        ) from None
    odd = {w: fp for w, fp in there.items() if tuple(fp) != here}
    if odd:
        w, fp = sorted(odd.items())[0]
        env = " ".join(f"{k}={v!r}" for k, v in _cap().items())
        raise RnmpcError(
            f"dask worker {w}: numpy's loops and OpenBLAS's kernels there are {fp}, here {here}: its rows "
            f"would not re-run here to the same digest; start the workers with {env or 'the same settings'}"
        )


def _suspicious(key: str, dask_scheduler: Any = None) -> int:
    ts = dask_scheduler.tasks.get(key)
    return 0 if ts is None else int(ts.suspicious)


@dataclass
class CampaignRun:
    """What :func:`execute` did (mutable while it runs; returned at the end)."""

    rows_written: int = 0
    errors: int = 0
    retried: int = 0
    wall_s: float = 0.0
    run_s: list[float] = field(default_factory=list)

    @property
    def scenarios_per_s(self) -> float:
        return self.rows_written / self.wall_s if self.wall_s > 0 else math.nan


def run_batch(
    task: RowTask, campaign_id: str, design_raw: dict, rows: list[tuple[int, dict]], reading: str
) -> list[dict]:
    """The rows of one batch, one after the other in this worker (``task`` per row, as unbatched:
    the same rows); what dask runs, so that the scheduler and the client handle one task and one
    result per batch rather than per run."""
    return [task(campaign_id, row, design_raw, scn_row, reading) for row, scn_row in rows]


def batch_size(rows: int, workers: int) -> int:
    """Rows per dask task: about four batches per worker (so the last batches still balance the
    load), at most :data:`MAX_BATCH` (a finished batch is what reaches the disk)."""
    if workers < 1:
        return 1
    return max(1, min(MAX_BATCH, rows // (4 * workers)))


def execute(
    plan: CampaignPlan,
    client: Any,
    *,
    task: RowTask = run_row,
    progress: Callable[[int, int], None] | None = None,
    extra: Iterable[tuple[int, Scenario]] = (),
    batch: int | None = None,
) -> CampaignRun:
    """Run the plan's rows (and ``extra`` rows) on ``client`` in batches of ``batch`` rows (default
    :func:`batch_size` for the client's workers), streaming them to ``plan.directory``."""
    from distributed import as_completed

    d = plan.directory
    d.mkdir(parents=True, exist_ok=True)
    (d / META_FILE).write_text(json.dumps(plan.meta, indent=1) + "\n", encoding="utf-8")
    store = CampaignStore(d)
    meta = plan.meta
    rows = list(plan.scenarios) + list(extra)
    if batch is None:
        batch = batch_size(len(rows), len(client.nthreads()))
    if not (isinstance(batch, int) and batch >= 1):
        raise RnmpcError(f"campaign batch size must be an integer >= 1; got {batch!r}")
    by_key: dict[str, list[tuple[int, Scenario]]] = {}
    futures = []
    for i in range(0, len(rows), batch):
        part = rows[i : i + batch]
        key = f"rows-{meta['campaign_id']}-{part[0][0]}-{len(part)}-{time.time_ns()}"
        by_key[key] = part
        futures.append(
            client.submit(
                run_batch,
                task,
                meta["campaign_id"],
                meta["design_raw"],
                [(row, scn.to_row()) for row, scn in part],
                meta["reading"],
                key=key,
                pure=False,
            )
        )
    run = CampaignRun()
    t0 = time.perf_counter()
    total = plan.done + len(rows)
    try:
        for fut in as_completed(futures, loop=client.loop):
            part = by_key[fut.key]
            lost = client.run_on_scheduler(_suspicious, fut.key)
            try:
                results = fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker etc.: error rows, never lost ones
                why = f"{type(exc).__name__}: {exc}"
                results = [error_row(meta["campaign_id"], row, scn, why, retries=lost) for row, scn in part]
            for res in results:
                if lost:
                    res = _lost(res, lost)
                    run.retried += 1
                run.errors += int(bool(res["error"]))
                store.append(res)
                run.rows_written += 1
                run.run_s.append(float(res["wall_s"]))
                if progress is not None:
                    progress(plan.done + run.rows_written, total)
            fut.release()
    finally:
        for f in futures:
            if not f.done():
                f.cancel()
        run.wall_s = time.perf_counter() - t0
        with _sigint_deferred():
            store.consolidate()
    return run


def _lost(res: dict, lost: int) -> dict:
    """The row of a batch whose worker died ``lost`` times before the batch finished elsewhere."""
    ev = json.loads(res["events_json"])
    ev["counts"]["worker_lost"] = ev["counts"].get("worker_lost", 0) + lost
    ev["first"].insert(
        0,
        {"t": 0.0, "kind": "worker_lost", "detail": f"a worker died running this row {lost} time(s); re-run"},
    )
    return {**res, "retries": lost, "events_json": json.dumps(ev), "n_events": res["n_events"] + lost}


@contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Ctrl-C waits until the block is done, then interrupts (why: a Ctrl-C that lands while the
    finished rows are being consolidated would leave no rows.parquet; outside the main thread,
    where no handler can be set, the block runs as it is)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = signal.signal(signal.SIGINT, lambda sig, frame: got.append(sig))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if got:
        raise KeyboardInterrupt
