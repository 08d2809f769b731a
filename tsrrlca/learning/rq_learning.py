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

(no bootstrap on the step that reaches the task): :func:`q_learning`, which the grid baseline
(:mod:`tsrrlca.learning.rl_grid`) runs on its cells too. Episodes start from tasks drawn with
the recorder's :class:`~tsrrlca.traces.recording.TaskSampler` on the map and last until the task
is reached or :func:`~tsrrlca.learning.episodes.step_limit` steps have passed.

The run around it is every learner's (:mod:`tsrrlca.learning.harness`): every
``checkpoint_every`` iterations a row goes into ``RUN/curves.csv`` (accumulated Q, and every
``eval_every`` iterations the greedy success on the held-out tasks) and the policy and a
checkpoint are written atomically, so an interrupted run leaves everything done so far and can
be resumed (a resumed run starts a fresh episode where the checkpoint was taken, so it is not
bit-identical to a run that was never interrupted). Deterministic given the seed.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.actions import (
    ALL_RACTIONS,
    STANDSTILL,
    AllActions,
    DemonstratedActions,
)
from tsrrlca.learning.episodes import TASKS, RelationalEnv, Task, step_limit
from tsrrlca.learning.evaluation import Evaluation, evaluate, similar_handler
from tsrrlca.learning.harness import LearnerConfig, LearningRun, LearnResult, Progress
from tsrrlca.learning.policy import Policy, relational_representation
from tsrrlca.relational.prolog import PrologBridge
from tsrrlca.relational.prolog import bridge as default_bridge
from tsrrlca.relational.rstate import RActionKey, RStateKey
from tsrrlca.relational.similar import most_similar
from tsrrlca.relational.trace_db import JOURNAL_NAME, Register, TraceDB, copy_db
from tsrrlca.traces.demonstrator import Demonstrator
from tsrrlca.traces.format import file_sha256
from tsrrlca.traces.route import GoalRelation, GoalView

RELATIONAL_METHODS = ("tsrrlca", "rrl")
UNKNOWN_RULES = ("teacher", "all", "similar")
#: What the held-out evaluation does in an r-state the policy does not hold.
EVAL_UNKNOWN = ("random", "similar")


#: The settings, in the order this learner's runs write them.
_SAVED_ORDER = (
    "method task iterations seed map alpha gamma epsilon q_init goal_reward"
    " hit_reward step_reward min_updates safety progress_reward goal_tolerance"
    " unknown standstill episode_factor checkpoint_every eval_every eval_tasks"
    " eval_seed eval_unknown goal_relation eval_safety"
)


@dataclass(frozen=True)
class RQConfig(LearnerConfig):
    """Everything an rQ-learning run depends on (saved in the run's manifest): the settings
    of every learner (:class:`~tsrrlca.learning.harness.LearnerConfig`) and these."""

    method: str = "tsrrlca"
    """tsrrlca: the r-actions the trace DB holds per r-state; rrl: all 8 in every r-state"""
    min_updates: int = 0
    """tsrrlca, the greedy policy: another r-action replaces the most demonstrated one of an
    r-state only after this many updates (baseline bootstrapping, SPIBB); 0: plain greedy"""
    safety: str = "off"
    """the laser safety layer every r-action is executed through (:mod:`tsrrlca.traces.safety`:
    off, slow, steer), while learning and in the evaluations, as the executor's option"""
    unknown: str = "teacher"
    """tsrrlca, an r-state the DB does not hold: teacher (ask, store), all (8 r-actions) or
    similar (the r-actions of the most similar r-state of the DB, in its order; the teacher
    where there is none): generalization over r-states while learning"""
    standstill: bool = False
    """tsrrlca: also offer the demonstrated (nil, nil) r-action, standing still"""
    eval_unknown: str = "random"
    """the evaluation, an r-state the policy does not hold: random (one of the 8 r-actions) or
    similar (tsrrlca: the best r-action of the most similar r-state of the run's DB)"""
    goal_relation: str = "far"
    """navigation: the goal the r-state relates to: far (the task's goal, the paper) or route
    (the next sub-goal in sight on the route planned on the map); a DB cloned with the same"""
    eval_safety: str | None = None
    """the safety layer the held-out evaluations execute the greedy policy through, when it is
    not the learning's (``safety``): the layer the policy will run on; None: ``safety``"""

    SAVED_ORDER: ClassVar[tuple[str, ...]] = tuple(_SAVED_ORDER.split())
    EARLIER: ClassVar[dict[str, Any]] = {
        "eval_unknown": "random",
        "goal_relation": "far",
        "progress_reward": 0.0,
        "min_updates": 0,
        "safety": "off",
        "eval_safety": None,
    }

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
        for name, layer in (("safety", self.safety), ("eval_safety", self.eval_safety)):
            if layer not in ("off", "slow", "steer") and (name == "safety" or layer is not None):
                raise ValueError(f"{name}: expected off, slow or steer, got {layer!r}")
        super().__post_init__()

    @property
    def evaluation_safety(self) -> str:
        """The layer of the held-out evaluations: ``eval_safety``, else ``safety``."""
        return self.safety if self.eval_safety is None else self.eval_safety

    def saved_settings(self, saved: dict[str, Any]) -> dict[str, Any]:
        settings = super().saved_settings(saved)
        if isinstance(settings["safety"], bool):  # written when the layer was on or off
            settings["safety"] = "slow" if settings["safety"] else "off"
        return settings

    def goal_view(self, demonstrator: Demonstrator) -> GoalView:
        """What the robot perceives of its goal, on the demonstrator's map and planner."""
        return GoalView(GoalRelation(self.goal_relation), planner=demonstrator.planner())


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

    if config.method == "tsrrlca" and db is None and not resume:
        raise TsrrlcaError("--db: the tsrrlca method needs a trace DB (made by tsrrlca clone)")
    prolog = bridge or default_bridge()
    learning = LearningRun(
        config, run, kind="rq-learning", command=command, resume=resume, progress=progress
    )
    files, manifest, counters, qtable = (
        learning.files,
        learning.manifest,
        learning.counters,
        learning.qtable,
    )
    if resume:
        db_info = manifest["db"]
    else:
        db_info = {"path": None if db is None else str(Path(db).resolve())}
        if config.method == "tsrrlca":
            assert db is not None
            copy_db(Path(db), files.db)
            db_info["journal_sha256"] = file_sha256(files.db / JOURNAL_NAME)
            db_info["trace_maps"] = trace_maps(CloneRecord.read(files.db))
        manifest["db"] = db_info
        manifest["heldout"] = learning.heldout_record()
        manifest["relational_settings"] = relational_representation(prolog.settings())
        manifest["warnings"] = other_map_notes(
            db_info.get("trace_maps", []), learning.map.name, manifest["map"]["sha256"]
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
            actions: AllActions | DemonstratedActions = DemonstratedActions.from_db(
                trace_db, exclude=() if config.standstill else (STANDSTILL,)
            )
            if not resume:
                db_info.update(offered_rstates=len(actions), offered_pairs=actions.pairs())
            for key in actions:  # the DB's pairs, each at q_init (kept when resuming)
                qtable.add(key, actions.offered(key) or ())
        else:
            actions = AllActions()
        learning.write_manifest()
        goal_view = config.goal_view(learning.demonstrator)
        env = RelationalEnv(
            learning.map,
            learning.generators["noise"],
            prolog,
            rewards=config.rewards(),
            demonstrator=learning.demonstrator,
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

        def policy() -> Policy:
            return learning.policy(
                manifest["relational_settings"],
                db=db_info.get("path"),
                db_registers=db_info.get("registers"),
                db_rstates=db_info.get("rstates"),
                db_pairs=db_info.get("pairs"),
                run_db=files.db.name if trace_db is not None else None,
                guidance_registers=counters.guidance,
            )

        def held_out(noise: np.random.Generator, draws: np.random.Generator) -> Evaluation:
            """The greedy policy on the held-out tasks (unknown r-states as configured)."""
            eval_env = RelationalEnv(
                learning.map,
                noise,
                prolog,
                rewards=config.rewards(),
                goal_view=goal_view,
                safety=config.evaluation_safety,
            )
            unknown = (
                similar_handler(eval_env, qtable, prolog, min_updates=config.min_updates)
                if config.eval_unknown == "similar"
                else None
            )
            return evaluate(
                eval_env,
                learning.heldout,
                qtable,
                draws,
                unknown=unknown,
                min_updates=config.min_updates,
            )

        learning.use(
            env, policy=policy, evaluation=held_out, counted=("guidance", "unknown_rstates")
        )
        q_learning(learning, env, offer)
    finally:
        if trace_db is not None:
            trace_db.close()
    return learning.finish()


def q_learning(run: LearningRun, env: Env, offer: Callable[[Hashable], object]) -> None:
    """Algorithm 2: Q-learning over the states ``env`` gives (r-state keys; the grid
    baseline's cells), among the actions ``offer`` puts in the Q-table for a state, for the
    run's episodes (:meth:`LearningRun.episodes`), one Q update a control step."""
    config, qtable, policy_rng = run.config, run.qtable, run.generators["policy"]
    for task in run.episodes():
        state = env.reset(task)  # S_t <- r-state(s_t)
        offer(state)
        for _ in range(step_limit(task, config.episode_factor)):
            action = qtable.epsilon_greedy(state, config.epsilon, policy_rng)  # A_t
            next_state, reward, reached, hit = env.step(action)  # execute A_t: r_t+1, S_t+1
            if reached:  # no bootstrap on the step that reaches the task
                target = reward
            else:
                offer(next_state)
                target = reward + config.gamma * qtable.max_value(next_state)
            qtable.update(state, action, target, config.alpha)
            if run.stepped(reached, hit):  # counted, checkpointed; the task or the run is done
                break
            state = next_state


class Env(Protocol):
    """What :func:`q_learning` steps: a task's episode seen as states."""

    def reset(self, task: Task) -> Hashable: ...

    def step(self, action: RActionKey) -> tuple[Hashable, float, bool, bool]: ...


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
