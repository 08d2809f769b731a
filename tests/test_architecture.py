"""The package's layers point one way (docs/architecture.md): no import climbs the ladder
beyond the edges the page lists, and no module below the command line imports a command
module. The graph comes from ``benchmarks/package_graph.py``, which reads the sources."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from tsrrlca import PROJECT_ROOT

#: The upward edges docs/architecture.md lists, with what would remove each.
KNOWN_UPWARD = {
    ("tsrrlca.learning.rq_learning", "tsrrlca.control.similar"),
    ("tsrrlca.learning.evaluation", "tsrrlca.control.similar"),
    ("tsrrlca.learning.episodes", "tsrrlca.control.safety"),
    ("tsrrlca.perception.evaluation", "tsrrlca.pipeline"),
    ("tsrrlca.perception.evaluation", "tsrrlca.relational.prolog"),
}


def _graph():
    path = PROJECT_ROOT / "benchmarks" / "package_graph.py"
    spec = importlib.util.spec_from_file_location("package_graph", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("package_graph", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_no_new_upward_edge() -> None:
    graph = _graph()
    edges = {(i.importer, i.imported) for i in graph.upward(graph.imports())}
    assert edges <= KNOWN_UPWARD, sorted(edges - KNOWN_UPWARD)


def test_the_page_lists_every_known_edge() -> None:
    page = (PROJECT_ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    for importer, imported in KNOWN_UPWARD:
        short = [name.removeprefix("tsrrlca.") for name in (importer, imported)]
        assert f"`{short[0]}`" in page and f"`{short[1]}`" in page, (importer, imported)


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
