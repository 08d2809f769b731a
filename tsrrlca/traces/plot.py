"""Pictures of traces: the true paths of a set of demonstrations drawn over their map.

Only saved traces are read (the picture is made from files, not from a run in memory). The
robot's true pose (``frame.truth``) is what is drawn: a picture is an evaluation, not learning.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from tsrrlca.sim.maps import Map
from tsrrlca.traces.format import Trace


def plot_traces(
    map_: Map,
    traces: Sequence[Trace],
    output: str | Path,
    *,
    title: str | None = None,
    dpi: int = 120,
) -> Path:
    """Draw the true paths of ``traces`` over ``map_`` into the PNG ``output``.

    Navigation traces show start (circle), path, and goal (star); following traces show the
    robot's path (solid) and the target's path (dashed, same colour) with their starts.
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from tsrrlca.sim.draw import draw_map

    output = Path(output)
    width_in = min(18.0, 0.62 * map_.width + 3.5)
    fig = Figure(figsize=(width_in, max(3.0, width_in * (map_.height + 1.0) / (map_.width + 1.0))))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    # The map's own named goals and starts are left out: the traces' starts and goals are drawn.
    draw_map(ax, replace(map_, goals={}, starts={}), names=False)
    cmap = colormaps["tab20"]
    for i, trace in enumerate(traces):
        colour = cmap(i % 20)
        poses = trace.truth.poses
        ax.plot(poses[:, 0], poses[:, 1], color=colour, linewidth=1.4, zorder=5)
        ax.plot(poses[0, 0], poses[0, 1], "o", color=colour, markersize=4, zorder=6)
        if trace.task == "follow" and trace.truth.target_poses is not None:
            tp = trace.truth.target_poses
            ax.plot(tp[:, 0], tp[:, 1], color=colour, linewidth=0.9, linestyle="--", zorder=4)
            ax.plot(tp[0, 0], tp[0, 1], "s", color=colour, markersize=3.5, zorder=6)
        else:
            gx, gy = trace.truth.goals[-1]
            ax.plot(
                gx,
                gy,
                "*",
                color=colour,
                markersize=9,
                markeredgecolor="black",
                markeredgewidth=0.4,
                zorder=6,
            )
    follow = any(t.task == "follow" for t in traces)
    grey = "#444444"
    handles = [
        Line2D([], [], color=grey, linewidth=1.4, label="robot (true path)"),
        Line2D([], [], color=grey, marker="o", linestyle="none", markersize=4, label="robot start"),
    ]
    if follow:
        handles += [
            Line2D([], [], color=grey, linewidth=0.9, linestyle="--", label="target path"),
            Line2D([], [], color=grey, marker="s", linestyle="none", markersize=3.5,
                   label="target start"),
        ]  # fmt: skip
    else:
        handles.append(
            Line2D([], [], color=grey, marker="*", linestyle="none", markersize=9,
                   markeredgecolor="black", markeredgewidth=0.4, label="goal")
        )  # fmt: skip
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              frameon=False)  # fmt: skip
    frames = sum(len(t) for t in traces)
    ax.set_title(title or f"{len(traces)} traces, {frames} frames on {map_.name}")
    fig.tight_layout()
    output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(output, dpi=dpi)
    return output
