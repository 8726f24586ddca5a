"""A cell seen through a wrapper: every attribute is the inner cell's unless the wrapper has its own."""
from __future__ import annotations

from runtime.cell import Backend


class CellWrapper(Backend):
    def __init__(self, inner):
        self.inner = inner

    def refusal(self, prim) -> str | None:
        """A wrapper executes what its inner cell executes, no more and no less."""
        return self.inner.unsupported(prim)

    def __getattr__(self, name):            # only called for what the wrapper does not define
        return getattr(self.inner, name)
