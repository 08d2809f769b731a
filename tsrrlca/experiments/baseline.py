"""Running the flat baseline (:mod:`tsrrlca.learning.flat_bc`) on a task, measured like a policy.

The robot reads its sensors and the goal as it perceives it, the k-nearest-neighbour model gives
the command, the simulator executes it; the run is recorded as a
:class:`~tsrrlca.control.executor.RunResult` (mode ``flat``) so that it is saved, measured and
drawn exactly as the TS-RRLCA runs are.
"""

from __future__ import annotations

import time

import numpy as np

from tsrrlca.control.executor import ExecutorOptions, RunLog, RunResult, run_step_limit
from tsrrlca.learning.episodes import Rewards, Task, TaskWorld
from tsrrlca.learning.flat_bc import FlatPolicy
from tsrrlca.sim.maps import Map
from tsrrlca.sim.world import SimConfig
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.planner import Planner
from tsrrlca.traces.route import GoalRelation, GoalView
from tsrrlca.traces.safety import Safety, safe_command


def flat_run(
    map: Map,
    task: Task,
    policy: FlatPolicy,
    rng: np.random.Generator,
    *,
    options: ExecutorOptions | None = None,
    sim_config: SimConfig | None = None,
    planner: Planner | None = None,
) -> RunResult:
    """Drive ``task`` on ``map`` with the flat policy until it is reached or the step limit.

    ``rng`` gives the sensor noise, spawned as :meth:`PolicyExecutor.run` spawns it, so that the
    same generator seed gives the flat baseline and the policies the same noise. ``options``
    gives the goal tolerance, the step limit and the safety layer its commands go through, as
    the policies' do; the goal is perceived under the policy's own goal relation (``planner``:
    the map's, made here if not given; it also gives the step limit its route).
    """
    options = options or ExecutorOptions()
    config = sim_config or SimConfig()
    noise, _ = rng.spawn(2)
    if planner is None:
        planner = Demonstrator(map, sim_config=config).planner()
    limit = run_step_limit(task, options, config.dt, planner)
    relation = GoalRelation(getattr(policy, "goal_relation", "far"))
    env = TaskWorld(
        map,
        noise,
        sim_config=config,
        rewards=Rewards(goal_tolerance=options.goal_tolerance),
        goal_view=GoalView(relation, planner=planner),
    )
    env.reset(task)
    log = RunLog(env.world, task.kind == "follow")
    reached = False
    for _ in range(limit):
        started = time.perf_counter()
        scan = env.world.scan()
        distance, bearing = env.goal_polar()
        command = policy.command(scan.laser_ranges, scan.sonar_ranges, distance, bearing)
        if options.safety is not Safety.OFF:
            command = safe_command(options.safety, scan, *command, config.dt)
        decided = time.perf_counter() - started
        result = env.world.step(*command)
        log.add(None, command, result.command, result.hit, True, decided)
        if env.reached():
            reached = True
            break
    info = {
        "policy": {"method": "flat"},
        "safety": options.safety.value,
        "goal_relation": relation.value,
    }
    run = log.result(map, task, "flat", reached, limit, config, info)
    run.sources[:] = ["flat"] * len(run.sources)
    return run
