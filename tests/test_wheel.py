"""The package as ``pip install .`` gives it: a wheel built from the checkout carries every
module, the Prolog modules of ``prolog/``, the bundled maps of ``maps/`` and the place models,
and its ``tsrrlca`` command, run in another folder, answers as the checkout's does.

The wheel is built without build isolation (the test environment's setuptools) and installed
into a new virtual environment that borrows this one's dependencies through a ``.pth`` file, so
nothing is downloaded.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tsrrlca import MAPS_DIR, PACKAGE_DIR, PROJECT_ROOT, PROLOG_DIR
from tsrrlca.relational.prolog import find_swipl

#: What the wheel's command and the checkout's are both asked: an r-state (maps, perception's
#: place model, Prolog) and the landmarks with the second place model.
COMMANDS = [
    ["rstate", "--map", "map2", "--robot", "spine", "--goal", "meeting_room", "--json"],
    ["perceive", "--map", "val1", "--robot", "14.0,5.9,180", "--place-model", "forest"],
]


def _run(command: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"{command}: {done.stderr[-3000:]}"
    return done.stdout


def _posix(path: Path, root: Path) -> str:
    return path.relative_to(root).as_posix()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel of a copy of the checkout (a build leaves build/ and egg-info behind)."""
    root = tmp_path_factory.mktemp("wheel")
    source = root / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(PROJECT_ROOT / name, source / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(PACKAGE_DIR, source / "tsrrlca", ignore=ignore)
    shutil.copytree(PROLOG_DIR, source / "prolog", ignore=ignore)
    shutil.copytree(MAPS_DIR, source / "maps", ignore=ignore)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    build = [*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index"]
    _run([*build, "-w", str(root / "dist"), str(source)], cwd=root)
    (built,) = (root / "dist").glob("tsrrlca-*.whl")
    return built


def test_the_wheel_carries_the_modules_prolog_maps_and_place_models(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {
        f"tsrrlca/{p.relative_to(PACKAGE_DIR).as_posix()}" for p in PACKAGE_DIR.rglob("*.py")
    }
    missing = sorted(modules - {n for n in names if n.endswith(".py")})
    assert not missing, f"not in the wheel (list their packages in pyproject.toml): {missing}"
    assert {n for n in names if n.endswith(".py")} == modules
    data = {
        *(f"tsrrlca/_data/prolog/{p.name}" for p in PROLOG_DIR.glob("*.pl")),
        *(
            f"tsrrlca/_data/maps/{p.relative_to(MAPS_DIR).as_posix()}"
            for p in MAPS_DIR.rglob("*.yaml")
        ),
        "tsrrlca/perception/place_model.json",
        "tsrrlca/perception/place_forest.json",
        "tsrrlca/perception/place_buildings.json",
    }
    assert {n for n in names if n.startswith("tsrrlca/") and not n.endswith(".py")} == data
    assert len([n for n in data if n.endswith(".pl")]) >= 9 and len(data) >= 16


def test_the_installed_command_answers_as_the_checkout_in_another_folder(
    wheel: Path, tmp_path: Path
) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                   cwd=tmp_path).strip()  # fmt: skip
    # the dependencies: this environment's site-packages, after the venv's own (its tsrrlca)
    Path(purelib, "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q", "--python"]
    _run([*pip, str(python), "install", "--no-deps", "--no-index", str(wheel)], cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["TSRRLCA_SWIPL"] = str(find_swipl().swipl)
    where = _run([str(python), "-c", "import tsrrlca; print(tsrrlca.PROLOG_DIR)"], elsewhere, env)
    assert Path(where.strip()) == Path(purelib) / "tsrrlca" / "_data" / "prolog"
    answers = []
    for command in COMMANDS:
        installed = _run([str(venv / "bin" / "tsrrlca"), *command], elsewhere, env)
        checkout = _run([sys.executable, "-m", "tsrrlca.cli", *command], PROJECT_ROOT)
        assert installed == checkout
        answers.append(installed)
    rstate = json.loads(answers[0])
    assert rstate["map"] == "map2" and rstate["rstate"]["place"]
    assert "place" in answers[1]
