"""The orbit analysis's map evaluations on worker processes (``orchestrator.workers``, the sweep's supervised
workers): the columns of a Jacobian at once, one share per core.

Each worker builds the scenario's co-simulation once (``orbit_run.open_section_map``, as the analysis does)
and, per task, restores the saved crossing it is sent (``master_state.to_bytes``: every FMU's serialized
state and the master's own) and evaluates its share of the points. The same binaries, the same state and the
same calls give the same numbers, bit for bit, as evaluating in the analysis's own process
(``tests/test_orbit.py``). A worker that dies (a foreign FMU that crashes) ends the analysis with an error
naming how; the analysis's own process is not touched.
"""

from __future__ import annotations

import multiprocessing
import queue
from typing import Any

import numpy as np

from orchestrator import master_state
from orchestrator.orbit_map import Crossing, NoOrbit, OrbitError, Saved, SectionMap
from orchestrator.workers import Worker, death

_open: dict[tuple[Any, ...], SectionMap] = {}  # in a worker: the co-simulation of each scenario it was sent


def evaluate_points(scenario: str, sets: list[str], controllers: list[str], data: bytes, last: Any,
                    points: list[np.ndarray], crossings: int) -> list[tuple[Any, ...]]:
    """In a worker: P at each point from the saved crossing ``data``; ("ok", x, time, grid phase) or
    ("no orbit", reason, time, state) per point."""
    from orchestrator.orbit_run import open_section_map

    key = (scenario, tuple(sets), tuple(controllers))
    smap = _open.get(key)
    if smap is None:
        smap = _open[key] = open_section_map(scenario, sets, controllers)[1]
    state = master_state.from_bytes(smap.master, data)
    saved = Saved(state, last, Crossing(state.at[0], np.zeros(len(smap.names)), 0.0))
    out: list[tuple[Any, ...]] = []
    try:
        for x in points:
            try:
                smap.restore(saved, x)
                crossing = smap.walk(crossings)
                out.append(("ok", crossing.x, crossing.time, crossing.grid_phase))
            except NoOrbit as exc:
                out.append(("no orbit", exc.reason, exc.time, exc.state))
    finally:
        state.free()
    return out


class MapPool:
    """Worker processes evaluating the map for one scenario (with its --set and --controller arguments)."""

    def __init__(self, scenario: str, sets: list[str], controllers: list[str], workers: int) -> None:
        context = multiprocessing.get_context("spawn")
        self.results = context.Queue()
        self.args = (scenario, list(sets), list(controllers))
        self.workers = [Worker(context, self.results) for _ in range(workers)]
        for worker in self.workers:
            worker.start()

    def evaluate(self, smap: SectionMap, saved: Saved, points: list[np.ndarray]) -> list[Crossing]:
        """P at every point from ``saved``, in order; raises the first point's NoOrbit, or OrbitError when a
        worker died."""
        data = master_state.to_bytes(saved.state)
        shares = [list(part) for part in np.array_split(np.arange(len(points)), len(self.workers)) if len(part)]
        for index, (worker, share) in enumerate(zip(self.workers, shares)):
            worker.give(share, index, "orchestrator.orbit_parallel:evaluate_points",
                        (*self.args, data, saved.last, [points[i] for i in share], smap.spec["period"]))
        answers: dict[int, list[tuple[Any, ...]]] = {}
        while len(answers) < len(shares):
            try:
                index, answer = self.results.get(timeout=0.2)
                answers[index] = answer
                self.workers[index].job = None
                continue
            except queue.Empty:
                pass
            for worker in self.workers:
                if worker.job is not None and not worker.alive():
                    raise OrbitError(f"a worker evaluating the Poincaré map {death(worker.process.exitcode)}; "
                                     "run with --workers 1 to see the failure in this process")
        smap.evaluations += len(points)
        out: list[Crossing] = []
        for index in range(len(shares)):
            for item in answers[index]:
                if item[0] != "ok":
                    raise NoOrbit(item[1], item[2], item[3])
                out.append(Crossing(time=item[2], x=np.asarray(item[1]), grid_phase=item[3]))
        return out

    def close(self) -> None:
        for worker in self.workers:
            worker.stop(kill=worker.job is not None)
