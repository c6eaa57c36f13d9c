"""Small helpers shared by the evaluator's reports: Markdown tables, CSV files, figures."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path


def pyplot():
    """matplotlib's pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    return path


def fmt(x, digits: int = 3) -> str:
    """A number for a table (``-`` for None or NaN)."""
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "-"
    return f"{x:.{digits}f}"


def md_table(headers: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A GitHub Markdown table."""
    lines = [
        "| " + " | ".join(str(h) for h in headers) + " |",
        "|" + "|".join("---" for _ in headers) + "|",
    ]
    for r in rows:
        lines.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(lines)


def write_csv(path: Path, rows: Sequence[Mapping], columns: Sequence[str]) -> Path:
    """Rows (dicts) as CSV with exactly ``columns`` in that order."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: _cell(r.get(c)) for c in columns})
    return path


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return v


def read_csv(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def out_dir(out) -> Path:
    """``out`` as a directory that exists; the error names the argument."""
    if out is None or (isinstance(out, str) and not out.strip()):
        raise ValueError(f"out must be a directory path, got {out!r}")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ValueError(f"out must be a directory, but {str(p)!r} is a file")
    p.mkdir(parents=True, exist_ok=True)
    return p


__all__ = ["fmt", "md_table", "out_dir", "pyplot", "read_csv", "save", "write_csv"]


def write_markdown(path: Path, lines: Sequence[str], figures: Mapping[str, Path] = ()) -> Path:
    """Write a Markdown report: ``lines``, then a "Figures" section that embeds each figure
    (saved beside the report, so it is linked by file name)."""
    lines = list(lines)
    if figures:
        lines += ["## Figures", ""]
        for name, fig in dict(figures).items():
            lines += [f"![{name}]({Path(fig).name})", ""]
    path.write_text("\n".join(lines) + "\n")
    return path
