"""The cell model as the editor has it: loaded from the open buffer when there is one, and where each name is defined."""
from __future__ import annotations

import re

from runtime.cellmodel import CellModel, load_cell, loads_cell


def load_cell_text(text: str, path: str) -> CellModel:
    """A cell model from the text of its TOML (an editor's unsaved buffer); raises CellModelError."""
    return loads_cell(text, path)


def load(path: str, buffer: str | None) -> CellModel:
    return load_cell(path) if buffer is None else load_cell_text(buffer, path)


def _table_pattern(*keys: str) -> re.Pattern:
    parts = r"\s*\.\s*".join(rf"(?:{re.escape(k)}|\"{re.escape(k)}\")" for k in keys)
    return re.compile(rf"^[ \t]*\[[ \t]*{parts}[ \t]*\]", re.MULTILINE)


def definition_line(text: str, cell: CellModel, name: str) -> int | None:
    """The 1-based line of the TOML table that defines object or side `name`, or of its first mention."""
    keys: tuple[str, ...]
    if name in cell.objects:
        keys = ("objects", name)
    elif name in cell.sides:
        keys = ("objects", cell.sides[name].obj, "sides", name)
    else:
        return None
    m = _table_pattern(*keys).search(text) or re.search(rf"^[ \t]*\"?{re.escape(name)}\"?\s*=", text, re.MULTILINE)
    return text.count("\n", 0, m.start()) + 1 if m else None
