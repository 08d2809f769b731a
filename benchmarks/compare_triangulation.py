"""Compare the paper's triangulation (equations 1-4) with the exact circle intersection.

Two studies, both printed as Markdown tables and drawn under ``docs/img/``:

1. **Random configurations.** Two elements E, E' and two robots R, R' uniform in an 8 x 8 m
   square (every distance between 0.3 m and the laser's 8 m, EE' >= 0.3 m), headings uniform;
   R' either anywhere in the square or within 2 m of R (the distances the Gaussian kernel
   weighs: exp(-2^2) = 0.02). Ranges get Gaussian noise of 0 to 0.05 m, bearings optionally
   0.5 deg (half a laser beam). The error is |estimate - |R - R'||.
2. **Map 1 with perception.** Poses uniform over Map 1's free space, a second pose within
   1.5 m (uniform over the disc) and within +-20 deg of heading; both frames go through the
   simulated sensors (with noise), perception and the Prolog r-state predicates
   (``tsrrlca.pipeline.observe``), and pairs with the same r-state key are kept: the registers
   a robot would triangulate against. Every :class:`TriangulationOptions` variant of the
   table is run on the same pairs.

Usage (writes ``docs/img/triangulation-random.png`` and ``docs/img/triangulation-map1.png``)::

    .venv/bin/python benchmarks/compare_triangulation.py [--samples 20000] [--pairs 3000] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tsrrlca.control.triangulation import (
    Baseline,
    Method,
    TriangulationOptions,
    exact_distance,
    paper_distance,
    rstate_distance,
)
from tsrrlca.relational.rstate import RState

DOCS_IMG = Path(__file__).resolve().parent.parent / "docs" / "img"
SQUARE = 8.0  # side of the square of the random configurations (m)
MIN_DISTANCE = 0.3  # every robot-element distance and EE' at least this (m)
MAX_DISTANCE = 8.0  # the laser's range (m)
NEAR_RADIUS = 2.0  # "R' near R": within this distance (m)
NOISE_LEVELS = (0.0, 0.01, 0.02, 0.03, 0.05)  # range noise (m)
BEARING_NOISE = 0.5  # deg


@dataclass(frozen=True)
class Configurations:
    """``n`` random configurations: what R and R' measure of E and E', and the truth."""

    a: np.ndarray
    b: np.ndarray
    bearing_e: np.ndarray  # deg, R's robot frame
    bearing_e2: np.ndarray
    a2: np.ndarray
    b2: np.ndarray
    bearing2_e: np.ndarray  # deg, R''s robot frame
    bearing2_e2: np.ndarray
    truth: np.ndarray  # |R - R'| (m)


def _view(robot: np.ndarray, heading: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, ...]:
    delta = point - robot
    distance = np.hypot(delta[:, 0], delta[:, 1])
    bearing = np.degrees(np.arctan2(delta[:, 1], delta[:, 0]) - heading)
    return distance, bearing


def random_configurations(rng: np.random.Generator, n: int, near: bool) -> Configurations:
    """``n`` configurations (see the module docstring), by rejection."""
    chunks: list[np.ndarray] = []
    kept = 0
    while kept < n:
        m = 4 * n
        e, e2, r = (rng.uniform(0.0, SQUARE, (m, 2)) for _ in range(3))
        if near:
            radius = NEAR_RADIUS * np.sqrt(rng.uniform(0.0, 1.0, m))
            phi = rng.uniform(0.0, 2.0 * math.pi, m)
            r2 = r + radius[:, None] * np.column_stack([np.cos(phi), np.sin(phi)])
        else:
            r2 = rng.uniform(0.0, SQUARE, (m, 2))
        h, h2 = rng.uniform(-math.pi, math.pi, (2, m))
        a, be = _view(r, h, e)
        b, be2 = _view(r, h, e2)
        a2, b2e = _view(r2, h2, e)
        b2, b2e2 = _view(r2, h2, e2)
        ee = np.hypot(*(e2 - e).T)
        dists = np.column_stack([a, b, a2, b2])
        ok = (dists.min(axis=1) >= MIN_DISTANCE) & (dists.max(axis=1) <= MAX_DISTANCE)
        ok &= ee >= MIN_DISTANCE
        truth = np.hypot(*(r2 - r).T)
        chunks.append(np.column_stack([a, b, be, be2, a2, b2, b2e, b2e2, truth])[ok])
        kept += int(ok.sum())
    data = np.concatenate(chunks)[:n]
    return Configurations(*(data[:, k] for k in range(9)))


def noisy(
    c: Configurations, rng: np.random.Generator, range_noise: float, bearing_noise: float
) -> Configurations:
    """``c`` with Gaussian noise on every range (m, clipped at 0) and bearing (deg)."""

    def r(x: np.ndarray) -> np.ndarray:
        return np.maximum(x + rng.normal(0.0, range_noise, x.shape), 0.0)

    def t(x: np.ndarray) -> np.ndarray:
        return x + rng.normal(0.0, bearing_noise, x.shape)

    return Configurations(
        r(c.a),
        r(c.b),
        t(c.bearing_e),
        t(c.bearing_e2),
        r(c.a2),
        r(c.b2),
        t(c.bearing2_e),
        t(c.bearing2_e2),
        c.truth,
    )


def estimates(c: Configurations) -> dict[str, np.ndarray]:
    """The three estimators on ``c``."""
    alpha = c.bearing_e2 - c.bearing_e
    beta = c.bearing2_e2 - c.bearing2_e
    return {
        "paper (eq. 1-4)": paper_distance(c.a, c.b, np.abs(alpha), c.a2),
        "exact, mean EE'": exact_distance(c.a, c.b, alpha, c.a2, c.b2, beta, Baseline.MEAN),
        "exact, own EE'": exact_distance(c.a, c.b, alpha, c.a2, c.b2, beta, Baseline.OWN),
    }


def random_study(rng: np.random.Generator, samples: int, figure: Path) -> None:
    """Study 1: tables of median / 90th-percentile error and the figure."""
    results: dict[tuple[bool, float, float], dict[str, np.ndarray]] = {}
    clean = {near: random_configurations(rng, samples, near) for near in (False, True)}
    for near, c in clean.items():
        for bearing_noise in (0.0, BEARING_NOISE):
            for level in NOISE_LEVELS:
                measured = noisy(c, rng, level, bearing_noise)
                errors = {k: np.abs(v - c.truth) for k, v in estimates(measured).items()}
                results[(near, bearing_noise, level)] = errors
    names = list(next(iter(results.values())))
    for near in (False, True):
        where = f"R' within {NEAR_RADIUS:g} m of R" if near else "R' anywhere"
        for bearing_noise in (0.0, BEARING_NOISE):
            print(f"\n{where}, bearing noise {bearing_noise:g} deg, {samples} configurations")
            print("| range noise (m) | " + " | ".join(names) + " |")
            print("|---|" + "---|" * len(names))
            for level in NOISE_LEVELS:
                errors = results[(near, bearing_noise, level)]
                cells = [
                    f"{np.median(errors[k]):.3f} / {np.percentile(errors[k], 90):.3f}"
                    for k in names
                ]
                print(f"| {level:g} | " + " | ".join(cells) + " |")
    _random_figure(clean[True], rng, results, names, figure)


def _random_figure(
    near: Configurations,
    rng: np.random.Generator,
    results: dict[tuple[bool, float, float], dict[str, np.ndarray]],
    names: list[str],
    path: Path,
) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    shown = noisy(near, rng, 0.03, BEARING_NOISE)
    values = estimates(shown)
    count = min(2000, near.truth.size)
    for name, colour in zip(names[:2], ("tab:red", "tab:blue"), strict=True):
        left.scatter(near.truth[:count], values[name][:count], s=3, alpha=0.4, c=colour, label=name)
    left.plot([0, NEAR_RADIUS], [0, NEAR_RADIUS], c="k", lw=1)
    left.set(
        xlabel="true |R - R'| (m)",
        ylabel="estimated d (m)",
        title=f"R' within {NEAR_RADIUS:g} m: range noise 0.03 m, bearing noise 0.5 deg",
        xlim=(0, NEAR_RADIUS),
        ylim=(0, 2.0 * NEAR_RADIUS),
    )
    left.legend(loc="upper left", markerscale=4)
    for name, colour in zip(names, ("tab:red", "tab:blue", "tab:green"), strict=True):
        errors = [results[(True, BEARING_NOISE, x)][name] for x in NOISE_LEVELS]
        right.plot(
            NOISE_LEVELS,
            [np.median(e) for e in errors],
            "-",
            c=colour,
            marker="o",
            label=f"{name}, median",
        )
        right.plot(
            NOISE_LEVELS,
            [np.percentile(e, 90) for e in errors],
            ":",
            c=colour,
            marker=".",
            label=f"{name}, 90th percentile",
        )
    right.set(
        xlabel="range noise (m)",
        ylabel="|d - |R - R'|| (m)",
        yscale="log",
        ylim=(1e-3, 5.0),
        title=f"R' within {NEAR_RADIUS:g} m of R, bearing noise {BEARING_NOISE:g} deg",
    )
    right.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    print(f"\nwrote {path}")


MAP_VARIANTS: dict[str, TriangulationOptions] = {
    "default: exact, mean EE', doors+corners+walls, median, mismatch <= 0.3 m": (
        TriangulationOptions()
    ),
    "paper's eq. 1-4 (otherwise default)": TriangulationOptions(method=Method.PAPER),
    "paper's eq. 1-4, no mismatch check": TriangulationOptions(
        method=Method.PAPER, max_baseline_mismatch=math.inf
    ),
    "exact, own EE'": TriangulationOptions(baseline=Baseline.OWN),
    "exact, nearest pair only": TriangulationOptions(pairing="nearest"),
    "exact, no mismatch check": TriangulationOptions(max_baseline_mismatch=math.inf),
    "exact, doors+corners only": TriangulationOptions(kinds=("doors", "corners")),
    "exact, walls only": TriangulationOptions(kinds=("walls",)),
    "exact, sonar obstacles only": TriangulationOptions(kinds=("obstacles",)),
    "exact, all four kinds": TriangulationOptions(kinds=("doors", "corners", "walls", "obstacles")),
}


def map_pairs(rng: np.random.Generator, pairs: int) -> list[tuple[RState, RState, float]]:
    """Pose pairs of Map 1 with the same r-state key: ``(rstate, rstate', |R - R'|)``."""
    from tsrrlca.pipeline import goal_in_robot_frame, observe
    from tsrrlca.relational.prolog import bridge
    from tsrrlca.sim.geometry import Pose
    from tsrrlca.sim.mapfile import bundled_map
    from tsrrlca.sim.sensors import read_scan

    world = bundled_map("map1")
    goal = next(iter(world.goals.values()))
    prolog = bridge()

    def rstate(pose: Pose) -> RState:
        scan = read_scan(pose, world.segments, rng=rng)
        return observe(prolog, scan, *goal_in_robot_frame(pose, goal)).rstate

    found = []
    while len(found) < pairs:
        x, y = world.sample_free_point(rng)
        heading = rng.uniform(-math.pi, math.pi)
        while True:
            radius = 1.5 * math.sqrt(rng.uniform())
            phi = rng.uniform(0.0, 2.0 * math.pi)
            x2, y2 = x + radius * math.cos(phi), y + radius * math.sin(phi)
            if world.is_free(x2, y2, 0.25):
                break
        heading2 = heading + math.radians(rng.uniform(-20.0, 20.0))
        first, second = rstate(Pose(x, y, heading)), rstate(Pose(x2, y2, heading2))
        if first.key == second.key:
            found.append((first, second, radius))
    return found


def map_study(rng: np.random.Generator, pairs: int, figure: Path) -> None:
    """Study 2: how each variant does on the same Map 1 pairs, and the figure."""
    found = map_pairs(rng, pairs)
    truth = np.array([t for _, _, t in found])
    true_weight = np.exp(-(truth**2))
    print(f"\nMap 1, {len(found)} pose pairs with the same r-state key, |R - R'| <= 1.5 m")
    print(
        "| variant | triangulated | median error (m) | 90th pct error (m) | "
        "weight too high | weight too low |"
    )
    print("|---|---|---|---|---|---|")
    scatter: dict[str, np.ndarray] = {}
    for name, options in MAP_VARIANTS.items():
        d = np.array([rstate_distance(s1, s2, options) for s1, s2, _ in found])
        ok = np.isfinite(d)
        error = np.abs(d[ok] - truth[ok])
        weight_error = np.exp(-(np.where(ok, d, np.inf) ** 2)) - true_weight
        print(
            f"| {name} | {ok.mean():.0%} | {np.median(error):.3f} | "
            f"{np.percentile(error, 90):.3f} | {np.maximum(weight_error, 0).mean():.3f} | "
            f"{np.maximum(-weight_error, 0).mean():.3f} |"
        )
        scatter[name] = d
    _map_figure(truth, scatter, figure)


def _map_figure(truth: np.ndarray, scatter: dict[str, np.ndarray], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2, sharey=True)
    names = list(scatter)[:2]
    for ax, name in zip(axes, names, strict=True):
        d = scatter[name]
        ok = np.isfinite(d)
        ax.scatter(truth[ok], d[ok], s=4, alpha=0.4)
        ax.plot([0, 1.5], [0, 1.5], c="k", lw=1)
        ax.set(
            xlabel="true |R - R'| (m)",
            title=f"{name.split(':')[0]} ({ok.mean():.0%} triangulated)",
            xlim=(0, 1.5),
            ylim=(0, 3.0),
        )
    axes[0].set_ylabel("estimated d (m)")
    fig.savefig(path, dpi=110)
    print(f"\nwrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20000, help="random configurations")
    parser.add_argument("--pairs", type=int, default=1000, help="Map 1 pose pairs (same key)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    DOCS_IMG.mkdir(parents=True, exist_ok=True)
    random_study(rng, args.samples, DOCS_IMG / "triangulation-random.png")
    map_study(rng, args.pairs, DOCS_IMG / "triangulation-map1.png")


if __name__ == "__main__":
    main()
