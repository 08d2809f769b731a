"""The Ray backend of ``tsrrlca reproduce --ray ADDRESS`` on a local Ray instance.

``run_jobs(..., ray_address="local")`` starts a one-machine Ray itself (the address ``local``
is what ``tsrrlca reproduce --ray local`` passes on). Its results must be those of the serial
run, in job order, with ``on_done`` called once per job; the Prolog jobs prove that Ray's
worker processes find SWI-Prolog through the venv's record (``SWI_HOME_DIR`` is removed from
the environment Ray starts with, so no worker inherits it from this process).
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import ray

from tsrrlca.errors import TsrrlcaError
from tsrrlca.experiments.reproduce import Job, run_jobs
from tsrrlca.pipeline import goal_in_robot_frame
from tsrrlca.relational.count import count_rstates
from tsrrlca.relational.prolog import bridge, find_swipl
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map


@pytest.fixture(scope="module")
def local_ray() -> Iterator[str]:
    """The address of a local Ray that ``run_jobs`` starts; shut down after the module."""
    if ray.is_initialized():
        ray.shutdown()
    bridge()  # this process's Prolog first, so the serial runs here do not set SWI_HOME_DIR again
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("SWI_HOME_DIR", raising=False)
        mp.setenv("RAY_USAGE_STATS_ENABLED", "0")
        try:
            yield "local"
        finally:
            ray.shutdown()


def project_jobs() -> list[Job]:
    """Small real jobs: r-state counts through the Prolog bridge, and a pure computation.

    The first job sleeps, so that later jobs finish before it on two workers and the results
    have to be put back in job order.
    """
    world = bundled_map("map1")
    starts = [world.starts[name] for name in sorted(world.starts)]
    goal = world.goals["crossing"]
    return [
        (time.sleep, (0.5,)),
        (count_rstates, (world, starts[:2], goal, None)),
        (goal_in_robot_frame, (Pose(1.0, 2.0, 0.5), (4.0, 6.0))),
        (count_rstates, (world, starts[2:], world.goals["lab"], None)),
        (goal_in_robot_frame, (Pose(-3.0, 0.0, -2.0), goal)),
    ]


def test_ray_results_equal_the_serial_run_in_job_order(local_ray: str) -> None:
    jobs = project_jobs()
    serial_calls: list[tuple[int, Any]] = []
    serial = run_jobs(jobs, 1, None, lambda i, r: serial_calls.append((i, r)))
    ray_calls: list[tuple[int, Any]] = []
    on_ray = run_jobs(jobs, 1, local_ray, lambda i, r: ray_calls.append((i, r)))

    assert ray.is_initialized()
    assert "SWI_HOME_DIR" not in os.environ  # so Ray's workers did not inherit it
    assert on_ray == serial
    assert serial_calls == list(enumerate(serial))
    assert sorted(i for i, _ in ray_calls) == list(range(len(jobs)))
    assert {i: r for i, r in ray_calls} == dict(enumerate(serial))
    # The Prolog jobs did evaluate r-states: every pose counted, with its place.
    for result, count in ((on_ray[1], 2), (on_ray[3], len(jobs[3][1][1]))):
        assert result.map_name == "map1"
        assert result.poses == count
        assert sum(result.poses_per_place.values()) == count
    distance, bearing = on_ray[2]
    assert distance == pytest.approx(5.0)  # a 3-4-5 triangle from (1, 2) to (4, 6)
    assert bearing == pytest.approx(math.atan2(4.0, 3.0) - 0.5)  # robot heading 0.5 rad


def worker_prolog() -> tuple[int, str | None, str]:
    """In the process that runs it: its pid, ``SWI_HOME_DIR`` once the bridge is up, and the
    home directory the embedded SWI-Prolog reports."""
    home = bridge().query_once("current_prolog_flag(home, Home)")["Home"]
    return os.getpid(), os.environ.get("SWI_HOME_DIR"), str(home)


def test_ray_workers_find_swi_prolog_from_the_venv_record(local_ray: str) -> None:
    this_file = sys.modules[__name__]  # not importable in the workers: pickled by value
    ray.cloudpickle.register_pickle_by_value(this_file)
    try:
        answers = run_jobs([(worker_prolog, ())] * 3, 1, local_ray, lambda i, r: None)
    finally:
        ray.cloudpickle.unregister_pickle_by_value(this_file)
    expected = find_swipl().home.resolve()
    for pid, swi_home_dir, prolog_home in answers:
        assert pid != os.getpid()
        assert swi_home_dir is not None
        assert Path(swi_home_dir).resolve() == expected
        assert Path(prolog_home).resolve() == expected


def test_missing_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` raise ImportError
    done: list[int] = []
    with pytest.raises(TsrrlcaError, match=r"pip install 'tsrrlca\[ray\]'"):
        run_jobs([(os.getpid, ())], 1, "local", lambda i, r: done.append(i))
    assert done == []
