"""The README's quickstart runs the slope table right after the set-up and shows its figure;
every figure the evaluator's docs show is shipped."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_quickstart_is_the_slope_table():
    text = (ROOT / "README.md").read_text()
    first = re.search(r"```bash\n(.*?)```", text, flags=re.S).group(1).splitlines()
    assert first[0].startswith('pip install -e ".[dev]"')
    assert first[1].startswith("truckgym slope-table --quick")
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert any("slope_table" in p for p in images)
    for p in images:
        assert (ROOT / p).is_file(), p


def test_the_eval_docs_figures_exist():
    text = (ROOT / "docs" / "eval.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert len(images) >= 6
    for p in images:
        assert (ROOT / "docs" / p).is_file(), p
