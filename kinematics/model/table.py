"""What a bound model needs of its topology's parametric model, as plain data (no sympy)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ModelTable:
    """What a bound model needs of its topology's parametric model, as plain data (no sympy).

    Written to the topology's cache next to the generated code, so that a warm run binds a
    geometry without deriving, or even importing, the symbolic model.
    """

    n_x: int
    """dim X."""
    n_p: int
    """Size of the geometry vector p."""
    n_links: int
    """Links including the base (index 0)."""
    rows: tuple[tuple[int, str, bool], ...]
    """Per row of F(X, p): (constraint index, component, is a length)."""
    pattern: tuple[tuple[int, ...], ...]
    """Per row, the columns of E_k that are not identically zero for some geometry."""
    welds: tuple[int, ...]
    """Constraint index of each link-coincidence constraint (the order of the weld traces)."""

    @property
    def n_rows(self) -> int:
        """Rows of F(X, p)."""
        return len(self.rows)

    def to_json(self) -> dict:
        """A JSON-serialisable form (lists)."""
        return {"n_x": self.n_x, "n_p": self.n_p, "n_links": self.n_links,
                "rows": [list(r) for r in self.rows], "pattern": [list(p) for p in self.pattern],
                "welds": list(self.welds)}

    @classmethod
    def from_json(cls, d: dict) -> ModelTable:
        """Inverse of :meth:`to_json`; raises KeyError, TypeError or ValueError on a malformed dict."""
        rows = tuple((int(c), str(k), bool(b)) for c, k, b in d["rows"])
        pattern = tuple(tuple(int(j) for j in p) for p in d["pattern"])
        if len(pattern) != len(rows):
            raise ValueError("pattern and rows differ in length")
        return cls(int(d["n_x"]), int(d["n_p"]), int(d["n_links"]), rows, pattern,
                   tuple(int(w) for w in d["welds"]))
