"""The report's figures, drawn from saved runs and the rows of ``results.json``.

Each function takes what was already read (experiment rows, a run's positions, learning curves)
and writes one PNG; nothing is simulated. Drawing uses matplotlib's object interface on a
:class:`~matplotlib.figure.Figure` rendered by the Agg canvas (no display, no pyplot state),
as :mod:`tsrrlca.sim.draw` does. Coordinates are the map frame (m).

* :func:`learning_figure`: Figure 7, accumulated Q and greedy success against iterations
  (:func:`tsrrlca.learning.curves.plot_curves`);
* :func:`trajectory_figure`: Figures 8-9, the demonstrator's, the discrete and the continuous
  policy's (and the flat baseline's) paths of one task per panel, over the map;
* :func:`policy_bars_figure`: Figures 10-11, a measure per policy type (NPDA, NPCA, FPDA, FPCA)
  and map, mean with the standard deviation and every run as a dot;
* :func:`flat_figure`: the flat baseline beside TS-RRLCA, per map and task;
* :func:`guidance_order_figure`: guidance requests accumulated over the runs of each map.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from tsrrlca.experiments.metrics import QUALITY_MEASURES, describe, guidance_sequence
from tsrrlca.learning.curves import RunCurves, plot_curves
from tsrrlca.sim.draw import draw_structure, legend_below
from tsrrlca.sim.maps import Map

#: Colour, line style, width and legend name of each policy's path.
PATH_STYLE: dict[str, tuple[str, str, float, str]] = {
    "demonstrator": ("#111111", "--", 2.2, "demonstrator"),
    "discrete": ("#e6550d", "-", 1.4, "discrete actions"),
    "continuous": ("#2171b5", "-", 2.0, "continuous actions"),
    "flat": ("#756bb1", ":", 1.4, "flat baseline"),
}
#: Bar colour and hatch of each series in the bar charts.
SERIES_STYLE: dict[str, tuple[str, str]] = {
    "NPDA": ("#9ecae1", ""),
    "NPCA": ("#2171b5", ""),
    "FPDA": ("#fdae6b", ""),
    "FPCA": ("#d94801", ""),
    "N demo": ("#d9d9d9", "///"),
    "F demo": ("#969696", "///"),
    "flat": ("#756bb1", ""),
    "discrete": ("#fdae6b", ""),
    "continuous": ("#2171b5", ""),
}
#: Axis label of each measure.
MEASURE_LABELS = {
    "quadratic_error": "normalized quadratic error (dimensionless)",
    "penalty": "proximity penalty per run (sum over poses, <= 0)",
    "penalty_per_step": "proximity penalty per pose (<= 0)",
    "time_s": "execution time (simulated s)",
    "path_length_m": "path length (m)",
    "smoothness": "turn change (deg per step)",
    "success_rate": "success rate",
}
TASK_NAMES = {"navigate": "navigation", "follow": "following"}


def map_label(name: str) -> str:
    """``map1`` -> ``Map 1 (training)``, ``map2`` -> ``Map 2``."""
    label = name.replace("map", "Map ") if name.startswith("map") else name
    return f"{label} (training)" if name == "map1" else label


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` (PNG, parents created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    return path


# ------------------------------------------------------------------------------ Figure 7


def learning_figure(runs: Sequence[RunCurves], out: str | Path, *, title: str) -> Path:
    """Figure 7: accumulated Q and greedy success of ``runs`` against iterations (one line per
    method: the mean over seeds, the band from the lowest to the highest seed)."""
    return plot_curves(runs, out, title=title)


# ------------------------------------------------------------------------------ Figures 8-9


@dataclass
class TrajectoryPanel:
    """One task's paths.

    Attributes:
        title: the panel's title.
        paths: ``(N, 2)`` true positions (m) of each policy's run (keys of :data:`PATH_STYLE`).
        outcomes: legend text after each policy's name (e.g. ``reached, 41 s``).
        start: the robot's start position (m).
        goal: the navigation goal (m), or None.
        target: ``(K, 2)`` the followed target's positions (m), or None.
    """

    title: str
    paths: dict[str, np.ndarray]
    outcomes: dict[str, str] = field(default_factory=dict)
    start: tuple[float, float] | None = None
    goal: tuple[float, float] | None = None
    target: np.ndarray | None = None


def draw_plan(ax: Axes, world: Map) -> None:
    """A light plan of ``world`` under the paths: place regions, walls, doors, obstacles."""
    draw_structure(ax, world, light=True)
    ax.set_xlim(-0.3, world.width + 0.3)
    ax.set_ylim(-0.3, world.height + 0.3)


def _draw_panel(ax: Axes, world: Map | None, panel: TrajectoryPanel) -> None:
    if world is not None:
        draw_plan(ax, world)
    if panel.target is not None and len(panel.target) > 1:
        t = np.asarray(panel.target)
        ax.plot(
            t[:, 0], t[:, 1], color="#31a354", lw=6, alpha=0.3, solid_capstyle="round", zorder=4
        )
        ax.annotate(
            "",
            xy=t[-1],
            xytext=t[max(0, len(t) - 4)],
            arrowprops={"arrowstyle": "-|>", "color": "#31a354", "lw": 1.5},
            zorder=4,
        )
    for policy in ("demonstrator", "flat", "discrete", "continuous"):
        xy = panel.paths.get(policy)
        if xy is None or len(xy) == 0:
            continue
        colour, style, width, _ = PATH_STYLE[policy]
        ax.plot(xy[:, 0], xy[:, 1], style, color=colour, lw=width, zorder=6)
        if policy == "discrete":
            ax.plot(xy[:, 0], xy[:, 1], ".", color=colour, markersize=3, zorder=6)
        ax.plot(xy[-1, 0], xy[-1, 1], "s", color=colour, markersize=4, zorder=7)
    if panel.start is not None:
        ax.plot(*panel.start, "o", color="#238b45", markersize=8, mec="white", zorder=8)
    if panel.goal is not None:
        ax.plot(*panel.goal, "*", color="#c0127a", markersize=15, mec="white", zorder=8)
    ax.set_aspect("equal")
    ax.grid(True, color="#999999", linewidth=0.3, alpha=0.5)
    ax.set_axisbelow(True)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(panel.title, fontsize=10)


def trajectory_figure(
    world: Map | None, panels: Sequence[TrajectoryPanel], out: str | Path, *, title: str
) -> Path:
    """Figures 8-9: one panel per task (side by side) with each policy's path over the plan
    of ``world`` (None: the paths alone)."""
    if not panels:
        raise ValueError("trajectory_figure: no panels")
    if world is not None:
        aspect = world.height / world.width
    else:
        xy = np.vstack([p for panel in panels for p in panel.paths.values() if len(p)])
        span = np.ptp(xy, axis=0) + 1.0
        aspect = float(span[1] / span[0])
    width = 6.4
    height = min(max(width * aspect, 3.2), 7.5)
    fig = _figure(width * len(panels) + 0.6, height + 1.6)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, panel in zip(axes, panels, strict=True):
        _draw_panel(ax, world, panel)
        handles = []
        for policy in ("demonstrator", "discrete", "continuous", "flat"):
            if policy in panel.paths:
                colour, style, lw, name = PATH_STYLE[policy]
                outcome = panel.outcomes.get(policy)
                label = f"{name} ({outcome})" if outcome else name
                handles.append(Line2D([], [], color=colour, ls=style, lw=lw, label=label))
        handles.append(
            Line2D([], [], color="#238b45", marker="o", ls="", markersize=7, label="start")
        )
        if panel.goal is not None:
            handles.append(
                Line2D([], [], color="#c0127a", marker="*", ls="", markersize=11, label="goal")
            )
        if panel.target is not None:
            handles.append(Line2D([], [], color="#31a354", lw=6, alpha=0.3, label="target's path"))
        handles.append(
            Line2D([], [], color="#555555", marker="s", ls="", markersize=4, label="run's end")
        )
        legend_below(ax, handles, gap=0.12, fontsize=7.5)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out)


# ------------------------------------------------------------------------------ Figures 10-11


@dataclass(frozen=True)
class Series:
    """One bar per map: the rows of ``task`` run by ``policy``, named ``label``."""

    label: str
    task: str
    policy: str


PAPER_SERIES = (
    Series("NPDA", "navigate", "discrete"),
    Series("NPCA", "navigate", "continuous"),
    Series("FPDA", "follow", "discrete"),
    Series("FPCA", "follow", "continuous"),
)
DEMONSTRATOR_SERIES = (
    Series("N demo", "navigate", "demonstrator"),
    Series("F demo", "follow", "demonstrator"),
)


def _values(rows: Sequence[Mapping[str, Any]], measure: str) -> list[float]:
    picked = [r for r in rows if r.get("success")] if measure in QUALITY_MEASURES else rows
    return [float(r[measure]) for r in picked if r.get(measure) is not None]


def bars_panel(
    ax: Axes,
    rows: Sequence[Mapping[str, Any]],
    measure: str,
    series: Sequence[Series],
    maps: Sequence[str],
    *,
    dots: bool = True,
) -> None:
    """Grouped bars on ``ax``: one group per map, one bar per series, height the mean of
    ``measure`` (quality measures over successful runs), error bar one standard deviation,
    a dot per run; ``success_rate`` is the share of runs that succeeded. A bar with no runs
    is marked ``n/a``."""
    width = 0.8 / len(series)
    rng = np.random.default_rng(0)  # jitter of the dots only
    for j, s in enumerate(series):
        colour, hatch = SERIES_STYLE.get(s.label, ("#888888", ""))
        labelled = False
        for i, map_name in enumerate(maps):
            group = [
                r
                for r in rows
                if r.get("map") == map_name
                and r.get("task") == s.task
                and r.get("policy") == s.policy
            ]
            x = i + (j - (len(series) - 1) / 2) * width
            if measure == "success_rate":
                values = [1.0 if r.get("success") else 0.0 for r in group]
            else:
                values = _values(group, measure)
            stats = describe(values)
            if stats.n == 0:
                below = measure.startswith("penalty")
                ax.text(x, 0, "n/a", ha="center", va="top" if below else "bottom", fontsize=7)
                continue
            ax.bar(
                x,
                stats.mean,
                width * 0.92,
                color=colour,
                hatch=hatch,
                edgecolor="#444444",
                linewidth=0.5,
                label=None if labelled else s.label,
                zorder=2,
            )
            labelled = True
            if measure == "success_rate":
                ax.text(x, stats.mean, f"{stats.mean:.0%}", ha="center", va="bottom", fontsize=7)
            else:
                ax.errorbar(
                    x, stats.mean, yerr=stats.std, color="black", capsize=2, lw=0.8, zorder=3
                )
                if dots:
                    jitter = rng.uniform(-0.25, 0.25, len(values)) * width
                    ax.plot(
                        x + jitter,
                        values,
                        ".",
                        color="black",
                        markersize=2.5,
                        alpha=0.45,
                        zorder=4,
                    )
    ax.set_xticks(range(len(maps)), [map_label(m) for m in maps])
    ax.set_ylabel(MEASURE_LABELS.get(measure, measure))
    ax.axhline(0.0, color="black", lw=0.6)
    ax.grid(axis="y", alpha=0.3)
    ax.set_axisbelow(True)


def _maps(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    return sorted({str(r["map"]) for r in rows if r.get("map") is not None})


def policy_bars_figure(
    rows: Sequence[Mapping[str, Any]],
    measures: Sequence[str],
    out: str | Path,
    *,
    title: str,
    series: Sequence[Series] = PAPER_SERIES,
    panel_titles: Sequence[str] | None = None,
) -> Path:
    """Figures 10-11: one panel per measure, bars per policy type and map (:func:`bars_panel`),
    one legend for the figure."""
    maps = _maps(rows)
    panel_width = min(7.5, 1.6 + 0.36 * len(maps) * len(series))
    fig = _figure(panel_width * len(measures), 4.6)
    axes = fig.subplots(1, len(measures), squeeze=False)[0]
    for k, (ax, measure) in enumerate(zip(axes, measures, strict=True)):
        bars_panel(ax, rows, measure, series, maps)
        if panel_titles is not None:
            ax.set_title(panel_titles[k], fontsize=10)
    _figure_legend(fig, axes[0], title)
    return save_figure(fig, out)


def _figure_legend(fig: Figure, ax: Axes, title: str) -> None:
    """The suptitle, one legend under it with the handles of ``ax``, and the layout."""
    handles, labels = ax.get_legend_handles_labels()
    height = fig.get_size_inches()[1]
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.75 / height))
    if handles:
        fig.legend(
            handles,
            labels,
            loc="upper center",
            bbox_to_anchor=(0.5, 1.0 - 0.32 / height),
            ncol=len(handles),
            fontsize=8.5,
            frameon=False,
        )


def flat_figure(rows: Sequence[Mapping[str, Any]], out: str | Path, *, title: str) -> Path:
    """The flat baseline beside the discrete and continuous TS-RRLCA policies: success rate,
    quadratic error and penalty per map, one row of panels per task kind."""
    maps = _maps(rows)
    measures = ("success_rate", "quadratic_error", "penalty")
    tasks = [t for t in ("navigate", "follow") if any(r.get("task") == t for r in rows)]
    fig = _figure(15.0, 3.9 * len(tasks) + 0.9)
    axes = fig.subplots(len(tasks), len(measures), squeeze=False)
    for row_axes, task in zip(axes, tasks, strict=True):
        series = [Series(p, task, p) for p in ("flat", "discrete", "continuous")]
        for ax, measure in zip(row_axes, measures, strict=True):
            bars_panel(ax, rows, measure, series, maps)
            name = MEASURE_LABELS[measure].split(" (")[0]
            ax.set_title(f"{TASK_NAMES[task]}: {name}", fontsize=10)
            if measure == "success_rate":
                ax.set_ylim(0.0, 1.12)
    _figure_legend(fig, axes[0][0], title)
    return save_figure(fig, out)


# ------------------------------------------------------------------------------ guidance


MAP_COLOURS = {"map1": "#1b9e77", "map2": "#d95f02", "map3": "#7570b3"}


def guidance_order_figure(
    rows: Sequence[Mapping[str, Any]], out: str | Path, *, title: str
) -> Path:
    """Guidance requests accumulated over the TS-RRLCA runs of each map in the order they were
    made (task by task, discrete then continuous): the mean over seeds, the band from the
    lowest to the highest seed. One panel per task kind."""
    tasks = [t for t in ("navigate", "follow") if any(r.get("task") == t for r in rows)]
    fig = _figure(6.0 * max(len(tasks), 1), 4.4)
    axes = fig.subplots(1, max(len(tasks), 1), squeeze=False)[0]
    for ax, task in zip(axes, tasks, strict=False):
        for map_name in _maps(rows):
            seeds = sorted({int(r["seed"]) for r in rows if r.get("map") == map_name})
            sequences = [guidance_sequence(rows, map_name, task, s) for s in seeds]
            sequences = [s for s in sequences if s]
            if not sequences:
                continue
            n = min(len(s) for s in sequences)
            counts = np.array([s[:n] for s in sequences], dtype=float)
            cumulative = np.hstack([np.zeros((len(counts), 1)), np.cumsum(counts, axis=1)])
            x = np.arange(n + 1)
            colour = MAP_COLOURS.get(map_name, "black")
            label = f"{map_label(map_name)}, {len(sequences)} seed(s)"
            ax.plot(x, cumulative.mean(axis=0), "-o", color=colour, markersize=3, label=label)
            if len(sequences) > 1:
                ax.fill_between(
                    x, cumulative.min(axis=0), cumulative.max(axis=0), color=colour, alpha=0.15
                )
        ax.set_xlabel("runs made on the map (tasks in order, discrete then continuous)")
        ax.set_ylabel("guidance requests so far")
        ax.set_title(TASK_NAMES[task], fontsize=10)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out)
