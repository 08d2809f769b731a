"""Map pictures: what gets drawn, and the show-map command."""

from __future__ import annotations

import math
import struct
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Wedge

from tsrrlca.cli import main
from tsrrlca.sim.draw import PLACE_COLOURS, map_figure
from tsrrlca.sim.geometry import Pose
from tsrrlca.sim.mapfile import bundled_map
from tsrrlca.sim.maps import Map

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@cache
def _map3() -> Map:
    return bundled_map("map3")


def _png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    width, height = struct.unpack(">II", data[16:24])  # the IHDR chunk
    return width, height


def test_map_figure_draws_every_region_obstacle_and_wall() -> None:
    world = _map3()
    ax = map_figure(world).axes[0]
    fills = [p.get_facecolor() for p in ax.patches]
    region_patches = [c for c in fills if c[:3] in _rgb(PLACE_COLOURS.values())]
    assert len(region_patches) == len(world.regions)
    segment_counts = sorted(len(c.get_segments()) for c in ax.collections)
    assert len(world.walls) in segment_counts  # the walls
    assert len(world.doors) in segment_counts  # the door openings
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"in-room", "in-door", "in-corridor", "wall", "obstacle", "goal"} <= set(legend)
    assert "in-intersection" not in legend  # map3 has none


def _rgb(colours: object) -> list[tuple[float, float, float]]:
    from matplotlib.colors import to_rgb

    return [to_rgb(c) for c in colours]


def test_map_figure_with_a_robot_draws_its_181_beams_and_4_sonars() -> None:
    world = _map3()
    pose = Pose(4.05, 5.0, math.pi / 2)  # in the hallway, facing north
    ax = map_figure(world, pose).axes[0]
    beams = [
        c for c in ax.collections if isinstance(c, LineCollection) and len(c.get_segments()) == 181
    ]
    assert len(beams) == 1
    ends = np.array([s[1] for s in beams[0].get_segments()])
    # Straight ahead the beam ends on the north wall (y = 8); to the left, on the hallway's
    # west wall (x = 3.3), 0.75 m away.
    assert ends[90] == pytest.approx([4.05, 8.0])
    assert ends[180] == pytest.approx([3.3, 5.0])
    wedges = [p for p in ax.patches if isinstance(p, Wedge)]
    assert len(wedges) == 4
    assert any(isinstance(p, Circle) and p.center == pytest.approx((4.05, 5.0)) for p in ax.patches)
    assert "in-corridor" in ax.get_title()


def test_show_map_writes_pngs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plain = tmp_path / "map3.png"
    assert main(["show-map", "map3", "-o", str(plain), "--dpi", "60"]) == 0
    assert f"wrote {plain}" in capsys.readouterr().out
    width, height = _png_size(plain)
    assert width > 300 and height > 200

    with_robot = tmp_path / "sub" / "robot.png"
    assert (
        main(["show-map", "map3", "-o", str(with_robot), "--robot", "4.05,5,90", "--dpi", "60"])
        == 0
    )
    assert _png_size(with_robot) == (width, height)
    assert with_robot.stat().st_size > plain.stat().st_size  # the rays add detail


def test_show_map_draws_the_robot_at_a_start_of_the_map(tmp_path: Path) -> None:
    by_name = tmp_path / "hallway.png"
    by_pose = tmp_path / "pose.png"
    # map3's start "hallway" is (4.05, 7.4) facing -90 degrees.
    assert main(["show-map", "map3", "-o", str(by_name), "--robot", "hallway", "--dpi", "60"]) == 0
    assert (
        main(["show-map", "map3", "-o", str(by_pose), "--robot=4.05,7.4,-90", "--dpi", "60"]) == 0
    )
    assert by_name.read_bytes() == by_pose.read_bytes()


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("4,5", "--robot 4,5: not a start of map 'map3' (starts: hallway, living_room, study) "
         "and not X,Y,THETA_DEG"),
        ("attic", "--robot attic: not a start of map 'map3'"),
        ("4,five,90", "--robot 4,five,90: 'five' is not a number"),
        ("4,5,nan", "--robot 4,5,nan: expected finite numbers, got 'nan'"),
    ],
)  # fmt: skip
def test_show_map_refuses_malformed_robot_values(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str, fragment: str
) -> None:
    assert main(["show-map", "map3", "-o", str(tmp_path / "x.png"), "--robot", value]) == 1
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("20,5,0", "point (20.00, 5.00) in map 'map3' is outside the map (0..8 x 0..8 m)"),
        ("1.0,7.0,0", "point (1.00, 7.00) in map 'map3' is inside obstacle 'bed'"),
        # the hallway's west wall is x = 3.3: 0.05 m away, less than the robot radius
        ("3.35,5.0,0", "is not free: 0.05 m from the nearest wall or obstacle, "
         "expected at least 0.25 m"),
        ("--robot=-1,2,0", "point (-1.00, 2.00) in map 'map3' is outside the map"),
    ],
    ids=["outside the map", "on the bed", "against a wall", "negative x"],
)  # fmt: skip
def test_show_map_refuses_a_robot_where_it_cannot_be(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str, fragment: str
) -> None:
    robot = [value] if value.startswith("--") else ["--robot", value]
    assert main(["show-map", "map3", "-o", str(tmp_path / "x.png"), *robot]) == 1
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_show_map_refuses_other_picture_types(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["show-map", "map3", "-o", str(tmp_path / "x.jpg")]) == 1
    assert "expected a .png file name" in capsys.readouterr().err
