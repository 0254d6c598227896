"""The README's Python quick start runs as printed."""

import re

from conftest import ROOT

from granstat.io import write_packings


def test_the_readme_quick_start_runs(small_packings, tmp_path, capsys):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Python API[^\n]*\n+```python\n(.*?)```", text, re.S)
    assert block, "README has no Python quick start"
    path = tmp_path / "out.h5"
    write_packings(path, list(enumerate(small_packings)), {"ensemble": "readme"})
    exec(block.group(1).replace('"out.h5"', repr(str(path))), {})
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 3
