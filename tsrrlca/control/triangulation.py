"""Triangulation (Section 6, equations 1-4): how far was the robot of a trace from this robot?

The robot R sees two elements E and E' (doors, corners, ...) at distances ``a`` and ``b`` with
bearing difference ``alpha``; the robot R' of a DB register of the same r-state saw the same two
elements at ``a'`` and ``b'`` with bearing difference ``beta``. Both give an estimate of the
distance ``d = |R - R'|``, the input of the kernel of equation 5.

Two estimators, vectorised over numpy arrays (any broadcastable shapes):

* :func:`paper_distance`, equations 1-4 as written::

      EE'       = sqrt(a^2 + b^2 - 2 a b cos(alpha))          (1)
      theta + w = arcsin(a' / EE')                              (2)
      w         = arcsin(a / EE')                               (3)
      d         = sqrt(a^2 + a'^2 - 2 a a' cos(theta))          (4)

  It is exact only when both robots see E and E' at a right angle (alpha = beta = 90 deg) from
  the same side of EE': then arcsin(a / EE') is 90 deg minus the angle at E, and theta is the
  angle R E R'. Elsewhere the ratios of (2)-(3) can exceed 1; they are clamped to [-1, 1].
* :func:`exact_distance`: E at the origin, E' on the x axis; each robot is where the circles of
  radius ``a`` about E and ``b`` about E' meet, on the side of EE' given by the sign of its
  bearing difference; ``d`` is the distance between the two points. Exact for exact
  measurements, whatever the angles.

Robustness (both estimators; property-tested): the result is never NaN and never raises.

* Distances below 0 are clamped to 0. A non-finite distance or bearing makes ``d = +inf``:
  the register cannot be triangulated and gets kernel weight 0.
* Bearing differences are wrapped into (-180, 180] degrees; equation (1) uses its absolute
  value (cos is even, so the paper's "absolute difference" needs no wrapping).
* Both estimators are homogeneous in the distances and are computed on distances divided by
  the largest one, so no finite input overflows.
* E and E' at the same place (EE' = 0, or below ``1e-9`` of the largest distance): the
  direction of EE' is undefined and the only information left is the radial one,
  ``d = |a - a'|`` (the smallest distance consistent with the measurements). Equations 2-3
  give this as their limit (both ratios clamp to 1, theta = 0).
* Circles that do not meet (noisy ranges): the robot is put on the line EE' at the midpoint of
  the two circles' closest points (which is where the circles meet when they touch, so the
  estimate is continuous across the boundary).
* Noisy measurements give the two robots different estimates of EE'. With
  ``Baseline.MEAN`` (default) both robots are placed on the mean EE'; with ``Baseline.OWN``
  each on its own EE' (E at the origin and E' on the x axis for both, the frames aligned at E
  and along EE'). ``docs/continuous-actions.md`` compares them.

Which elements: registers of one r-state share the nominal descriptions of the key (by default
the doors); their other elements may differ. :func:`element_values` lists the elements of the
kinds used in canonical order (:meth:`RState.canonical`), :func:`correspondence` pairs two such
lists by slot (kind, nominal description and rank among equal descriptions), so lists that
differ still pair what they share, :func:`candidate_pairs` chooses the pairs (E, E') from this
robot's view, and :func:`stacked_distances` / :class:`ElementTable` triangulate many registers
at once (a pair counts only if both robots' EE' agree within ``max_baseline_mismatch``; the
median of ``d`` over the usable pairs, or the nearest pair). Units: metres and degrees, as the
r-states hold them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import lru_cache
from itertools import combinations

import numpy as np

from tsrrlca.relational.rstate import Element, RState, WallElement

#: Element lists of an r-state that can hold landmarks for triangulation.
ELEMENT_KINDS = ("doors", "corners", "walls", "obstacles")
#: A baseline EE' shorter than this fraction of the largest distance is "E and E' coincide".
DEGENERATE_BASELINE = 1e-9
#: Elements farther than this (m) are not used (an r-state's are at most the laser's 8 m).
MAX_ELEMENT_DISTANCE = 1e6


class Method(StrEnum):
    """How a pair of elements gives ``d``."""

    PAPER = "paper"
    EXACT = "exact"


class Baseline(StrEnum):
    """Which estimate of EE' the exact method places each robot on."""

    MEAN = "mean"
    OWN = "own"


class Pairing(StrEnum):
    """Which pairs of corresponding elements triangulate a register."""

    NEAREST = "nearest"
    """The two elements nearest to this robot (with a baseline of at least ``min_baseline``)."""
    MEDIAN = "median"
    """The median of ``d`` over every pair among the ``max_elements`` nearest elements."""


def wrap_degrees(angle: np.ndarray | float) -> np.ndarray:
    """``angle`` (degrees) wrapped into (-180, 180]."""
    return 180.0 - np.mod(180.0 - np.asarray(angle, dtype=float), 360.0)


def _prepare(
    distances: Sequence[np.ndarray | float], angles: Sequence[np.ndarray | float]
) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray, np.ndarray]:
    """Broadcast, mark invalid entries, clamp negative distances and scale them by the largest.

    Returns the scaled distances, the angles in radians (invalid ones set to 0), the scale
    (the largest distance, 1 where all are 0) and the mask of invalid entries.
    """
    arrays = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in distances),
        *(np.asarray(x, dtype=float) for x in angles),
    )
    dist, ang = arrays[: len(distances)], arrays[len(distances) :]
    invalid = np.zeros(dist[0].shape, dtype=bool)
    for x in arrays:
        invalid |= ~np.isfinite(x)
    dist = [np.where(invalid, 0.0, np.maximum(x, 0.0)) for x in dist]
    scale = np.maximum.reduce(dist)
    scale = np.where(scale > 0.0, scale, 1.0)
    dist = [x / scale for x in dist]
    ang = [np.radians(np.where(invalid, 0.0, wrap_degrees(np.where(invalid, 0.0, x)))) for x in ang]
    return dist, ang, scale, invalid


def _law_of_cosines(a: np.ndarray, b: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Third side of a triangle with sides ``a``, ``b`` (>= 0) enclosing ``angle`` (rad).

    Written ``(a - b)^2 + 4 a b sin^2(angle / 2)``, equal to ``a^2 + b^2 - 2 a b cos(angle)``
    but without its cancellation when the side is short; even and periodic in ``angle``."""
    half = np.sin(0.5 * angle)
    return np.sqrt((a - b) ** 2 + 4.0 * a * b * half * half)


def _finish(d: np.ndarray, scale: np.ndarray, invalid: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):
        return np.where(invalid, np.inf, d * scale)


def _paper_core(
    a: np.ndarray, b: np.ndarray, alpha: np.ndarray, a2: np.ndarray, eps: float
) -> np.ndarray:
    """Equations 1-4 on distances ``>= 0`` and ``alpha`` in radians (NaN propagates)."""
    ee = _law_of_cosines(a, b, alpha)  # (1)
    degenerate = ee <= eps
    safe_ee = np.where(degenerate, 1.0, ee)
    # np.minimum(np.maximum(...)) is np.clip, value for value, without its wrapper's cost.
    ratio_a = np.where(degenerate, 1.0, np.minimum(np.maximum(a / safe_ee, -1.0), 1.0))
    ratio_a2 = np.where(degenerate, 1.0, np.minimum(np.maximum(a2 / safe_ee, -1.0), 1.0))
    omega = np.arcsin(ratio_a)  # (3)
    theta = np.arcsin(ratio_a2) - omega  # (2)
    return _law_of_cosines(a, a2, theta)  # (4)


def robot_position(
    a: np.ndarray, b: np.ndarray, side: np.ndarray, ee: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Where a robot at distances ``a``, ``b`` from E = (0, 0) and E' = (``ee``, 0) is.

    ``side`` > 0 puts the robot left of EE' (``y > 0``), < 0 right, 0 on the line: it has the
    sign of ``sin(alpha)``, alpha the bearing of E' minus the bearing of E as the robot sees
    them. ``ee`` must be > 0. Circles that do not meet put the robot on the x axis at the
    midpoint of their closest points. Returns ``(x, y)``, in the units of the inputs.
    """
    return _position(a, b, np.sign(side), ee, ee * ee, 2.0 * ee)


def _position(
    a: np.ndarray,
    b: np.ndarray,
    sign: np.ndarray,
    ee: np.ndarray,
    ee_squared: np.ndarray,
    ee_doubled: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`robot_position` with the side given as its sign (-1, 0 or 1) and ``ee * ee``,
    ``2.0 * ee`` computed by the caller (shared by both robots on the mean baseline)."""
    aa = a * a
    x_meet = (aa - b * b + ee_squared) / ee_doubled
    # Where the circles meet, x_meet lies within both circles' extent along the x axis;
    # otherwise clipping it to each extent gives each circle's point closest to the other
    # (np.minimum(np.maximum(...)) is np.clip, value for value, without its wrapper's cost).
    on_a = np.minimum(np.maximum(x_meet, -a), a)
    on_b = np.minimum(np.maximum(x_meet, ee - b), ee + b)
    x = 0.5 * (on_a + on_b)
    y = np.asarray(sign * np.sqrt(np.maximum(aa - x * x, 0.0)))
    np.putmask(y, on_a != on_b, 0.0)  # the circles do not meet: on the line EE'
    return x, y


def _exact_core(
    a: np.ndarray,
    b: np.ndarray,
    side_r: np.ndarray,
    ee_r: np.ndarray,
    a2: np.ndarray,
    b2: np.ndarray,
    side_r2: np.ndarray,
    ee_r2: np.ndarray,
    baseline: Baseline,
    eps: float,
) -> np.ndarray:
    """The circle intersection from each robot's distances (>= 0), side of EE' and EE'
    (NaN propagates)."""
    if baseline is Baseline.MEAN:
        ee_r = ee_r2 = 0.5 * (ee_r + ee_r2)
    degenerate = (ee_r <= eps) | (ee_r2 <= eps)
    x1, y1 = robot_position(a, b, side_r, np.where(degenerate, 1.0, ee_r))
    x2, y2 = robot_position(a2, b2, side_r2, np.where(degenerate, 1.0, ee_r2))
    dx, dy = x1 - x2, y1 - y2
    return np.where(degenerate, np.abs(a - a2), np.sqrt(dx * dx + dy * dy))


def baseline_length(
    a: np.ndarray | float, b: np.ndarray | float, alpha_deg: np.ndarray | float
) -> np.ndarray:
    """Equation 1: the distance EE' (m) from the distances ``a``, ``b`` (m) of E and E' and
    their bearing difference ``alpha_deg`` (degrees). Invalid input gives ``+inf``."""
    (a, b), (alpha,), scale, invalid = _prepare((a, b), (alpha_deg,))
    return _finish(_law_of_cosines(a, b, alpha), scale, invalid)


def paper_distance(
    a: np.ndarray | float,
    b: np.ndarray | float,
    alpha_deg: np.ndarray | float,
    a2: np.ndarray | float,
) -> np.ndarray:
    """Equations 1-4 as written: ``d`` (m) between R and R'.

    Args:
        a, b: distances (m) from R to E and E'.
        alpha_deg: bearing difference (degrees) of E' and E seen from R (its absolute value
            is what counts).
        a2: distance (m) from R' to E (the paper's a'). Equations 1-4 use neither the
            distance b' from R' to E' nor the angle beta.

    Returns:
        ``d`` (m), ``>= 0``; ``+inf`` where an input is not finite. See the module docstring
        for the clamping of equations 2-3 and the degenerate case EE' = 0.
    """
    (a, b, a2), (alpha,), scale, invalid = _prepare((a, b, a2), (alpha_deg,))
    return _finish(_paper_core(a, b, alpha, a2, DEGENERATE_BASELINE), scale, invalid)


def exact_distance(
    a: np.ndarray | float,
    b: np.ndarray | float,
    alpha_deg: np.ndarray | float,
    a2: np.ndarray | float,
    b2: np.ndarray | float,
    beta_deg: np.ndarray | float,
    baseline: Baseline = Baseline.MEAN,
) -> np.ndarray:
    """``d`` (m) between R and R' by intersecting circles about E and E'.

    Args:
        a, b: distances (m) from R to E and E'.
        alpha_deg: bearing of E' minus bearing of E seen from R (degrees, signed: its sign
            says on which side of EE' R is).
        a2, b2: distances (m) from R' to E and E'.
        beta_deg: bearing of E' minus bearing of E seen from R' (degrees, signed).
        baseline: place both robots on the mean EE' (default) or each on its own.

    Returns:
        ``d`` (m), ``>= 0``; ``+inf`` where an input is not finite; ``|a - a2|`` where E and E'
        coincide (see the module docstring).
    """
    (a, b, a2, b2), (alpha, beta), scale, invalid = _prepare((a, b, a2, b2), (alpha_deg, beta_deg))
    d = _exact_core(
        a,
        b,
        np.sin(alpha),
        _law_of_cosines(a, b, alpha),
        a2,
        b2,
        np.sin(beta),
        _law_of_cosines(a2, b2, beta),
        Baseline(baseline),
        DEGENERATE_BASELINE,
    )
    return _finish(d, scale, invalid)


def pair_distance(
    method: Method,
    a: np.ndarray | float,
    b: np.ndarray | float,
    alpha_deg: np.ndarray | float,
    a2: np.ndarray | float,
    b2: np.ndarray | float,
    beta_deg: np.ndarray | float,
    baseline: Baseline = Baseline.MEAN,
) -> np.ndarray:
    """``d`` (m) by ``method`` from one pair of elements seen by both robots (arguments as
    :func:`exact_distance`; the paper's method ignores ``b2``, ``beta_deg`` and ``baseline``)."""
    if Method(method) is Method.PAPER:
        return paper_distance(a, b, alpha_deg, a2)
    return exact_distance(a, b, alpha_deg, a2, b2, beta_deg, baseline)


# --- which elements, which pairs -------------------------------------------------------------

#: An element's label for correspondence: its kind and nominal description.
Label = tuple[str, tuple[str, ...]]


@dataclass(frozen=True, slots=True)
class Elements:
    """The elements of one r-state used for triangulation, in canonical order.

    Attributes:
        labels: ``(kind, nominal description)`` of each element.
        values: ``(k, 2)`` array of ``(distance m, bearing degrees)``.
    """

    labels: tuple[Label, ...]
    values: np.ndarray


def _element_order(e: Element) -> tuple:
    return (e.orientation, e.distance, e.angle_deg, e.distance_m)


def _wall_order(e: WallElement) -> tuple:
    return (e.orientation, e.distance, e.length, e.angle_deg, e.distance_m)


def element_values(rstate: RState, kinds: Sequence[str]) -> Elements:
    """The elements of ``kinds`` (names of r-state lists, e.g. ``("doors", "corners")``) of
    ``rstate``, in canonical order (as :meth:`RState.canonical`; kinds in the order given)."""
    labels, values = _element_lists(rstate, kinds)
    return Elements(tuple(labels), np.array(values, dtype=float).reshape(len(values), 2))


def _element_lists(
    rstate: RState, kinds: Sequence[str]
) -> tuple[list[Label], list[tuple[float, float]]]:
    labels: list[Label] = []
    values: list[tuple[float, float]] = []
    for kind in kinds:
        if kind not in ELEMENT_KINDS:
            raise ValueError(f"element kind {kind!r}: expected one of {', '.join(ELEMENT_KINDS)}")
        if kind == "walls":
            for w in sorted(rstate.walls, key=_wall_order):
                labels.append((kind, (w.orientation, w.distance, w.length)))
                values.append((w.distance_m, w.angle_deg))
        else:
            for e in sorted(getattr(rstate, kind), key=_element_order):
                labels.append((kind, (e.orientation, e.distance)))
                values.append((e.distance_m, e.angle_deg))
    return labels, values


def element_slots(labels: Sequence[Label]) -> list[tuple[Label, int]]:
    """Each element's slot: its label and its rank among the elements with that label.

    Two r-states' elements correspond when their slots are equal: the n-th element with a
    label in one is the n-th with that label in the other (canonical order), as far as both
    have one. Registers of one r-state share the labels of the kinds in the key, so those
    always correspond one to one.
    """
    seen: dict[Label, int] = {}
    slots = []
    for label in labels:
        rank = seen.get(label, 0)
        seen[label] = rank + 1
        slots.append((label, rank))
    return slots


def correspondence(
    robot: Sequence[Label], register: Sequence[Label]
) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays ``(i, j)``: element ``robot[i[k]]`` corresponds to ``register[j[k]]``
    (equal slots, see :func:`element_slots`), in the order of ``robot``."""
    where = {slot: j for j, slot in enumerate(element_slots(register))}
    pairs = [(i, where[slot]) for i, slot in enumerate(element_slots(robot)) if slot in where]
    i = np.array([p[0] for p in pairs], dtype=int)
    j = np.array([p[1] for p in pairs], dtype=int)
    return i, j


def candidate_pairs(values: np.ndarray, min_baseline: float, max_elements: int) -> np.ndarray:
    """The pairs (E, E') this robot could triangulate with, nearest first.

    Args:
        values: ``(k, 2)`` distance (m) and bearing (deg) of this robot's elements.
        min_baseline: pairs whose EE' (equation 1, as this robot sees it) is shorter than this
            (m) are left out: their bearings say little about the direction of EE'.
        max_elements: only the ``max_elements`` nearest elements take part.

    Returns:
        ``(p, 2)`` indices into ``values``, ordered by the nearer element of the pair, then
        the other (so the first pair is the two nearest elements that qualify).
    """
    return _robot_pairs(values, min_baseline, max_elements)[0]


def _robot_pairs(
    values: np.ndarray, min_baseline: float, max_elements: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`candidate_pairs` and, for each pair, this robot's ``a``, ``b`` (m), bearing
    difference ``alpha`` (rad) and baseline EE' (m, equation 1)."""
    order = np.argsort(values[:, 0], kind="stable")[:max_elements]
    pairs = order[_combinations(order.size)]
    i, j = pairs[:, 0], pairs[:, 1]
    bearings = np.radians(values[:, 1])
    a, b, alpha = values[i, 0], values[j, 0], bearings[j] - bearings[i]
    ee = _law_of_cosines(a, b, alpha)
    keep = np.isfinite(ee) & (ee >= min_baseline)
    return pairs[keep], a[keep], b[keep], alpha[keep], ee[keep]


@lru_cache(maxsize=64)
def _combinations(k: int) -> np.ndarray:
    """``(k (k - 1) / 2, 2)`` index pairs ``i < j`` of ``k`` items, in lexicographic order."""
    return np.array(list(combinations(range(k), 2)), dtype=int).reshape(-1, 2)


@dataclass(frozen=True, slots=True)
class TriangulationOptions:
    """How the distance of a register's robot is estimated (``docs/continuous-actions.md``).

    Attributes:
        method: the exact circle intersection (default) or the paper's equations 1-4.
        baseline: for the exact method, the mean EE' of both robots (default) or each its own.
        kinds: r-state lists whose elements triangulate. Doors and corners are points fixed
            in the world; a wall's numbers are its nearest point, which slides along the wall
            as the robot moves; sonar obstacles lie on the sonars' fixed bearings, so their
            bearing difference says nothing about where the robot is.
        pairing: the median of ``d`` over every usable pair (default), or the nearest pair.
        min_baseline: smallest EE' (m), as this robot sees it, of a usable pair.
        max_baseline_mismatch: a pair is usable only if both robots' EE' (equation 1) differ by
            at most this (m): the same two points are the same distance apart from anywhere, so
            a larger difference means the elements do not correspond (``inf`` disables).
        max_elements: the nearest elements of this robot that take part.
    """

    method: Method = Method.EXACT
    baseline: Baseline = Baseline.MEAN
    kinds: tuple[str, ...] = ("doors", "corners", "walls")
    pairing: Pairing = Pairing.MEDIAN
    min_baseline: float = 0.3
    max_baseline_mismatch: float = 0.3
    max_elements: int = 5

    def __post_init__(self) -> None:
        object.__setattr__(self, "method", Method(self.method))
        object.__setattr__(self, "baseline", Baseline(self.baseline))
        object.__setattr__(self, "pairing", Pairing(self.pairing))
        kinds = tuple(self.kinds)
        if not kinds or any(kind not in ELEMENT_KINDS for kind in kinds):
            raise ValueError(
                f"TriangulationOptions.kinds: expected some of {', '.join(ELEMENT_KINDS)}, "
                f"got {kinds!r}"
            )
        object.__setattr__(self, "kinds", kinds)
        for name in ("min_baseline", "max_baseline_mismatch"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value >= 0.0):  # NaN fails too
                raise ValueError(
                    f"TriangulationOptions.{name}: expected a number >= 0 m, got {value!r}"
                )
        if not isinstance(self.max_elements, int) or self.max_elements < 2:
            raise ValueError(
                f"TriangulationOptions.max_elements: expected an integer >= 2, "
                f"got {self.max_elements!r}"
            )


def _median_of_valid(d: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Column-wise median of ``d`` (p, n) over the entries where ``valid``; ``inf`` if none."""
    p, n = d.shape
    ordered = np.where(valid, d, np.inf)
    ordered.sort(axis=0)
    ordered = ordered.ravel()
    k = np.add.reduce(valid, axis=0, dtype=np.intp)
    column = np.arange(n)
    lo = np.maximum((k - 1) // 2, 0) * n + column
    hi = np.minimum(k // 2, p - 1) * n + column
    # A column without a valid entry is all inf, its median inf.
    return 0.5 * (ordered[lo] + ordered[hi])


def _first_valid(d: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Column-wise first entry of ``d`` (p, n) where ``valid``; ``inf`` if none."""
    first = np.argmax(valid, axis=0)
    picked = d[first, np.arange(d.shape[1])]
    return np.where(valid.any(axis=0), picked, np.inf)


def _cartesian(polar: np.ndarray) -> np.ndarray:
    """``(..., 2)`` distance (m) and bearing (deg) as ``(..., 2)`` x, y (m) in the robot frame."""
    bearing = np.radians(polar[..., 1])
    return np.stack([polar[..., 0] * np.cos(bearing), polar[..., 0] * np.sin(bearing)], axis=-1)


def _layout(values: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``(k, 3, n)`` distance, x and y (m) of ``(n, k, 2)`` elements (distance m, bearing deg)
    and their ``(n, k, 2)`` x, y: per element slot, the registers' numbers side by side, the
    layout :func:`_pair_distances` gathers whole slots from."""
    return np.ascontiguousarray(
        np.stack([values[..., 0], xy[..., 0], xy[..., 1]]).transpose(2, 0, 1)
    )


def stacked_distances(
    robot: np.ndarray, registers: np.ndarray, options: TriangulationOptions
) -> np.ndarray:
    """``d`` (m) of each of ``n`` registers from corresponding elements.

    Args:
        robot: ``(k, 2)`` this robot's elements (distance m, bearing deg), finite, distances
            >= 0 and at most :data:`MAX_ELEMENT_DISTANCE`.
        registers: ``(n, k, 2)`` the corresponding element of each register as its robot saw
            it, the same conditions or NaN where a register has none.
        options: method, baseline, pairing and the conditions on a usable pair.

    Returns:
        ``(n,)`` distances; ``+inf`` for a register without a usable pair.
    """
    registers = np.asarray(registers, dtype=float)
    slots = _layout(registers, _cartesian(registers))
    return _pair_distances(
        np.asarray(robot, dtype=float), slots, np.arange(registers.shape[1]), options
    )


def _pair_distances(
    robot: np.ndarray,
    slots: np.ndarray,
    columns: np.ndarray,
    options: TriangulationOptions,
) -> np.ndarray:
    """:func:`stacked_distances` of the ``n`` registers of a ``(slots, 3, n)`` :func:`_layout`,
    this robot's element ``e`` corresponding to the registers' slot ``columns[e]``."""
    if options.method is Method.EXACT:
        from tsrrlca.control import triangulation_kernels  # here: importing loads no numba

        return triangulation_kernels.exact_pair_distances(
            robot,
            slots,
            columns,
            float(options.min_baseline),
            float(options.max_baseline_mismatch),
            options.max_elements,
            options.baseline is Baseline.MEAN,
            options.pairing is Pairing.MEDIAN,
            DEGENERATE_BASELINE,
        )
    return _numpy_pair_distances(robot, slots, columns, options)


def _numpy_pair_distances(
    robot: np.ndarray,
    slots: np.ndarray,
    columns: np.ndarray,
    options: TriangulationOptions,
) -> np.ndarray:
    """:func:`_pair_distances` in numpy, for either method (the exact one is compiled in
    :mod:`tsrrlca.control.triangulation_kernels` with the same numbers)."""
    n = slots.shape[2]
    pairs, a, b, alpha, ee_r = _robot_pairs(robot, options.min_baseline, options.max_elements)
    p = pairs.shape[0]
    if p == 0 or n == 0:
        return np.full(n, np.inf)
    # The registers' side, (p, n): one gather of the slots of both elements of every pair,
    # then arithmetic on x, y only (transcendentals are slow in bulk).
    both = slots[columns[pairs.T.ravel()]]  # (2p, 3, n): E then E'
    a2, xi, yi = both[:p, 0], both[:p, 1], both[:p, 2]
    b2, xj, yj = both[p:, 0], both[p:, 1], both[p:, 2]
    dx, dy = xj - xi, yj - yi
    ee_r2 = np.sqrt(dx * dx + dy * dy)
    eps = DEGENERATE_BASELINE
    if options.method is Method.PAPER:
        ee_r = ee_r[:, None]
        d = _paper_core(a[:, None], b[:, None], alpha[:, None], a2, eps)
    else:
        # This robot's side, from the accurate formulas on p pairs, repeated for each of the
        # n registers: arithmetic on arrays of one shape is cheaper than broadcasting.
        mine = np.empty((4, p, n))
        mine[0], mine[1], mine[2], mine[3] = (
            a[:, None],
            b[:, None],
            np.sign(np.sin(alpha))[:, None],
            ee_r[:, None],
        )
        a, b, sign_r, ee_r = mine
        sign_r2 = np.sign(xi * yj - yi * xj)  # the sign of sin(beta)
        if options.baseline is Baseline.MEAN:
            ee = 0.5 * (ee_r + ee_r2)
            degenerate = ee <= eps
            np.putmask(ee, degenerate, 1.0)
            squared, doubled = ee * ee, 2.0 * ee
            x1, y1 = _position(a, b, sign_r, ee, squared, doubled)
            x2, y2 = _position(a2, b2, sign_r2, ee, squared, doubled)
        else:
            degenerate = (ee_r <= eps) | (ee_r2 <= eps)
            ee_1 = np.where(degenerate, 1.0, ee_r)
            ee_2 = np.where(degenerate, 1.0, ee_r2)
            x1, y1 = _position(a, b, sign_r, ee_1, ee_1 * ee_1, 2.0 * ee_1)
            x2, y2 = _position(a2, b2, sign_r2, ee_2, ee_2 * ee_2, 2.0 * ee_2)
        dx, dy = x1 - x2, y1 - y2
        d = np.sqrt(dx * dx + dy * dy)
        np.copyto(d, np.abs(a - a2), where=degenerate)
    valid = np.abs(ee_r2 - ee_r) <= options.max_baseline_mismatch  # False where NaN
    valid &= d == d  # not NaN
    if options.pairing is Pairing.NEAREST:
        return _first_valid(d, valid)
    return _median_of_valid(d, valid)


def _usable(values: np.ndarray) -> np.ndarray:
    """``values`` (..., 2) with unusable elements (non-finite numbers, distances beyond
    :data:`MAX_ELEMENT_DISTANCE`) set to NaN and negative distances clamped to 0."""
    values = np.array(values, dtype=float)
    bad = ~np.isfinite(values).all(axis=-1) | (values[..., 0] > MAX_ELEMENT_DISTANCE)
    values[bad] = np.nan
    values[..., 0] = np.maximum(values[..., 0], 0.0)
    return values


class ElementTable:
    """The elements of ``n`` r-states (a DB's registers) laid out for vectorised look-up.

    Each slot (label and rank, :func:`element_slots`) that occurs in any of the r-states is a
    column of :attr:`values`, ``(n, slots, 2)`` distance (m) and bearing (deg), NaN where an
    r-state has no element in that slot (or an unusable one: not finite, or farther than
    :data:`MAX_ELEMENT_DISTANCE`; negative distances count as 0). Building the table is plain
    Python, once per set of registers; :meth:`distances` is a few dozen numpy operations
    whatever the number of registers.
    """

    def __init__(self, rstates: Sequence[RState], kinds: Sequence[str]) -> None:
        self.kinds = tuple(kinds)
        columns: dict[tuple[Label, int], int] = {}
        rows: list[int] = []
        cols: list[int] = []
        numbers: list[tuple[float, float]] = []
        for row, rstate in enumerate(rstates):
            labels, values = _element_lists(rstate, self.kinds)
            for slot in element_slots(labels):
                rows.append(row)
                cols.append(columns.setdefault(slot, len(columns)))
            numbers += values
        self.columns = columns
        self.values = np.full((len(rstates), len(columns), 2), np.nan)
        if numbers:
            self.values[rows, cols] = _usable(np.array(numbers))
        #: The same elements as x, y (m) in each robot's frame.
        self.xy = _cartesian(self.values)
        self._slots = _layout(self.values, self.xy)
        self._subsets: dict[bytes, np.ndarray] = {}

    def __len__(self) -> int:
        return self.values.shape[0]

    def distances(
        self, rstate: RState, options: TriangulationOptions, rows: np.ndarray | None = None
    ) -> np.ndarray:
        """``(n,)`` distance (m) from the robot in ``rstate`` to each r-state's robot: ``+inf``
        where no usable pair of corresponding elements exists; with a boolean mask ``rows``,
        NaN for the r-states left out (not computed)."""
        if rows is None:
            return self._distances(rstate, options, self._slots)
        rows = np.asarray(rows, dtype=bool)
        out = np.full(len(self), np.nan)
        out[rows] = self._distances(rstate, options, self._subset(rows))
        return out

    def _subset(self, rows: np.ndarray) -> np.ndarray:
        """The :func:`_layout` of the r-states of the mask ``rows``, kept for the next call
        with the same mask (a running robot decides in one r-state many times over)."""
        key = rows.tobytes()
        subset = self._subsets.get(key)
        if subset is None:
            if len(self._subsets) >= 64:
                self._subsets.pop(next(iter(self._subsets)))
            subset = self._subsets[key] = np.ascontiguousarray(self._slots[:, :, rows])
        return subset

    def _distances(
        self, rstate: RState, options: TriangulationOptions, slots: np.ndarray
    ) -> np.ndarray:
        labels, values = _element_lists(rstate, self.kinds)
        robot: list[tuple[float, float]] = []
        cols: list[int] = []
        columns = self.columns
        for (distance, bearing), slot in zip(values, element_slots(labels), strict=True):
            column = columns.get(slot)
            # usable as in _usable: finite numbers (NaN fails both comparisons), not beyond
            # MAX_ELEMENT_DISTANCE, >= 0
            if (
                column is not None
                and -math.inf < distance <= MAX_ELEMENT_DISTANCE
                and -math.inf < bearing < math.inf
            ):
                robot.append((max(float(distance), 0.0), float(bearing)))
                cols.append(column)
        return _pair_distances(
            np.array(robot, dtype=float).reshape(len(robot), 2),
            slots,
            np.array(cols, dtype=np.intp),
            options,
        )


def rstate_distance(
    rstate: RState, other: RState, options: TriangulationOptions | None = None
) -> float:
    """``d`` (m) between the robot in ``rstate`` and the robot of a register in ``other``
    (``+inf`` when they share no usable pair of corresponding elements)."""
    options = options or TriangulationOptions()
    return float(ElementTable([other], options.kinds).distances(rstate, options)[0])
