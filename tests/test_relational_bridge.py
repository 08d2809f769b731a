"""The janus bridge: finding SWI-Prolog, loading prolog/ loudly, errors, data in and out."""

from __future__ import annotations

import dataclasses
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import tsrrlca
from tsrrlca.errors import PrologError
from tsrrlca.relational.prolog import PrologBridge, bridge, find_swipl, rstate_to_prolog
from tsrrlca.relational.rstate import KEY_ELEMENTS, FrameFacts, RelationalSettings
from tsrrlca.sim.geometry import Pose
from tsrrlca.vocabulary import Landmark, Place

REAL = find_swipl()


def fake_swipl(directory: Path, version: int) -> Path:
    """A ``swipl`` that reports SWI-Prolog version ``version`` (e.g. 90004 for 9.0.4)."""
    directory.mkdir(parents=True, exist_ok=True)
    script = directory / "swipl"
    script.write_text(
        f"#!/bin/sh\necho 'PLBASE=\"{directory}\";'\necho 'PLVERSION=\"{version}\";'\n"
    )
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


def test_environment_variable_wins(tmp_path: Path) -> None:
    found = find_swipl({"TSRRLCA_SWIPL": str(REAL.swipl)}, record=tmp_path / "none", path="")
    assert found == REAL
    assert found.version >= (9, 1, 12)
    assert (found.home / "boot.prc").is_file() or (found.home / "boot").is_dir()


def test_environment_variable_must_be_usable(tmp_path: Path) -> None:
    old = fake_swipl(tmp_path / "old", 90004)
    with pytest.raises(PrologError, match=r"TSRRLCA_SWIPL=.*is 9\.0\.4.*bootstrap setup"):
        find_swipl({"TSRRLCA_SWIPL": str(old)}, record=tmp_path / "none", path="")
    with pytest.raises(PrologError, match="does not run"):
        find_swipl({"TSRRLCA_SWIPL": str(tmp_path / "missing")}, record=tmp_path / "n", path="")


def test_record_file_comes_before_path(tmp_path: Path) -> None:
    old = fake_swipl(tmp_path / "old", 90004)
    record = tmp_path / "tsrrlca-swipl"
    record.write_text(f"{REAL.swipl}\n")
    assert find_swipl({}, record=record, path=str(old.parent)) == REAL


def test_too_old_swipl_on_path_is_refused(tmp_path: Path) -> None:
    old = fake_swipl(tmp_path / "old", 90004)
    with pytest.raises(PrologError) as error:
        find_swipl({}, record=tmp_path / "none", path=str(old.parent))
    message = str(error.value)
    assert "9.0.4" in message
    assert "run: python3 -m tsrrlca.bootstrap setup" in message


def test_new_enough_swipl_on_path(tmp_path: Path) -> None:
    assert find_swipl({}, record=tmp_path / "none", path=str(REAL.swipl.parent)) == REAL


def test_nothing_found(tmp_path: Path) -> None:
    with pytest.raises(PrologError, match=r"no swipl on PATH.*bootstrap setup"):
        find_swipl({}, record=tmp_path / "none", path=str(tmp_path))


def test_wrong_home_and_old_swipl_first_on_path_do_not_matter(tmp_path: Path) -> None:
    """A process whose environment points at another SWI-Prolog still embeds the right one."""
    old = fake_swipl(tmp_path / "old", 90004)
    env = {
        **os.environ,
        "PATH": f"{old.parent}{os.pathsep}{os.environ.get('PATH', '')}",
        "SWI_HOME_DIR": str(tmp_path / "old"),
        "TSRRLCA_SWIPL": str(REAL.swipl),
    }
    code = (
        "from tsrrlca.relational.prolog import bridge\n"
        "print(bridge().query_once('current_prolog_flag(version, V)')['V'])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    v = REAL.version
    assert int(result.stdout.strip()) == v[0] * 10000 + v[1] * 100 + v[2]
    # The same environment without the bridge: janus starts with the wrong home and the
    # whole process aborts.
    plain = subprocess.run(
        [sys.executable, "-c", "import janus_swi"], env=env, capture_output=True, timeout=60
    )
    assert plain.returncode != 0


def test_only_the_bridge_imports_janus() -> None:
    package = Path(tsrrlca.__file__).parent
    importers = sorted(
        str(p.relative_to(package))
        for p in package.rglob("*.py")
        if "import janus" in p.read_text(encoding="utf-8")
    )
    assert importers == ["relational/prolog.py"]


def test_syntax_error_names_file_and_line(tmp_path: Path) -> None:
    (tmp_path / "broken_syntax.pl").write_text(
        ":- module(broken_syntax, [p/1]).\np(X) :- X = a b.\n"
    )
    with pytest.raises(PrologError) as error:
        PrologBridge(prolog_dir=tmp_path)
    message = str(error.value)
    assert f"{tmp_path / 'broken_syntax.pl'}:2" in message
    assert "Syntax error" in message


def test_warnings_fail_loudly_too(tmp_path: Path) -> None:
    (tmp_path / "singleton_warning.pl").write_text(
        ":- module(singleton_warning, [q/1]).\nq(X) :- true.\n"
    )
    with pytest.raises(PrologError, match=r"singleton_warning\.pl:2.*Singleton"):
        PrologBridge(prolog_dir=tmp_path)


def test_no_prolog_files(tmp_path: Path) -> None:
    with pytest.raises(PrologError, match="no Prolog files"):
        PrologBridge(prolog_dir=tmp_path)


def test_prolog_exception_becomes_prolog_error() -> None:
    with pytest.raises(PrologError, match="py_frame"):
        bridge().call("py_rstate_raction", ("not", "a", "frame"))
    with pytest.raises(PrologError, match="Type error"):
        bridge().query_once("discretization:orientation(A, _)", {"A": "ahead"})


def test_bad_place_is_reported_with_prologs_message() -> None:
    facts = FrameFacts((), Place.ROOM, Pose(0.0, 0.0, 0.0), (1.0, 0.0))
    shape = list(bridge_frame(facts))
    shape[1] = "in-garden"
    with pytest.raises(PrologError, match="in-garden"):
        bridge().call("py_rstate_raction", tuple(shape))


def bridge_frame(facts: FrameFacts) -> tuple:
    from tsrrlca.relational.prolog import frame_to_prolog

    return frame_to_prolog(facts)


def test_values_are_data_not_query_text() -> None:
    sneaky = "x'), halt, ('"
    answer = bridge().query_once("atom_length(A, N), atom(A)", {"A": sneaky})
    assert answer["N"] == len(sneaky)


def test_numpy_values_are_sent_as_floats() -> None:
    np = pytest.importorskip("numpy")
    landmark = Landmark(float(np.float64(2.0)), float(np.float32(10.0)), 1.0, "w")
    facts = FrameFacts((landmark,), Place.CORRIDOR, Pose(np.float64(0.0), 0.0, 0.0), (3.0, 0.0))
    rstate = bridge().rstate(facts)
    assert rstate.walls[0].distance_m == 2.0
    assert rstate.place == Place.CORRIDOR


def test_query_gives_every_answer() -> None:
    answers = [a["X"] for a in bridge().query("between(1, 3, X)")]
    assert answers == [1, 2, 3]
    with pytest.raises(PrologError, match="instantiated"):
        list(bridge().query("atom_length(_A, N), integer(N)"))


def test_key_elements_take_kind_at_distance() -> None:
    """``walls@close`` keys on the walls within 1.5 m; Python's key is Prolog's."""
    near_wall = Landmark(1.2, 0.0, 1.0, "w")
    far_wall = Landmark(3.0, 45.0, 1.0, "w")
    facts = FrameFacts((near_wall, far_wall), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0))
    prolog = bridge().keyed(("doors", "walls@close"))
    assert prolog.settings().key_elements == ("doors", "walls@close")
    rstate = prolog.rstate(facts)
    assert rstate.key.walls == (("front", "close", "small"),)
    assert prolog.rstate_key(rstate) == rstate.key
    assert bridge().rstate(facts).key.walls == ()


@pytest.mark.parametrize("spec", ["walls@nowhere", "chairs", "walls@", "walls@hit@close"])
def test_bad_key_element_specs_are_refused(spec: str, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=f"key_elements: expected a kind .* got '{spec}'"):
        RelationalSettings(key_elements=("doors", spec))
    rstate = bridge().rstate(FrameFacts((), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0)))
    with pytest.raises(ValueError, match=f"got '{spec}'"):
        bridge().rstate_key(rstate, ("doors", spec))
    with pytest.raises(PrologError, match="key_element_spec"):
        bridge().call("py_rstate_key", ["doors", spec], rstate_to_prolog(rstate))
    with pytest.raises(PrologError, match="key_element_spec"):
        bridge().query_once(
            "trace_db:trace_db_open(Dir, Kinds, _)", {"Dir": str(tmp_path), "Kinds": [spec]}
        )
    assert bridge().settings().key_elements == KEY_ELEMENTS


def test_the_key_is_a_value_prolog_keeps_its_own_default() -> None:
    """A key passed to the bridge keys that call only; a bridge keyed otherwise shares the
    engine and leaves the process's bridge and Prolog's setting (an interactive session's
    default) as they were; configuring a bridge never changes its key."""
    prolog = bridge()
    wall = Landmark(0.2, 0.0, 1.0, "w")  # a wall the robot touches: in the default key
    facts = FrameFacts((wall,), Place.ROOM, Pose(0.0, 0.0, 0.0), (5.0, 0.0))
    doors_only = prolog.rstate(facts, ("doors",))
    assert doors_only.key.walls == () and doors_only.key_elements == ("doors",)
    assert prolog.rstate(facts).key.walls == (("front", "hit", "small"),)
    assert prolog.rstate_key(doors_only) == prolog.rstate(facts).key  # the bridge's key
    assert prolog.rstate_key(doors_only, ("doors",)) == doors_only.key
    keyed = prolog.keyed(["doors"])
    assert keyed.key_elements == ("doors",) and keyed is not prolog
    assert keyed.rstate(facts).key == doors_only.key
    assert keyed.rstate(facts, KEY_ELEMENTS).key == prolog.rstate(facts).key
    assert prolog.keyed(KEY_ELEMENTS) is prolog
    assert prolog.key_elements == KEY_ELEMENTS == tuple(prolog.call("py_default_key_elements"))
    refused = f"keys on {','.join(KEY_ELEMENTS)}, the settings on doors;"
    with pytest.raises(ValueError, match=refused):
        prolog.configure(dataclasses.replace(prolog.settings(), key_elements=("doors",)))
    with pytest.raises(AttributeError):
        prolog.key_elements = ("doors",)  # type: ignore[misc]
    with pytest.raises(ValueError, match="got 'chairs'"):
        prolog.keyed(("doors", "chairs"))
