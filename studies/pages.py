"""What the study scripts' pages share: Markdown tables, the command line that made a page, and
a page written beside the results it is made from (docs/NAME.md and docs/NAME.json)."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def row(cells: Iterable[object]) -> str:
    """One row of a Markdown table: ``| a | b |``."""
    return "| " + " | ".join(str(cell) for cell in cells) + " |"


def table_head(columns: Iterable[str]) -> str:
    """A Markdown table's header row and the separator row under it."""
    columns = list(columns)
    return row(columns) + "\n" + row("---" for _ in columns)


def table(columns: Iterable[str], rows: Iterable[Iterable[object]]) -> str:
    """A Markdown table: its header, then one row per sequence of cells."""
    return "\n".join([table_head(columns), *(row(cells) for cells in rows)])


def script(file: str) -> str:
    """A study script (its ``__file__``) as the repository's root sees it: ``studies/NAME.py``."""
    return Path(file).resolve().relative_to(ROOT).as_posix()


def command(file: str, arguments: str = "") -> str:
    """The command line that runs a study script (its ``__file__``) from the repository's root:
    ``python studies/NAME.py ARGUMENTS``."""
    return f"python {script(file)} {arguments}".rstrip()


def write_page(page_path: Path, page: str, results: Any) -> None:
    """The page (Markdown) and, beside it with the suffix .json, the results it is made from."""
    page_path.write_text(page)
    page_path.with_suffix(".json").write_text(json.dumps(results, indent=1, default=float) + "\n")


def read_results(path: Path) -> Any:
    """Results a study stored (docs/NAME.json), as written by ``write_page``."""
    return json.loads(path.read_text())
