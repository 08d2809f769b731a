"""``tsrrlca demo``: the first README command until the full reproduction exists."""

from __future__ import annotations

from tsrrlca.cli import main
from tsrrlca.traces.format import read_trace


def test_demo_drives_every_bundled_map_and_draws_it(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path), "--seed", "7"]) == 0
    for name in ("map1", "map2", "map3"):
        out = tmp_path / name
        for picture in ("navigate.png", "follow.png", "sensors.png"):
            assert (out / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        navigation = read_trace(out / "navigate-000.npz")
        assert navigation.header.task == "navigate"
        assert not navigation.truth.hits.any()
        assert read_trace(out / "follow-000.npz").header.task == "follow"
    assert str(tmp_path) in capsys.readouterr().out
