"""The robot executing a participant's final plan, rendered in a separate process.

``navexplain.sim.execution.execute_plan`` takes a few seconds of CPU (PyBullet's renderer
holds the interpreter), so the server hands it to one worker process (spawned, so it
shares nothing with the server's threads) as soon as the participant's last instance is
rated, and the GIF is usually ready when they have answered the closing items. The run's
files are written to a temporary folder and renamed into ``<folder>/<participant id>/``,
so a GIF that exists is complete; a server restarted before a GIF was finished renders it
again on the participant's next page.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.pool
import os
import shutil
import threading
from pathlib import Path

__all__ = ["GifRenderer", "render_final_run"]


def render_final_run(protocol_source: str, instance_id: str, preference: dict[str, str],
                     seed: int, folder: str) -> str:
    """Plan ``instance_id`` for ``preference``, execute it with ``seed``; the GIF's path.

    Runs in the worker process: it loads the protocol again (a map is rebuilt there, not
    pickled) and writes ``trace.json``, ``narration.txt`` and ``run.gif`` into ``folder``.
    """
    from navexplain.explanation import Preference
    from navexplain.planning import GridMDP, solve
    from navexplain.sim.execution import execute_plan
    from navexplain.sim.study.protocol import load_protocol

    grid_map = load_protocol(protocol_source).instance(instance_id).grid_map
    chosen = Preference.parse(grid_map=grid_map, **preference)
    plan = solve(GridMDP(grid_map), chosen.objective)
    final, partial = Path(folder), Path(f"{folder}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    execute_plan(plan, chosen, partial, seed, gif=True)
    os.replace(partial, final)
    return str(final / "run.gif")


class GifRenderer:
    """One worker process that renders final runs; at most one job per participant.

    Args:
        protocol_source: the protocol's name or file, as given to ``serve``.
        folder: where each participant's run folder goes.
    """

    def __init__(self, protocol_source: str, folder: Path) -> None:
        self._source = protocol_source
        self.folder = folder
        self._pool = multiprocessing.get_context("spawn").Pool(1)
        self._pending: dict[int, multiprocessing.pool.AsyncResult] = {}
        self._lock = threading.Lock()

    def gif_path(self, participant_id: int) -> Path:
        """Where the participant's GIF is once it is rendered."""
        return self.folder / str(participant_id) / "run.gif"

    def failed(self, participant_id: int) -> str:
        """Why the participant's rendering failed, or "" (none failed or none ran)."""
        with self._lock:
            job = self._pending.get(participant_id)
        if job is None or not job.ready() or job.successful():
            return ""
        try:
            job.get()
        except Exception as error:  # the worker's exception, re-raised here
            return f"{type(error).__name__}: {error}"
        return ""

    def request(self, participant_id: int, instance_id: str, preference: dict[str, str],
                seed: int) -> None:
        """Render the participant's final run unless it exists or is being rendered."""
        with self._lock:
            if participant_id in self._pending or self.gif_path(participant_id).is_file():
                return
            self.folder.mkdir(parents=True, exist_ok=True)
            self._pending[participant_id] = self._pool.apply_async(
                render_final_run, (self._source, instance_id, preference, seed,
                                   str(self.folder / str(participant_id))))

    def close(self) -> None:
        """Stop the worker at once (a job under way is redone after a restart)."""
        self._pool.terminate()
        self._pool.join()
