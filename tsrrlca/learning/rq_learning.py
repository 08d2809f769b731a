"""rQ-learning (Algorithm 2 of the paper): Q-learning over r-states and r-actions, in the simulator.

Two methods of the paper's Section 7.1 share this learner; they differ only in the r-actions
offered in an r-state:

* ``tsrrlca``: the r-actions the trace DB holds for the r-state (behavioural cloning).
  An r-state the DB does not hold (``unknown``): ``teacher`` (default) asks the automatic
  teacher (the demonstrator's :meth:`command_for`, turned into an r-action by the same
  predicates as a demonstration) and stores the new pair in the run's copy of the DB, as the
  paper's robot asks its user (Section 7.2); ``all`` offers the 8 r-actions there. Both are
  counted (``unknown_rstates``, ``guidance``).
  The demonstrated ``(nil, nil)`` (standing still, executed as doing nothing) is not offered
  unless ``standstill`` is set: it cannot change the r-state, so once its Q-value is the
  highest the greedy policy stands still for good (``docs/learning.md`` shows it happening).
* ``rrl``: the 8 r-actions (:data:`~tsrrlca.learning.actions.ALL_RACTIONS`) in every r-state.

One iteration is one Q update, i.e. one control step of 0.5 s::

    S_t  <- r-state(s_t)                                   (perception, Prolog: rstate.key)
    A_t  <- epsilon-greedy among the r-actions offered in S_t
    execute A_t (0.5/0/-0.5 m/s, turn 0/+-45/90/135 deg); observe r_t+1, s_t+1
    S_t+1 <- r-state(s_t+1)
    Q(S_t, A_t) <- Q(S_t, A_t) + alpha (r_t+1 + gamma max_A Q(S_t+1, A) - Q(S_t, A_t))

(no bootstrap on the step that reaches the task). Episodes start from tasks drawn with the
recorder's :class:`~tsrrlca.traces.recording.TaskSampler` on the map and last until the task is
reached or :func:`~tsrrlca.learning.episodes.step_limit` steps have passed.

Every ``checkpoint_every`` iterations a row goes into ``RUN/curves.csv`` (accumulated Q, and
every ``eval_every`` iterations the greedy success on the held-out tasks) and the policy and a
checkpoint are written atomically, so an interrupted run leaves everything done so far and can
be resumed (a resumed run starts a fresh episode where the checkpoint was taken, so it is not
bit-identical to a run that was never interrupted). Deterministic given the seed.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tsrrlca import PROLOG_DIR
from tsrrlca.control.similar import most_similar
from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import (
    ALL_RACTIONS,
    STANDSTILL,
    AllActions,
    DemonstratedActions,
)
from tsrrlca.learning.curves import (
    CURVE_FIELDS,
    RunDir,
    check_resumable,
    final_success,
    iterations_to,
    read_curves,
)
from tsrrlca.learning.episodes import (
    TASKS,
    RelationalEnv,
    Rewards,
    Task,
    draw_task,
    rewards_of,
    step_limit,
)
from tsrrlca.learning.evaluation import (
    HELDOUT_RADIUS,
    HELDOUT_SEED,
    HeldOutTask,
    evaluate,
    heldout_tasks,
    similar_handler,
)
from tsrrlca.learning.policy import (
    Policy,
    policy_from_json,
    relational_representation,
)
from tsrrlca.learning.qtable import QTable
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.prolog import bridge as default_bridge
from tsrrlca.relational.rstate import RActionKey, RStateKey
from tsrrlca.relational.trace_db import JOURNAL_NAME, Register, TraceDB, copy_db
from tsrrlca.sim.mapfile import load_map, resolve_map_path
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.format import creation_info, file_sha256
from tsrrlca.traces.recording import TaskSampler
from tsrrlca.traces.route import GoalRelation, GoalView

RELATIONAL_METHODS = ("tsrrlca", "rrl")
UNKNOWN_RULES = ("teacher", "all", "similar")
#: What the held-out evaluation does in an r-state the policy does not hold.
EVAL_UNKNOWN = ("random", "similar")
#: ``progress(iteration, total, status)``: called after every iteration.
Progress = Callable[[int, int, dict[str, Any]], None]


@dataclass(frozen=True)
class RQConfig:
    """Everything an rQ-learning run depends on (saved in the run's manifest)."""

    method: str = "tsrrlca"
    """tsrrlca: the r-actions the trace DB holds per r-state; rrl: all 8 in every r-state"""
    task: str = "navigate"
    """navigate (to a goal point) or follow (a moving target)"""
    iterations: int = 20_000
    """Q updates to make (one per control step)"""
    seed: int = 0
    """seed of the training tasks, the exploration and the sensor noise"""
    map: str = "map1"
    """map file or bundled map name (the paper trains on Map 1)"""
    alpha: float = 0.1
    """learning rate (the paper: 0.1)"""
    gamma: float = 0.9
    """discount (the paper: 0.9)"""
    epsilon: float = 0.1
    """exploration of the epsilon-greedy choice (the paper: 0.1)"""
    q_init: float = -1.0
    """initial Q-value of every pair (the paper: -1)"""
    goal_reward: float = 100.0
    """reward on reaching the task (the paper: +100)"""
    hit_reward: float = -20.0
    """reward on a step with a hit (the paper: -20)"""
    step_reward: float = 0.0
    """reward on any other step (the paper: 0)"""
    min_updates: int = 0
    """tsrrlca, the greedy policy: another r-action replaces the most demonstrated one of an
    r-state only after this many updates (baseline bootstrapping, SPIBB); 0: plain greedy"""
    safety: str = "off"
    """the laser safety layer every r-action is executed through (:mod:`tsrrlca.control.safety`:
    off, slow, steer), while learning and in the evaluations, as the executor's option"""
    progress_reward: float = 0.0
    """reward per metre gained towards the end of the task in a step (navigation: along the
    route on the map; following: towards the target); 0: the paper's rewards"""
    goal_tolerance: float = 0.5
    """navigate: within this distance of the goal (m); follow: gap to the target (m)"""
    unknown: str = "teacher"
    """tsrrlca, an r-state the DB does not hold: teacher (ask, store), all (8 r-actions) or
    similar (the r-actions of the most similar r-state of the DB, in its order; the teacher
    where there is none): generalization over r-states while learning"""
    standstill: bool = False
    """tsrrlca: also offer the demonstrated (nil, nil) r-action, standing still"""
    episode_factor: float = 2.0
    """a learning episode lasts at most this many times the steps of going straight"""
    checkpoint_every: int = 1000
    """iterations between curve rows and checkpoints (the paper: 1,000)"""
    eval_every: int = 1000
    """iterations between greedy evaluations (a multiple of checkpoint_every)"""
    eval_tasks: int = 10
    """held-out tasks per evaluation"""
    eval_seed: int = HELDOUT_SEED
    """seed of the held-out tasks (the same for every method and seed)"""
    eval_unknown: str = "random"
    """the evaluation, an r-state the policy does not hold: random (one of the 8 r-actions) or
    similar (tsrrlca: the best r-action of the most similar r-state of the run's DB)"""
    goal_relation: str = "far"
    """navigation: the goal the r-state relates to: far (the task's goal, the paper) or route
    (the next sub-goal in sight on the route planned on the map); a DB cloned with the same"""

    def __post_init__(self) -> None:
        if self.method not in RELATIONAL_METHODS:
            raise TsrrlcaError(
                f"--method: rQ-learning runs {' or '.join(RELATIONAL_METHODS)}, got {self.method!r}"
            )
        if self.task not in TASKS:
            raise TsrrlcaError(f"--task: expected one of {', '.join(TASKS)}, got {self.task!r}")
        if self.unknown not in UNKNOWN_RULES:
            raise TsrrlcaError(
                f"--unknown: expected one of {', '.join(UNKNOWN_RULES)}, got {self.unknown!r}"
            )
        if self.eval_unknown not in EVAL_UNKNOWN or (
            self.eval_unknown == "similar" and self.method != "tsrrlca"
        ):
            raise TsrrlcaError(
                f"--eval-unknown: expected random, or similar with --method tsrrlca (a trace DB "
                f"to match in), got {self.eval_unknown!r} with --method {self.method}"
            )
        GoalRelation.parse(self.goal_relation)
        if self.safety not in ("off", "slow", "steer"):
            raise ValueError(f"safety: expected off, slow or steer, got {self.safety!r}")
        check_schedule(self.iterations, self.checkpoint_every, self.eval_every, self.eval_tasks)
        for name in ("alpha", "gamma", "epsilon"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise TsrrlcaError(f"--{name}: expected a number in [0, 1], got {value}")

    def rewards(self) -> Rewards:
        return rewards_of(self)

    def goal_view(self, demonstrator: Demonstrator) -> GoalView:
        """What the robot perceives of its goal, on the demonstrator's map and planner."""
        return GoalView(GoalRelation(self.goal_relation), planner=demonstrator.planner())


def check_schedule(iterations: int, checkpoint_every: int, eval_every: int, tasks: int) -> None:
    """Raise TsrrlcaError unless the counts are positive and evaluations fall on checkpoints."""
    for name, value in (
        ("iterations", iterations),
        ("checkpoint-every", checkpoint_every),
        ("eval-every", eval_every),
        ("eval-tasks", tasks),
    ):
        if value < 1:
            raise TsrrlcaError(f"--{name}: expected a positive integer, got {value}")
    if eval_every % checkpoint_every:
        raise TsrrlcaError(
            f"--eval-every {eval_every}: expected a multiple of --checkpoint-every "
            f"{checkpoint_every} (evaluations are made at checkpoints)"
        )


@dataclass
class Counters:
    """What a run has done so far."""

    iteration: int = 0
    episodes: int = 0
    reached: int = 0
    hits: int = 0
    unknown_rstates: int = 0
    guidance: int = 0
    guidance_failed: int = 0
    teacher_standstill: int = 0
    similar_offered: int = 0
    all_offered: int = 0
    wall_time: float = 0.0
    simulation_time: float = 0.0
    relational_time: float = 0.0
    evaluation_time: float = 0.0
    sessions: int = 1


@dataclass
class LearnResult:
    """The outcome of a run."""

    run: Path
    policy: Policy
    rows: list[dict[str, Any]]
    counters: Counters

    @property
    def iterations_to_90(self) -> int | None:
        return iterations_to(self.rows, 0.9)

    def to_json(self) -> dict[str, Any]:
        c = self.counters
        return {
            "run": str(self.run),
            "method": self.policy.method,
            "task": self.policy.task,
            "seed": self.policy.learned_from.get("seed"),
            "iterations": c.iteration,
            "episodes": c.episodes,
            "episodes_reached": c.reached,
            "iterations_to_90": self.iterations_to_90,
            "final_success": final_success(self.rows),
            "states": len(self.policy.qtable),
            "pairs": self.policy.qtable.pairs(),
            "unknown_rstates": c.unknown_rstates,
            "guidance": c.guidance,
            "guidance_failed": c.guidance_failed,
            "teacher_standstill": c.teacher_standstill,
            "similar_offered": c.similar_offered,
            "all_offered": c.all_offered,
            "wall_time": c.wall_time,
            "iterations_per_second": c.iteration / c.wall_time if c.wall_time else None,
        }


def saved_counters(data: dict[str, Any]) -> Counters:
    """The counters of a checkpoint (fields this version does not have are dropped: earlier
    checkpoints carried an always empty ``extra``)."""
    return Counters(**{k: v for k, v in data.items() if k in Counters.__dataclass_fields__})


def generator_states(generators: dict[str, np.random.Generator]) -> dict[str, Any]:
    return {name: g.bit_generator.state for name, g in generators.items()}


def restore_generators(generators: dict[str, np.random.Generator], states: dict[str, Any]) -> None:
    for name, g in generators.items():
        g.bit_generator.state = states[name]


def learn(
    config: RQConfig,
    run: str | Path,
    db: str | Path | None = None,
    *,
    command: list[str] | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    bridge: PrologBridge | None = None,
    warn: Callable[[str], None] | None = None,
) -> LearnResult:
    """Run rQ-learning with ``config`` into run directory ``run``.

    Args:
        config: the run's settings.
        run: the run directory (created; must not hold a run unless ``resume``).
        db: the trace DB directory (needed by tsrrlca; copied into ``run/db``, which the run
            opens, so the given DB is never changed and may be in use elsewhere).
        command: the command line, for the manifest.
        resume: go on from the run's last checkpoint (to ``config.iterations`` in all).
        progress: called after every iteration.
        bridge: the Prolog bridge (default: the process's).
        warn: called with each warning, also recorded in the manifest (the DB's traces were
            recorded on another map than ``config.map``).

    Raises:
        TsrrlcaError: bad settings, no DB for tsrrlca, or a run directory in the way.
    """
    from tsrrlca.learning.cloning import CloneRecord, other_map_notes, trace_maps

    files = RunDir(run)
    files.prepare(resume)
    prolog = bridge or default_bridge()
    map_path = resolve_map_path(config.map)
    building = load_map(map_path)
    if config.method == "tsrrlca" and db is None and not resume:
        raise TsrrlcaError("--db: the tsrrlca method needs a trace DB (made by tsrrlca clone)")

    # ------------------------------------------------------------------ seeding
    task_seq, policy_seq, noise_seq = np.random.SeedSequence(config.seed).spawn(3)
    generators = {
        "tasks": np.random.default_rng(task_seq),  # training tasks
        "policy": np.random.default_rng(policy_seq),  # epsilon-greedy choices and ties
        "noise": np.random.default_rng(noise_seq),  # the sensors while learning
    }

    # ------------------------------------------------------------------ set-up
    demonstrator = Demonstrator(building)
    sampler = TaskSampler(building, demonstrator.planner())
    counters = Counters()
    if resume:
        saved = files.read_json(files.checkpoint)
        manifest = files.read_json(files.manifest)
        # runs saved before a setting existed were learnt with its default
        saved_config = {
            "eval_unknown": "random",
            "goal_relation": "far",
            "progress_reward": 0.0,
            "min_updates": 0,
            "safety": "off",
            **manifest["config"],
        }
        if isinstance(saved_config["safety"], bool):  # written when the layer was on or off
            saved_config["safety"] = "slow" if saved_config["safety"] else "off"
        check_resumable(saved_config, asdict(config), files.path)
        manifest["config"] = asdict(config)
        manifest.setdefault("resumed", []).append(run_creation(command))
        policy = policy_from_json(saved["policy"], str(files.checkpoint))
        qtable = policy.qtable
        counters = saved_counters(saved["counters"])
        counters.sessions += 1
        restore_generators(generators, saved["generators"])
        rows = [r for r in read_curves(files.curves) if r["iteration"] <= counters.iteration]
        heldout = [HeldOutTask.from_json(t) for t in files.read_json(files.heldout)["tasks"]]
        db_info = manifest["db"]
    else:
        qtable = QTable(config.q_init)
        rows = []
        heldout = heldout_tasks(
            building, config.task, config.eval_tasks, config.eval_seed, demonstrator=demonstrator
        )
        files.write_json(files.heldout, {"tasks": [h.to_json() for h in heldout]})
        db_info = {"path": None if db is None else str(Path(db).resolve())}
        if config.method == "tsrrlca":
            assert db is not None
            copy_db(Path(db), files.db)
            db_info["journal_sha256"] = file_sha256(files.db / JOURNAL_NAME)
            db_info["trace_maps"] = trace_maps(CloneRecord.read(files.db))
        manifest = {
            "kind": "rq-learning",
            "config": asdict(config),
            "created": run_creation(command),
            "map": {"name": building.name, "file": str(map_path), "sha256": file_sha256(map_path)},
            "db": db_info,
            "heldout": {
                "seed": config.eval_seed,
                "tasks": len(heldout),
                "file": files.heldout.name,
            },
            "relational_settings": relational_representation(prolog.settings()),
        }
        manifest["warnings"] = other_map_notes(
            db_info.get("trace_maps", []), building.name, manifest["map"]["sha256"]
        )
    if warn is not None:
        for note in manifest.get("warnings", []):
            warn(note)
    trace_db = TraceDB(files.db, prolog) if config.method == "tsrrlca" else None
    if trace_db is not None and resume:  # back to the checkpoint: guidance it never counted
        trace_db.remove_frames_from(
            f"guidance-{config.method}-seed{config.seed}-s", counters.guidance
        )
    try:
        if trace_db is not None:
            check_db_keys(trace_db, prolog, Path(db) if db is not None else files.db)
            check_db_goal_relation(files.db, config, Path(db) if db is not None else files.db)
            if not resume:
                everything = DemonstratedActions.from_db(trace_db)
                db_info.update(
                    registers=len(trace_db), rstates=len(everything), pairs=everything.pairs()
                )
            actions = DemonstratedActions.from_db(
                trace_db, exclude=() if config.standstill else (STANDSTILL,)
            )
            if not resume:
                db_info.update(offered_rstates=len(actions), offered_pairs=actions.pairs())
            for key in actions:  # the DB's pairs, each at q_init (kept when resuming)
                qtable.add(key, actions.offered(key) or ())
        else:
            actions = AllActions()
        files.write_json(files.manifest, manifest)
        goal_view = config.goal_view(demonstrator)
        env = RelationalEnv(
            building,
            generators["noise"],
            prolog,
            rewards=config.rewards(),
            demonstrator=demonstrator,
            goal_view=goal_view,
            safety=config.safety,
        )
        guidance_trace = f"guidance-{config.method}-seed{config.seed}-s{counters.sessions}"

        def offer(key: RStateKey) -> None:
            """Search the r-state in the DB and give the Q-table its r-actions."""
            if key in qtable:
                return
            offered = actions.offered(key)
            if offered is None:  # an r-state the DB does not hold (tsrrlca only)
                counters.unknown_rstates += 1
                offered = similar_offer() if config.unknown == "similar" else None
                if offered is None and config.unknown in ("teacher", "similar"):
                    offered = ask_teacher(key)
                if offered is None:
                    counters.all_offered += 1
                    offered = ALL_RACTIONS
                assert isinstance(actions, DemonstratedActions)
                actions.add(key, offered)
            qtable.add(key, offered)

        def similar_offer() -> tuple[RActionKey, ...] | None:
            """The r-actions of the DB's r-state most similar to the current one (most
            demonstrated first); None when there is none."""
            found = most_similar(env.rstate, prolog=prolog)
            offered = None if found is None else actions.offered(found.key)
            if offered:
                counters.similar_offered += 1
                return offered
            return None

        def ask_teacher(key: RStateKey) -> tuple[RActionKey, ...] | None:
            """The teacher's r-action in the current frame, stored in the DB; None if the
            teacher cannot plan from here."""
            pair = env.teacher_pair()
            if pair is None:
                counters.guidance_failed += 1
                return None
            rstate, raction = pair
            assert rstate.key == key, "the teacher's frame is the current frame"
            if raction.key == STANDSTILL and not config.standstill:
                counters.teacher_standstill += 1
                return None
            assert trace_db is not None
            trace_db.add([Register(rstate, raction, guidance_trace, counters.guidance)])
            counters.guidance += 1
            return (raction.key,)

        def make_policy() -> Policy:
            learned_from = {
                "db": db_info.get("path"),
                "db_registers": db_info.get("registers"),
                "db_rstates": db_info.get("rstates"),
                "db_pairs": db_info.get("pairs"),
                "run_db": files.db.name if trace_db is not None else None,
                "guidance_registers": counters.guidance,
                "map": building.name,
                "map_sha256": manifest["map"]["sha256"],
                "seed": config.seed,
                "iterations": counters.iteration,
                "episodes": counters.episodes,
                "git_revision": manifest["created"].get("git_revision"),
            }
            parameters = {
                k: v for k, v in asdict(config).items() if k not in ("method", "task", "seed")
            }
            representation = manifest["relational_settings"]
            return Policy(
                config.method, config.task, qtable, learned_from, parameters, representation
            )

        def checkpoint(started: float) -> None:
            """A curve row (with an evaluation when due); policy and checkpoint, atomically."""
            counters.simulation_time = base_sim + env.simulation_time
            counters.relational_time = base_rel + env.relational_time
            row: dict[str, Any] = dict.fromkeys(CURVE_FIELDS)
            row.update(
                {
                    "iteration": counters.iteration,
                    "episodes": counters.episodes,
                    "accumulated_q": qtable.accumulated(),
                    "mean_q": qtable.accumulated() / max(qtable.pairs(), 1),
                    "pairs": qtable.pairs(),
                    "states": len(qtable),
                    "guidance": counters.guidance,
                    "unknown_rstates": counters.unknown_rstates,
                }
            )
            final = counters.iteration >= config.iterations
            if counters.iteration % config.eval_every == 0 or final:
                t0 = time.perf_counter()
                noise, draws = np.random.default_rng(config.eval_seed).spawn(2)
                eval_env = RelationalEnv(
                    building,
                    noise,
                    prolog,
                    rewards=config.rewards(),
                    goal_view=goal_view,
                    safety=config.safety,
                )
                unknown = (
                    similar_handler(eval_env, qtable, prolog, min_updates=config.min_updates)
                    if config.eval_unknown == "similar"
                    else None
                )
                result = evaluate(
                    eval_env,
                    heldout,
                    qtable,
                    draws,
                    unknown=unknown,
                    min_updates=config.min_updates,
                )
                counters.evaluation_time += time.perf_counter() - t0
                row.update(result.curve_values())
            counters.wall_time = base_wall + time.perf_counter() - started
            row["wall_time"] = counters.wall_time
            rows.append(row)
            policy = make_policy()
            files.save(
                rows,
                policy,
                {"counters": asdict(counters), "generators": generator_states(generators)},
            )

        # ------------------------------------------------------------------ Algorithm 2
        base_wall, base_sim, base_rel = (
            counters.wall_time,
            counters.simulation_time,
            counters.relational_time,
        )
        started = time.perf_counter()
        if not rows:  # iteration 0: the policy before any learning (TS-RRLCA: the DB's)
            checkpoint(started)
        while counters.iteration < config.iterations:
            task = draw_training_task(sampler, config.task, generators["tasks"], heldout)
            counters.episodes += 1
            key = env.reset(task)  # S_t <- r-state(s_t)
            offer(key)
            for _ in range(step_limit(task, config.episode_factor)):
                action = qtable.epsilon_greedy(key, config.epsilon, generators["policy"])
                next_key, reward, reached, hit = env.step(action)  # execute A_t
                if reached:
                    target = reward
                else:
                    offer(next_key)
                    target = reward + config.gamma * qtable.max_value(next_key)
                qtable.update(key, action, target, config.alpha)
                counters.iteration += 1
                counters.hits += int(hit)
                counters.reached += int(reached)
                if counters.iteration % config.checkpoint_every == 0:
                    checkpoint(started)
                if progress is not None:
                    progress(counters.iteration, config.iterations, progress_status(counters, rows))
                if reached or counters.iteration >= config.iterations:
                    break
                key = next_key
        if not rows or rows[-1]["iteration"] != counters.iteration:
            checkpoint(started)
    finally:
        if trace_db is not None:
            trace_db.close()

    # ------------------------------------------------------------------ the run's record
    policy = make_policy()
    manifest["finished"] = creation_info()["utc"]
    manifest["result"] = LearnResult(files.path, policy, rows, counters).to_json()
    manifest["timings"] = timings(counters)
    files.write_json(files.manifest, manifest)
    return LearnResult(files.path, policy, rows, counters)


def source_digest() -> str:
    """SHA-256 over the package's Python and Prolog sources (paths and contents): tells
    whether two runs ran the same code even when the checkout had uncommitted changes. The
    paths are named as in the checkout (``tsrrlca/...``, ``prolog/...``), installed or not."""
    from tsrrlca import PACKAGE_DIR

    digest = hashlib.sha256()
    sources = sorted(PACKAGE_DIR.rglob("*.py"))
    files = [(f"tsrrlca/{p.relative_to(PACKAGE_DIR)}", p) for p in sources]
    files += [(f"prolog/{p.name}", p) for p in sorted(PROLOG_DIR.glob("*.pl"))]
    for name, path in files:
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def run_creation(command: list[str] | None) -> dict[str, Any]:
    """The manifest's ``created``: time, version, git revision, command, source digest."""
    return {**creation_info(command), "source_sha256": source_digest()}


def check_db_keys(db: TraceDB, prolog: PrologBridge, where: Path, sample: int = 20) -> None:
    """Raise TsrrlcaError unless the DB's r-state keys are the keys the r-state predicates
    give now (checked on the first register of up to ``sample`` r-states): a DB cloned with
    other relational settings (e.g. ``key_elements``) would never match an r-state met.
    """
    for key in db.rstate_keys()[:sample]:
        register = db.registers(key)[0]
        now = prolog.rstate_key(register.rstate)
        if now != key:
            raise TsrrlcaError(
                f"--db {where}: its r-state keys were made with other settings of the r-state "
                f"predicates than the current ones ({prolog.settings()}); clone the traces "
                f"again (register {register.trace}/{register.frame}: stored key {key}, "
                f"now {now})"
            )


def check_db_goal_relation(db_dir: Path, config: RQConfig, where: Path) -> None:
    """Raise TsrrlcaError unless the DB's r-states relate to the goal the run's do (the DB's
    clone record says which relation its traces were cloned with)."""
    from tsrrlca.learning.cloning import CloneRecord

    held = CloneRecord.read(db_dir).goal_relation()
    asked = GoalRelation(config.goal_relation)
    # a following DB differs only between trail and the other two relations
    differ = held is not None and (
        held is not asked
        if config.task == "navigate"
        else (held is GoalRelation.TRAIL) != (asked is GoalRelation.TRAIL)
    )
    if differ:
        assert held is not None
        raise TsrrlcaError(
            f"--db {where}: its traces were cloned with the goal relation {held.value}, the run "
            f"asks for {config.goal_relation}; clone them with --goal-relation "
            f"{config.goal_relation} (or learn with --goal-relation {held.value})"
        )


def draw_training_task(
    sampler: TaskSampler,
    kind: str,
    rng: np.random.Generator,
    heldout: list[HeldOutTask],
    goal: tuple[float, float] | None = None,
    attempts: int = 100,
) -> Task:
    """A training task that is not near any held-out task (:data:`HELDOUT_RADIUS`)."""
    for _ in range(attempts):
        task = draw_task(sampler, kind, rng, goal=goal)
        if not any(task.near(h.task, HELDOUT_RADIUS) for h in heldout):
            return task
    raise TsrrlcaError(f"no {kind} training task away from the held-out tasks in {attempts} draws")


def timings(counters: Counters) -> dict[str, float | None]:
    """Where the run's time went (s), and iterations per second."""
    learning = (
        counters.wall_time
        - counters.simulation_time
        - counters.relational_time
        - counters.evaluation_time
    )
    return {
        "wall": counters.wall_time,
        "simulation": counters.simulation_time,
        "perception_and_prolog": counters.relational_time,
        "evaluation": counters.evaluation_time,
        "learning_and_bookkeeping": learning,
        "iterations_per_second": (
            counters.iteration / (counters.wall_time - counters.evaluation_time)
            if counters.wall_time > counters.evaluation_time
            else None
        ),
    }


def progress_status(counters: Counters, rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "episodes": counters.episodes,
        "reached": counters.reached,
        "guidance": counters.guidance,
        "success": final_success(rows),
    }
