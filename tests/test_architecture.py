"""The package's layers point one way (docs/architecture.md): no import climbs the ladder, and
no module below the command line imports a command module. The graph comes from
``benchmarks/package_graph.py``, which reads the sources."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from tsrrlca import PROJECT_ROOT


def _graph():
    path = PROJECT_ROOT / "benchmarks" / "package_graph.py"
    spec = importlib.util.spec_from_file_location("package_graph", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("package_graph", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_no_upward_edge() -> None:
    graph = _graph()
    edges = sorted((i.importer, i.imported) for i in graph.upward(graph.imports()))
    assert edges == []


def test_the_graph_sees_an_upward_edge(tmp_path: Path) -> None:
    """The reader itself, on a made-up package: sim importing learning inside a function is
    an upward edge; learning importing sim is not; a TYPE_CHECKING import is left out."""
    graph = _graph()
    package = tmp_path / "tsrrlca"
    for sub in ("sim", "learning"):
        (package / sub).mkdir(parents=True)
        (package / sub / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "sim" / "world.py").write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from tsrrlca.learning.policy import Policy\n"
        "def run():\n    from tsrrlca.learning import policy\n"
    )
    (package / "learning" / "policy.py").write_text("from tsrrlca.sim.world import run\n")
    found = graph.imports(package)
    assert {(i.importer, i.imported, i.lazy) for i in found} == {
        ("tsrrlca.sim.world", "tsrrlca.learning", True),
        ("tsrrlca.learning.policy", "tsrrlca.sim.world", False),
    }
    assert [(i.importer, i.imported) for i in graph.upward(found)] == [
        ("tsrrlca.sim.world", "tsrrlca.learning")
    ]
