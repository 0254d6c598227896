"""The README's Python quick start runs as printed, and the extension guide names only what exists."""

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


def test_every_name_in_the_extension_guide_exists():
    """docs/extending.md names modules, classes, functions, rules and files: each one in
    backquotes must exist -- a path in the repository, a ``granstat.`` name that imports, and a
    bare name an attribute of one of the guide's modules (or of a class in one) or a word of the
    workflow's files -- so that the guide cannot drift from the code it describes."""
    import importlib
    import inspect

    text = (ROOT / "docs/extending.md").read_text()
    names = set(re.findall(r"`([^`\n]+)`", text))
    modules = [importlib.import_module(m) for m in sorted({_module_of(n) for n in names if n.startswith("granstat.")})]
    owners = modules + [c for m in modules for _, c in inspect.getmembers(m, inspect.isclass)]
    workflow = " ".join(p.read_text() for p in [ROOT / "Snakefile", *(ROOT / "workflow/rules").glob("*.smk")])
    missing = []
    for name in sorted(names):
        if " " in name or name.startswith("-") or "NN" in name:
            continue  # a command line, an option or a placeholder
        if "/" in name:
            ok = (ROOT / name).exists()
        elif name.startswith("granstat."):
            ok = _resolves(name)
        else:
            head, *rest = name.split(".")
            ok = any(_resolves_in(o, [head, *rest]) for o in owners) or re.search(rf"\b{re.escape(name)}\b", workflow)
        if not ok:
            missing.append(name)
    assert not missing, f"docs/extending.md names what does not exist: {missing}"


def _is_module(name):
    import importlib.util

    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


def _module_of(dotted):
    """The longest prefix of ``dotted`` that is a module."""
    parts = dotted.split(".")
    return next(".".join(parts[:k]) for k in range(len(parts), 0, -1) if _is_module(".".join(parts[:k])))


def _resolves(dotted):
    import importlib

    module = _module_of(dotted)
    return _resolves_in(importlib.import_module(module), dotted[len(module) + 1:].split(".") if dotted != module else [])


def _resolves_in(obj, parts):
    for part in parts:
        if not hasattr(obj, part):
            return False
        obj = getattr(obj, part)
    return True
