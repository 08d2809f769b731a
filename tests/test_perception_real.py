"""Perception on real laser scans: five scans of three buildings, labelled by hand.

``tests/data/real-scans.log`` holds five FLASER lines copied from the CARMEN logs of Radish (the
scan-matched logs of acschaefer/ple): ACES (180 beams), Orebro (181) and Freiburg 101 (360); the
file's header names each scan. The truth below was drawn by eye from each scan's picture
(``tsrrlca perceive --log tests/data/real-scans.log --scan N -o pic.png``) and the log's map:
the place, the walls that bound it (robot frame, m, x forward, y left) and, where the scan shows
them plainly, the doors. These five scans are not a measure of accuracy (docs/perception.md has
the figures over the whole logs); they pin down that any laser is read, and read right.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from real_scans import EXCERPT, TRUTH, as_labelled

from tsrrlca.cli import main
from tsrrlca.errors import TsrrlcaError
from tsrrlca.perception.logs import laser_scan, read_carmen_log
from tsrrlca.perception.percept import analyse
from tsrrlca.perception.readings import laser_readings, sonar_readings


@pytest.fixture(scope="module")
def scans():
    return read_carmen_log(EXCERPT)


def _segment_distance(p: np.ndarray, line: tuple[float, float, float, float]) -> float:
    a, b = np.array(line[:2]), np.array(line[2:])
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_the_excerpt_reads_any_beam_count(scans):
    assert [len(s.scan.laser_ranges) for s in scans] == [180, 180, 181, 181, 360]
    for s in scans:
        angles = s.scan.laser_angles
        assert angles[0] == pytest.approx(-math.pi / 2)
        step = np.diff(angles)
        assert np.allclose(step, math.radians(0.5 if len(angles) >= 360 else 1.0))
        assert len(s.scan.sonar_ranges) == 0  # real logs have no sonars
        laser = laser_readings(s.scan)
        assert laser.max_range == 8.0  # the 50-82 m of the SICK lasers read as the paper's 8 m
        assert laser.ranges.max() <= 8.0
        assert len(sonar_readings(s.scan).ranges) == 0


@pytest.mark.parametrize("index", sorted(TRUTH))
def test_place_and_walls_as_labelled(scans, index):
    _, walls, _ = TRUTH[index]
    analysis = analyse(scans[index].scan)
    assert as_labelled(analysis.percept.place, index)
    for wall in walls:
        direction = math.degrees(math.atan2(wall[3] - wall[1], wall[2] - wall[0])) % 180.0
        found = [
            s
            for s in analysis.segments
            if _segment_distance(s.nearest_point(), wall) <= 0.3
            and min(abs(s.direction_deg - direction), 180 - abs(s.direction_deg - direction))
            <= 15.0
        ]
        assert found, f"scan {index}: no wall along {wall}"


@pytest.mark.parametrize("index", [k for k, (_, _, doors) in TRUTH.items() if doors == []])
def test_no_false_doors_where_none_are_labelled(scans, index):
    doors = analyse(scans[index].scan).percept.doors
    if index == 3:
        pytest.xfail("furniture: pairs of chair and table legs 0.5-1.4 m apart read as doors")
    assert doors == ()


def test_laser_scan_from_laserscan_fields():
    scan = laser_scan([1.0, np.inf, 30.0, 2.0], angle_min=-0.1, angle_increment=0.05, range_max=40)
    laser = laser_readings(scan)
    assert laser.angles.tolist() == pytest.approx([-0.1, -0.05, 0.0, 0.05])
    assert laser.ranges.tolist() == [1.0, 8.0, 8.0, 2.0]
    assert laser.echo.tolist() == [True, False, False, True]


def test_a_bad_log_line_names_the_file_and_line(tmp_path):
    bad = tmp_path / "bad.log"
    bad.write_text("# comment\nODOM 0 0 0\nFLASER 3 1.0 2.0\n")
    with pytest.raises(TsrrlcaError, match=r"bad.log: line 3: FLASER with 3 beams"):
        read_carmen_log(bad)


def test_perceive_a_logged_scan(tmp_path, capsys):
    out = tmp_path / "scan.png"
    assert main(["perceive", "--log", str(EXCERPT), "--scan", "1", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "scan 1" in text and "180 beams, no sonars" in text
    assert "place: in-corridor" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["perceive", "--log", str(EXCERPT), "--scan", "5"]) == 1
    assert "it has 5" in capsys.readouterr().err


def test_eval_perception_on_a_log_counts_and_draws_the_places(tmp_path, capsys):
    out = tmp_path / "places.png"
    assert main(["eval-perception", "--log", str(EXCERPT), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "5 scans, no ground truth" in text and "in-corridor" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
