"""Locally weighted regression (Section 6, equations 5-7): the discrete r-action made continuous.

Each time the robot reaches an r-state and the policy chooses a discrete r-action, the DB's
registers of the same r-state are triangulated against the robot
(:mod:`tsrrlca.control.triangulation`), each distance ``d_i`` becomes a weight, and the weights
combine the speed and turn the demonstrations executed with the discrete action's:

* kernel (equation 5): ``Kernel.GAUSSIAN`` ``w = exp(-(d / h)^2)`` (default, ``h = 1 m`` is the
  paper's ``exp(-d^2)``) or ``Kernel.TRICUBE`` ``w = (1 - (d / h)^3)^3`` for ``d < h``, else 0;
  a register that cannot be triangulated (``d = inf``) weighs 0.
* combination: ``Combination.PRIOR`` (default), Nadaraya-Watson with the discrete action as a
  prior observation of weight ``w0`` at the robot's own position::

      continuous = (w0 * discrete + sum_i w_i * value_i) / (w0 + sum_i w_i)

  (``w0 = 0.25``: the discrete action counts as much as one demonstration 1.2 m away), or
  ``Combination.PAPER``, equations 6-7 literally: ``continuous = discrete + sum_i w_i *
  value_i``, which grows with the number of registers (``docs/continuous-actions.md``).
* which registers: those of the same r-state key whose r-action is the chosen discrete one
  (``Registers.SAME_RACTION``, default: the regression tunes the chosen action), or every
  register of the r-state as the paper says (``Registers.ALL``).
* limits: the result is clamped to the robot's limits, ``|speed| <= SimConfig.max_speed``
  (0.7 m/s) and ``|turn| <= SimConfig.max_turn_rate * SimConfig.dt`` (150 deg per 0.5 s step);
  :attr:`ContinuousAction.clamped` says when that happened.

Units: speeds m/s, turns in degrees per control step in the r-actions (as the paper shows
them) and radians in the returned command (as the simulator takes it), distances m.

>>> registers = RegisterSet.from_registers(db.registers(rstate))   # doctest: +SKIP
>>> action = continuous_action(rstate, chosen_raction_key, registers)  # doctest: +SKIP
>>> world.step(action.speed, action.turn_rad)                       # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from functools import lru_cache

import numpy as np

from tsrrlca.control.triangulation import ElementTable, Method, TriangulationOptions
from tsrrlca.relational.rstate import Go, RAction, RActionKey, RState, RStateKey, Turn
from tsrrlca.relational.trace_db import Register
from tsrrlca.sim.world import SimConfig


class Kernel(StrEnum):
    """The kernel that turns a distance into a weight (equation 5)."""

    GAUSSIAN = "gaussian"
    TRICUBE = "tricube"


class Combination(StrEnum):
    """How the weighted demonstrations and the discrete action combine (equations 6-7)."""

    PRIOR = "prior"
    PAPER = "paper"


class Registers(StrEnum):
    """Which registers of the r-state take part."""

    SAME_RACTION = "same-raction"
    ALL = "all"


@dataclass(frozen=True, slots=True)
class Limits:
    """The robot's command limits: speed (m/s) and turn per control step (degrees)."""

    max_speed: float
    max_turn_deg: float

    @classmethod
    def from_sim(cls, config: SimConfig | None = None) -> Limits:
        """The limits of the simulated robot (default :class:`SimConfig`: 0.7 m/s, 150 deg)."""
        config = config or SimConfig()
        return cls(config.max_speed, math.degrees(config.max_turn_rate * config.dt))

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_turn_deg"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"Limits.{name}: expected a finite number >= 0, got {value!r}")


@dataclass(frozen=True, slots=True)
class LWROptions:
    """The choices of the second stage; defaults as in ``docs/continuous-actions.md``.

    Attributes:
        kernel: Gaussian (the paper's) or tricube.
        bandwidth: ``h`` (m) of the kernel; 1.0 gives the paper's ``exp(-d^2)``.
        combination: normalised with the discrete action as a prior, or the paper's sum.
        prior_weight: ``w0`` of the prior combination (>= 0).
        registers: registers with the chosen r-action only, or all of the r-state.
        triangulation: how each register's ``d`` is estimated.
        limits: the robot's limits the result is clamped to.
    """

    kernel: Kernel = Kernel.GAUSSIAN
    bandwidth: float = 1.0
    combination: Combination = Combination.PRIOR
    prior_weight: float = 0.25
    registers: Registers = Registers.SAME_RACTION
    triangulation: TriangulationOptions = field(default_factory=TriangulationOptions)
    limits: Limits = field(default_factory=Limits.from_sim)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kernel", Kernel(self.kernel))
        object.__setattr__(self, "combination", Combination(self.combination))
        object.__setattr__(self, "registers", Registers(self.registers))
        if not (isinstance(self.bandwidth, int | float) and 0.0 < self.bandwidth < math.inf):
            raise ValueError(
                f"LWROptions.bandwidth: expected a finite number > 0 m, got {self.bandwidth!r}"
            )
        if not (isinstance(self.prior_weight, int | float) and 0.0 <= self.prior_weight < math.inf):
            raise ValueError(
                f"LWROptions.prior_weight: expected a finite number >= 0, got {self.prior_weight!r}"
            )

    @classmethod
    def paper(cls) -> LWROptions:
        """Section 6 read literally: equations 1-4, every register of the r-state, the sum of
        equations 6-7 (still clamped to the robot's limits)."""
        return cls(
            combination=Combination.PAPER,
            registers=Registers.ALL,
            triangulation=TriangulationOptions(method=Method.PAPER),
        )


@dataclass(frozen=True, slots=True)
class ContinuousAction:
    """The command for one control step and how it was made.

    Attributes:
        speed: forward speed (m/s), within the limits.
        turn_rad: heading change over the control step (rad, counter-clockwise positive).
        weights: ``(n,)`` kernel weight of each register, in the order given (0 for registers
            left out or not triangulated).
        distances: ``(n,)`` estimated distance ``d`` (m) to each register's robot: ``inf``
            where it could not be triangulated, NaN for registers left out (another r-state
            or, by default, another r-action), which are not triangulated at all.
        n_used: registers with a weight above 0.
        discrete: the discrete r-action's executed ``(speed m/s, turn deg)``.
        clamped: whether the limits cut the result.
    """

    speed: float
    turn_rad: float
    weights: np.ndarray
    distances: np.ndarray
    n_used: int
    discrete: tuple[float, float] = (0.0, 0.0)
    clamped: bool = False

    @property
    def turn_deg(self) -> float:
        """The heading change (degrees per control step)."""
        return math.degrees(self.turn_rad)


def kernel_weights(
    distances: np.ndarray | Sequence[float],
    kernel: Kernel = Kernel.GAUSSIAN,
    bandwidth: float = 1.0,
) -> np.ndarray:
    """Equation 5: the weight of each distance (m). ``inf`` (and NaN) weigh 0."""
    d = np.abs(np.asarray(distances, dtype=float)) / bandwidth
    finite = np.isfinite(d)
    d = np.where(finite, d, 0.0)
    if Kernel(kernel) is Kernel.GAUSSIAN:
        w = np.exp(-(d * d))
    else:
        w = np.where(d < 1.0, (1.0 - np.minimum(d, 1.0) ** 3) ** 3, 0.0)
    return np.where(finite, w, 0.0)


def combine(
    discrete: tuple[float, float],
    values: np.ndarray,
    weights: np.ndarray,
    combination: Combination = Combination.PRIOR,
    prior_weight: float = 0.25,
) -> np.ndarray:
    """Equations 6-7: the discrete ``(speed, turn)`` combined with ``(n, 2)`` register
    ``values`` weighted by ``(n,)`` ``weights``; returns ``(2,)`` (same units, unclamped)."""
    base = np.asarray(discrete, dtype=float)
    if Combination(combination) is Combination.PAPER:
        return base + (weights @ values if weights.size else 0.0)
    total = prior_weight + float(weights.sum())
    if total <= 0.0:
        return base
    # Normalise the weights first: tiny (subnormal) weights then keep their proportions.
    shares = weights / total
    return (prior_weight / total) * base + (shares @ values if weights.size else 0.0)


def clamp(speed: float, turn_deg: float, limits: Limits) -> tuple[float, float, bool]:
    """``(speed, turn_deg)`` cut to ``limits``, and whether anything was cut."""
    s = min(max(speed, -limits.max_speed), limits.max_speed)
    t = min(max(turn_deg, -limits.max_turn_deg), limits.max_turn_deg)
    return s, t, (s != speed or t != turn_deg)


def executed(raction: RAction | RActionKey) -> tuple[float, float]:
    """``(speed m/s, turn deg)`` the paper executes for a discrete r-action (Section 5.1)."""
    key = raction.key if isinstance(raction, RAction) else RActionKey(*raction)
    return Go(key.go).speed, Turn(key.turn).degrees


class RegisterSet:
    """Registers prepared for :func:`continuous_action`: their elements in an
    :class:`ElementTable`, their speeds and turns in arrays, masks by r-state and r-action.

    Build it once per r-state (``RegisterSet.from_registers(db.registers(key))``) and keep it
    while the DB does not change: each decision is then numpy only.
    """

    def __init__(self, registers: Sequence[Register], kinds: Sequence[str]) -> None:
        self.registers = tuple(registers)
        self.kinds = tuple(kinds)
        self.table = ElementTable([r.rstate for r in self.registers], self.kinds)
        #: ``(n, 2)`` speed (m/s) and turn (deg) each register's robot executed.
        self.values = np.array(
            [(r.raction.speed, r.raction.turn_deg) for r in self.registers], dtype=float
        ).reshape(len(self.registers), 2)
        self._by_rstate = _masks([r.rstate.key for r in self.registers])
        self._by_raction = _masks([r.raction.key for r in self.registers])

    @classmethod
    def from_registers(
        cls, registers: Sequence[Register], options: LWROptions | None = None
    ) -> RegisterSet:
        """The set for ``options`` (default :class:`LWROptions`)."""
        options = options or _default_options()
        return cls(registers, options.triangulation.kinds)

    def __len__(self) -> int:
        return len(self.registers)

    def mask(self, rstate: RStateKey, raction: RActionKey | None) -> np.ndarray:
        """Registers of r-state ``rstate`` (and of r-action ``raction`` unless None)."""
        n = len(self.registers)
        selected = self._by_rstate.get(rstate, np.zeros(n, dtype=bool))
        if raction is not None:
            selected = selected & self._by_raction.get(raction, np.zeros(n, dtype=bool))
        return selected


def _masks(keys: Sequence[object]) -> dict[object, np.ndarray]:
    positions: dict[object, list[int]] = {}
    for i, key in enumerate(keys):
        positions.setdefault(key, []).append(i)
    masks = {}
    for key, rows in positions.items():
        mask = np.zeros(len(keys), dtype=bool)
        mask[rows] = True
        masks[key] = mask
    return masks


@lru_cache(maxsize=1)
def _default_options() -> LWROptions:
    return LWROptions()


def continuous_action(
    rstate: RState,
    discrete_raction: RAction | RActionKey,
    registers: Sequence[Register] | RegisterSet,
    options: LWROptions | None = None,
    key: RStateKey | None = None,
) -> ContinuousAction:
    """The continuous action for ``rstate`` when the policy chose ``discrete_raction``.

    Args:
        rstate: the robot's r-state now (with its numeric values).
        discrete_raction: the policy's r-action; its executed values (``Go.speed``,
            ``Turn.degrees``) are the starting point.
        registers: the DB's registers of this r-state (``TraceDB.registers(rstate)``), or a
            :class:`RegisterSet` of them. Registers of another r-state key weigh 0.
        options: kernel, combination, which registers, triangulation, limits.
        key: regress over the registers of this r-state key instead of ``rstate.key`` (e.g. a
            similar r-state's when this one has no registers); the triangulation still uses
            ``rstate``'s elements.

    Returns:
        The clamped command and, per register in the order given, its distance and weight.
    """
    options = options or _default_options()
    if not isinstance(registers, RegisterSet) or registers.kinds != options.triangulation.kinds:
        registers = RegisterSet(
            registers.registers if isinstance(registers, RegisterSet) else registers,
            options.triangulation.kinds,
        )
    action_key = (
        discrete_raction.key
        if isinstance(discrete_raction, RAction)
        else RActionKey(*discrete_raction)
    )
    discrete = executed(action_key)
    same_raction = action_key if options.registers is Registers.SAME_RACTION else None
    selected = registers.mask(rstate.key if key is None else key, same_raction)
    distances = registers.table.distances(rstate, options.triangulation, selected)
    if options.kernel is Kernel.GAUSSIAN and options.combination is Combination.PRIOR:
        speed, turn_deg, weights, n_used = _gaussian_prior(
            discrete, registers.values, distances, selected, options
        )
    else:
        weights = np.where(
            selected, kernel_weights(distances, options.kernel, options.bandwidth), 0.0
        )
        speed, turn_deg = combine(
            discrete, registers.values, weights, options.combination, options.prior_weight
        )
        n_used = int(np.count_nonzero(weights))
    speed, turn_deg, clamped = clamp(float(speed), float(turn_deg), options.limits)
    return ContinuousAction(
        speed=speed,
        turn_rad=math.radians(turn_deg),
        weights=weights,
        distances=distances,
        n_used=n_used,
        discrete=discrete,
        clamped=clamped,
    )


def _gaussian_prior(
    discrete: tuple[float, float],
    values: np.ndarray,
    distances: np.ndarray,
    selected: np.ndarray,
    options: LWROptions,
) -> tuple[float, float, np.ndarray, int]:
    """:func:`kernel_weights` (Gaussian) and :func:`combine` (prior) with the same numbers,
    the elementwise steps compiled (:mod:`tsrrlca.control.lwr_kernels`) around numpy's
    ``exp``, sum and product. Returns ``speed, turn_deg`` (unclamped), the weights and how
    many are above 0."""
    from tsrrlca.control import lwr_kernels  # here: importing loads no numba

    exponents, usable = lwr_kernels.gaussian_exponents(
        distances, selected, float(options.bandwidth)
    )
    weights, n_used = lwr_kernels.taking_part(np.exp(exponents), usable)
    prior = options.prior_weight
    total = prior + float(weights.sum())
    if total <= 0.0:
        return float(discrete[0]), float(discrete[1]), weights, n_used
    share_speed, share_turn = (weights / total @ values).tolist() if weights.size else (0.0, 0.0)
    factor = prior / total
    return (
        factor * float(discrete[0]) + share_speed,
        factor * float(discrete[1]) + share_turn,
        weights,
        n_used,
    )
