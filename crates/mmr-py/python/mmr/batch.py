"""Batch runs: many scenarios or random worlds through any :class:`concurrent.futures.Executor`.

:func:`run` takes jobs, each a seed (``int``: the random world of :func:`mmr.generate_world`,
what ``mmr world SEED`` writes), a :class:`mmr.Scenario` or the path of a scenario file, and
runs each through the whole pipeline (decompose, plan, simulate: what ``mmr run`` does) on
an executor. It returns one record per job, in job order: a flat dict with the same keys
for every job (:data:`FIELDS`), ready for ``pandas.DataFrame(records)``.

The executor is any ``concurrent.futures.Executor``; by default a local process pool with
one process per core. A Dask cluster or Ray run the same script unchanged::

    import mmr.batch

    records = mmr.batch.run(range(100))                      # local process pool

    from dask.distributed import Client
    with Client("tcp://scheduler:8786") as client:           # or Client(LocalCluster())
        records = mmr.batch.run(range(100), client.get_executor())


(a Ray-backed ``Executor`` is used the same way).

The work of a job is the module-level function :func:`run_job` on a picklable :class:`Job`
(a seed or the scenario's YAML text, never a file path), so the workers need ``mmr``
installed but no shared files. ``out_dir`` (a directory every worker can write, e.g. a
shared file system on a cluster) also keeps each run's files: ``OUT_DIR/<files>/scenario.yaml``
and ``run.json`` (what ``mmr run`` writes; ``mmr render`` reads it), ``files`` being the
record's name of that sub-directory.

A run whose planner finds no path has ``outcome`` ``"no_path"`` and the planner's message in
``error``; any other error of the core in a run is ``outcome`` ``"error"``. Errors in the
jobs themselves (an unreadable file, a bad ``world_class``) raise before anything runs.
The run itself is deterministic: two batches of the same jobs give the same records except
for the wall-clock times in :data:`TIMING_FIELDS`.

With the default process pool, a script that calls :func:`run` at import time needs the
usual ``if __name__ == "__main__":`` guard (the workers start by the ``forkserver`` method,
safe next to the core's threads).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import re
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import _mmr

# The figures of run.json's `summary` that a record carries, under the same names.
_SUMMARY_FIELDS = (
    "final_time_s",
    "time_to_goal_s",
    "final_goal_distance_m",
    "min_static_margin_m",
    "min_dynamic_margin_m",
    "max_grasp_residual",
    "horizons",
    "switches_held",
    "switches_straddled",
    "switches_at_steps_only",
    "rti_converged",
    "replans",
    "newton_iterations_mean",
    "newton_iterations_max",
    "sqp_iterations_mean",
    "sqp_iterations_max",
    "solve_min_s",
    "solve_mean_s",
    "solve_median_s",
    "solve_max_s",
    "solve_sd_s",
    "solve_per_factorisation_median_s",
    "rti_converged_max_s",
)

FIELDS: tuple[str, ...] = (
    "index",
    "seed",
    "scenario",
    "robots",
    "certificate",
    "outcome",
    "reached",
    "error",
    "path_length_m",
    "horizons_converged",
    "horizons_feasible",
    "horizons_failed",
    *_SUMMARY_FIELDS,
    "offline_s",
    "files",
)
"""The keys of every record, in order:

* ``index``: the job's position; ``seed``: the world seed (``None`` for a scenario);
  ``scenario``: the scenario's name; ``robots``: team size; ``certificate``: for a random
  world whether a route provably exists (``"exists"``, ``"blocked"``, ``"unknown"``), else
  ``None``;
* ``outcome``: ``"reached_goal"``, ``"collision"``, ``"stopped"``, ``"timeout"`` (the
  simulation's), ``"no_path"`` (the planner found none) or ``"error"``; ``reached``:
  ``outcome == "reached_goal"`` (always a bool); ``error``: the message of a ``no_path`` or ``error``;
* ``path_length_m``: the global plan's path; ``horizons_converged`` / ``_feasible`` /
  ``_failed``: the horizons by status; then run.json's ``summary`` figures under their names
  (margins in m, the smallest over the run; solve times per horizon in s);
* ``offline_s``: wall time of the decomposition and the global plan (s);
* ``files``: the run's sub-directory of ``out_dir`` (``None`` without ``out_dir``).

Figures a run did not get to (a ``no_path`` has no simulation) are ``None``.
"""

TIMING_FIELDS: frozenset[str] = frozenset(
    {
        "solve_min_s",
        "solve_mean_s",
        "solve_median_s",
        "solve_max_s",
        "solve_sd_s",
        "solve_per_factorisation_median_s",
        "rti_converged_max_s",
        "offline_s",
    }
)
"""The fields that are wall-clock times: the only ones that differ between two runs of the
same job."""


@dataclass(frozen=True)
class Job:
    """One run of a batch, as sent to a worker: the random world of ``seed`` drawn from
    ``world_class`` when ``scenario_yaml`` is ``None``, else that scenario."""

    index: int
    seed: int | None
    scenario_yaml: str | None
    origin: str
    world_class: Mapping[str, Any] | None = None


def _input_error(argument: str, message: str) -> _mmr.InputError:
    error = _mmr.InputError(f"argument `{argument}`: {message}")
    error.kind = "invalid_argument"
    error.argument = argument
    return error


def jobs(
    items: Iterable[int | _mmr.Scenario | str | os.PathLike[str]],
    world_class: Mapping[str, Any] | None = None,
) -> list[Job]:
    """The jobs of ``items`` (see :func:`run`). Scenario files are read and validated here,
    raising :class:`mmr.ScenarioError`; a bad ``world_class`` raises :class:`mmr.InputError`
    naming its field."""
    # validated once, up front; the workers get it with every default filled in
    full_class = None if world_class is None else _mmr.world_class(dict(world_class))
    out: list[Job] = []
    for index, item in enumerate(items):
        if isinstance(item, _mmr.Scenario):
            out.append(Job(index, None, item.to_yaml(), item.name))
        elif isinstance(item, (str, os.PathLike)):
            scenario = _mmr.Scenario.from_file(item)
            out.append(Job(index, None, scenario.to_yaml(), os.fspath(item)))
        elif isinstance(item, bool) or not hasattr(item, "__index__"):
            raise _input_error(
                f"jobs[{index}]",
                f"expected a seed (int), an mmr.Scenario or a scenario file path, got a {type(item).__name__}",
            )
        else:
            seed = item.__index__()
            if seed < 0:
                raise _input_error(f"jobs[{index}]", f"a seed must be a non-negative int, got {seed}")
            out.append(Job(index, seed, None, f"seed {seed}", full_class))
    return out


def _directory_name(job: Job, name: str) -> str:
    label = f"seed-{job.seed}" if job.seed is not None else re.sub(r"[^A-Za-z0-9._-]+", "_", name)
    return f"{job.index:04d}-{label}"


def run_job(job: Job, out_dir: str | None = None) -> dict[str, Any]:
    """Runs one job (in a worker) and returns its record (:data:`FIELDS`); with ``out_dir``
    also writes its ``scenario.yaml`` and ``run.json`` there."""
    record: dict[str, Any] = dict.fromkeys(FIELDS)
    record["index"] = job.index
    record["seed"] = job.seed
    record["reached"] = False
    if job.scenario_yaml is not None:
        scenario = _mmr.Scenario.from_yaml(job.scenario_yaml, job.origin)
    elif job.seed is not None:
        try:
            world = _mmr.generate_world(job.seed, None if job.world_class is None else dict(job.world_class))
        except _mmr.MmrError as e:  # a class whose room cannot hold the team drawn
            record["outcome"], record["error"] = "error", str(e)
            return record
        scenario = world.scenario
        record["certificate"] = world.certificate_kind
    else:
        raise _input_error("job", "a job needs a seed or a scenario_yaml")
    record["scenario"] = scenario.name
    record["robots"] = scenario.n_robots
    directory: Path | None = None
    if out_dir is not None:
        name = _directory_name(job, scenario.name)
        directory = Path(out_dir) / name
        directory.mkdir(parents=True, exist_ok=True)
        (directory / "scenario.yaml").write_text(scenario.to_yaml(), encoding="utf-8")
        record["files"] = name
    started = time.perf_counter()
    try:
        regions = _mmr.decompose(scenario)
        plan = _mmr.plan(scenario, regions)
    except _mmr.PlanningError as e:
        record["outcome"] = "no_path" if e.kind in ("no_path", "endpoint_infeasible") else "error"
        record["error"] = str(e)
        return record
    except _mmr.MmrError as e:
        record["outcome"], record["error"] = "error", str(e)
        return record
    record["offline_s"] = time.perf_counter() - started
    record["path_length_m"] = plan.path_length_m
    try:
        simulation = _mmr.simulate(scenario, regions, plan)
    except _mmr.MmrError as e:
        record["outcome"], record["error"] = "error", str(e)
        return record
    summary = simulation.summary
    record["outcome"] = simulation.outcome
    record["reached"] = simulation.outcome == "reached_goal"
    (
        record["horizons_converged"],
        record["horizons_feasible"],
        record["horizons_failed"],
    ) = summary["status_counts"]
    for field in _SUMMARY_FIELDS:
        record[field] = summary[field]
    if directory is not None:
        simulation.save(directory / "run.json")
    return record


def run(
    items: Iterable[int | _mmr.Scenario | str | os.PathLike[str]],
    executor: concurrent.futures.Executor | None = None,
    *,
    out_dir: str | os.PathLike[str] | None = None,
    world_class: Mapping[str, Any] | None = None,
    max_workers: int | None = None,
) -> list[dict[str, Any]]:
    """Runs every job of ``items`` on ``executor`` and returns their records in job order.

    ``items``: seeds (``int``: random worlds drawn from ``world_class``, a dict of the
    fields of ``mmr campaign --class``, ``None`` for the default class), :class:`mmr.Scenario`
    objects or scenario file paths, mixed as you like. ``executor``: any
    ``concurrent.futures.Executor`` (a Dask ``Client.get_executor()``, a Ray executor, a
    thread pool: the core releases the GIL); ``None``: a process pool of ``max_workers``
    processes (default: the cores), shut down at the end. ``out_dir``: also keep every run's
    files there (see the module docs)."""
    batch = jobs(items, world_class)
    out = None if out_dir is None else os.fspath(out_dir)
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    if executor is not None:
        return _gather(executor, batch, out)
    context = multiprocessing.get_context("forkserver")
    with concurrent.futures.ProcessPoolExecutor(max_workers=max_workers, mp_context=context) as pool:
        return _gather(pool, batch, out)


def _gather(executor: concurrent.futures.Executor, batch: list[Job], out_dir: str | None) -> list[dict[str, Any]]:
    futures = [executor.submit(run_job, job, out_dir) for job in batch]
    return [future.result() for future in futures]
