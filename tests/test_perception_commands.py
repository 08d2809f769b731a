"""The perceive, train-place and eval-perception commands on the bundled maps."""

from __future__ import annotations

import json

import pytest

from tsrrlca.cli import main
from tsrrlca.perception.place import PlaceClassifier, default_classifier


def test_perceive_prints_table_1_and_draws(tmp_path, capsys):
    out = tmp_path / "overlay.png"
    assert main(["perceive", "--map", "map1", "--robot", "5,4.5,90", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    header = next(
        i for i, line in enumerate(lines) if line.split() == ["N", "DL", "thetaL", "A", "T"]
    )
    first = lines[header + 1].split()
    assert first[0] == "1" and first[-1] in {"r", "l", "w", "c", "o"}
    # the office_1 door (2.0-2.9, 5.5) is 1 m ahead and 2.1-3.0 m to the left
    assert "door: landmarks" in text
    assert "place: in-corridor" in text or "place: in-room" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_perceive_outside_the_map_is_an_error(capsys):
    assert main(["perceive", "--map", "map3", "--robot", "20,1,0"]) == 1
    assert "outside map" in capsys.readouterr().err


def test_eval_perception_json(capsys):
    assert main(["eval-perception", "--map", "map3", "--poses", "8", "--seed", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["poses"] == 8
    assert set(data["place"]) == {"accuracy", "confusion"}
    for kind in ("doors", "corners", "walls"):
        assert {"precision", "recall"} <= set(data[kind])


def test_eval_perception_table(capsys):
    assert main(["eval-perception", "--map", "map3", "--poses", "4"]) == 0
    text = capsys.readouterr().out
    assert "precision" in text and "place accuracy" in text


def test_train_place_writes_a_model(tmp_path, capsys):
    out = tmp_path / "model.json"
    args = ["train-place", "--map", "map3", "--poses", "40", "--clusters", "4", "-o", str(out)]
    assert main(args) == 0
    model = PlaceClassifier.load(out)
    assert model.info["map"] == "map3" and model.info["poses"] == 40
    assert "training accuracy" in capsys.readouterr().out


def test_train_place_rejects_zero_poses(tmp_path, capsys):
    out = tmp_path / "model.json"
    with pytest.raises(SystemExit) as exit_info:
        main(["train-place", "--map", "map1", "--poses", "0", "-o", str(out)])
    assert exit_info.value.code == 2
    assert "argument --poses: expected a positive integer, got 0" in capsys.readouterr().err
    assert not out.exists()


def test_train_place_defaults_are_the_committed_models_settings(capsys):
    """Without --poses and --clusters, train-place trains as the committed model was trained,
    and its help says so."""
    info = default_classifier().info
    with pytest.raises(SystemExit) as exit_info:
        main(["train-place", "--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"scans to train on (default {info['poses']})" in text
    assert f"k-means clusters (default {info['k']})" in text
