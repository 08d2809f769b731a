"""Who imports whom among tsrrlca's layers: the table of docs/architecture.md.

Not a speed measure: it reads the sources (``ast``, nothing is imported) and counts the import
statements from one layer to another, at module level and inside functions ("lazy"), with
``if TYPE_CHECKING:`` imports left out (they run only under a type checker). The layers form
a ladder, each built on those before it::

    base -> sim -> perception -> relational -> pipeline -> traces -> learning -> control
         -> experiments -> commands

``base`` is the package's own ``__init__`` and its small standard-library-only modules;
``commands`` are the command line (``cli.py``, ``arguments.py``, ``demo.py``, ``bootstrap.py``)
and every ``commands.py`` / ``*_commands.py``. An import from a layer to one after it on the
ladder is an upward edge.

    .venv/bin/python benchmarks/package_graph.py            # the Markdown table and the edges
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "tsrrlca"

#: The ladder, lowest first.
LAYERS = (
    "base",
    "sim",
    "perception",
    "relational",
    "pipeline",
    "traces",
    "learning",
    "control",
    "experiments",
    "commands",
)
#: Top-level modules of the command line.
COMMAND_LINE = {"tsrrlca.cli", "tsrrlca.arguments", "tsrrlca.demo", "tsrrlca.bootstrap"}


@dataclass(frozen=True)
class Import:
    """One import statement of ``importer`` naming ``imported`` (both module names)."""

    importer: str
    imported: str
    lazy: bool


def module_name(path: Path, package: Path = PACKAGE) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer(module: str, package: Path = PACKAGE) -> str:
    """The layer of a module name (``tsrrlca.relational.similar`` -> ``relational``)."""
    parts = module.split(".")
    if module in COMMAND_LINE or parts[-1] == "commands" or parts[-1].endswith("_commands"):
        return "commands"
    if len(parts) == 1:
        return "base"
    if (package / parts[1]).is_dir():
        return parts[1]
    return parts[1] if parts[1] in LAYERS else "base"


def imports(package: Path = PACKAGE) -> list[Import]:
    """Every import of a tsrrlca module by a tsrrlca module, in file order."""
    found: list[Import] = []
    for path in sorted(package.rglob("*.py")):
        importer = module_name(path, package)

        def visit(node: ast.AST, lazy: bool, importer: str = importer) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                    continue
                inside = lazy or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
                names: list[str] = []
                if isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                    names = [child.module]
                elif isinstance(child, ast.Import):
                    names = [alias.name for alias in child.names]
                found.extend(
                    Import(importer, name, lazy)
                    for name in names
                    if name == "tsrrlca" or name.startswith("tsrrlca.")
                )
                visit(child, inside)

        visit(ast.parse(path.read_text(encoding="utf-8")), False)
    return found


def upward(found: list[Import]) -> list[Import]:
    """The imports from a layer to one after it on the ladder."""
    rank = {name: i for i, name in enumerate(LAYERS)}
    return [i for i in found if rank[layer(i.imported)] > rank[layer(i.importer)]]


def table(found: list[Import]) -> str:
    """Markdown: rows import columns; a cell is ``module-level + lazy`` import statements."""
    eager = Counter((layer(i.importer), layer(i.imported)) for i in found if not i.lazy)
    lazy = Counter((layer(i.importer), layer(i.imported)) for i in found if i.lazy)
    lines = [
        "| imports → | " + " | ".join(LAYERS) + " |",
        "|---" * (len(LAYERS) + 1) + "|",
    ]
    for row in LAYERS:
        cells = []
        for column in LAYERS:
            if row == column:
                cells.append("·")
                continue
            a, b = eager[row, column], lazy[row, column]
            cells.append("" if a + b == 0 else f"{a}" if b == 0 else f"{a}+{b}")
        lines.append(f"| **{row}** | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> int:
    found = imports()
    print(table(found))
    print()
    edges = sorted({(i.importer, i.imported, i.lazy) for i in upward(found)})
    print(f"upward edges: {len(edges)}")
    for importer, imported, lazy in edges:
        print(f"- `{importer}` -> `{imported}`" + (" (inside a function)" if lazy else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
