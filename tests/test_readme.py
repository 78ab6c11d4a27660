"""The README's Python examples run as written (issue 31): each ```python block in order,
in one namespace, in a fresh directory; a block whose first line says it is not run by
the tests (a cluster's address) is only compiled."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_its_examples():
    assert len(BLOCKS) >= 3 and "railcrash.run(" in BLOCKS[0]


def test_the_readme_examples_run(tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, block in enumerate(BLOCKS):
        code = compile(block, f"README.md python block {i + 1}", "exec")
        if "not run by the tests" in block.splitlines()[0]:
            continue
        exec(code, namespace)
    # The last block reads back the store the second wrote: its 3 × 2 grid.
    assert (tmp_path / "sweep.parquet").exists()
    assert len(namespace["df"]) == 3 * 2
