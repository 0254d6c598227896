"""The command line: one error path for bad input, nothing lost on interruption, resumable packs."""

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

SMALL = ["--n", "120", "--width", "8"]  # a packing in a fraction of a second


def granstat(*args, cwd=None, check_rc=None, timeout=300):
    res = subprocess.run([sys.executable, "-m", "granstat.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=cwd, timeout=timeout)
    if check_rc is not None:
        assert res.returncode == check_rc, res.stderr
    return res


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Inputs for the bad-input table: a real packing file, a measurement-free results dir, CSVs."""
    d = tmp_path_factory.mktemp("inputs")
    granstat("pack", *SMALL, "--seeds", "0", "-o", d / "good.h5", check_rc=0)
    (d / "truncated.h5").write_bytes((d / "good.h5").read_bytes()[:3000])
    (d / "copy.h5").write_bytes((d / "good.h5").read_bytes())
    # another packing (shifted along the period) written with the other sign of contact_force
    (d / "unbalanced.h5").write_bytes((d / "good.h5").read_bytes())
    with h5py.File(d / "unbalanced.h5", "r+") as f:
        for g in f["realizations"].values():
            g["position"][:, 0] = (g["position"][:, 0] + 0.25) % g.attrs["width"]
            g["contact_force"][...] = -g["contact_force"][()]
    # and one with diameters written as radii (shifted the other way)
    (d / "diameters.h5").write_bytes((d / "good.h5").read_bytes())
    with h5py.File(d / "diameters.h5", "r+") as f:
        for g in f["realizations"].values():
            g["position"][:, 0] = (g["position"][:, 0] + 0.5) % g.attrs["width"]
            g["radius"][...] = 2 * g["radius"][()]
    with h5py.File(d / "foreign.h5", "w") as f:
        f["x"] = np.arange(3)
    (d / "garbage.h5").write_text("not hdf5")
    (d / "text.csv").write_text("name\n" + "\n".join(f"grain{i}" for i in range(300)) + "\n")
    rng = np.random.default_rng(0)
    forces = rng.gamma(2.0, 1.0, 400)
    (d / "two_columns.csv").write_text("id,force\n" + "\n".join(f"{i},{f:.6f}" for i, f in enumerate(forces)) + "\n")
    (d / "semicolon.csv").write_text("id;force\n" + "\n".join(f"{i};{f:.6f}".replace(".", ",")
                                                              for i, f in enumerate(forces)) + "\n")
    (d / "few.csv").write_text("force\n1.0\n2.0\n3.0\n")
    (d / "negative.csv").write_text("force\n" + "\n".join(str(v) for v in np.r_[forces, -1.0]) + "\n")
    (d / "existing.json").write_text("{}")
    (d / "existing.csv").write_text("x\n")
    bad_run = d / "bad_run" / "tables"
    bad_run.mkdir(parents=True)
    (bad_run / "paper_comparison.csv").write_text('key,quantity\n"unclosed,1\n')
    cols_run = d / "cols_run" / "tables"
    cols_run.mkdir(parents=True)
    (cols_run / "paper_comparison.csv").write_text("key,value\na,1\n")
    (d / "a_dir").mkdir()
    return d


BAD_INPUTS = [
    # pack
    ("pack", ["--seeds", "-3", "-o", "{out}/p.h5"], "--seeds"),
    ("pack", ["--seeds", "0-1,1", "-o", "{out}/p.h5"], "repeated"),
    ("pack", ["--seeds", "a-b", "-o", "{out}/p.h5"], "--seeds"),
    ("pack", ["--width", "inf", "-o", "{out}/p.h5"], "--width"),
    ("pack", ["--width", "nan", "-o", "{out}/p.h5"], "--width"),
    ("pack", ["--width", "2", "-o", "{out}/p.h5"], "width"),
    ("pack", ["--n", "0", "-o", "{out}/p.h5"], "--n"),
    ("pack", ["--radii", "0.6", "0.4", "-o", "{out}/p.h5"], "r_min"),
    ("pack", ["--protocol", "foo", "-o", "{out}/p.h5"], "--protocol"),
    ("pack", ["--gas", "crystal", "-o", "{out}/p.h5"], "--gas"),
    ("pack", ["--gas-spacing", "0.5", "-o", "{out}/p.h5"], "--gas-spacing"),
    ("pack", ["--n", "10", "--width", "5", "--gas-spacing", "1e6", "-o", "{out}/p.h5"], "'gas_spacing'"),
    ("pack", ["--width", "1e308", "-o", "{out}/p.h5"], "'width'"),
    ("pack", ["--floor-damping", "-1", "-o", "{out}/p.h5"], "--floor-damping"),
    ("pack", ["--deposition", "rain", "-o", "{out}/p.h5"], "--deposition"),
    ("pack", ["--feed-speed", "0", "-o", "{out}/p.h5"], "--feed-speed"),
    ("pack", ["--feed-height", "-1", "-o", "{out}/p.h5"], "--feed-height"),
    ("pack", ["--engine", "lammps", "--deposition", "feed", "-o", "{out}/p.h5"], "deposition 'fall'"),
    ("pack", ["--deformation", "0.5", "-o", "{out}/p.h5"], "deformation"),
    ("pack", ["--max-steps", "0", "-o", "{out}/p.h5"], "--max-steps"),
    ("pack", ["-o", "{out}/missing/dir/p.h5"], "does not exist"),
    ("pack", ["-o", "{inp}/a_dir"], "is a directory"),
    ("pack", ["-o", "/proc/p.h5"], "directory /proc"),  # not writable, even as root
    ("pack", ["-o", "{inp}/good.h5"], "exists"),
    ("pack", ["-o", "{out}/p.txt"], ".h5"),
    ("pack", ["--force", "--resume", "-o", "{out}/p.h5"], "exclude"),
    ("pack", ["--resume", "--n", "121", "--width", "8", "-o", "{inp}/good.h5"], "different parameters"),
    ("pack", ["--resume", "-o", "{inp}/garbage.h5"], "garbage.h5"),
    ("pack", [], "--output"),
    ("pack", ["--friction", "0.5", "-o", "{out}/p.h5"], "--engine lammps"),
    ("pack", ["--engine", "gromacs", "-o", "{out}/p.h5"], "--engine"),
    ("import", ["csv", "--particles", "{out}/none.csv", "--contacts", "{out}/none.csv", "--width", "8",
                "-o", "{out}/i.h5"], "no such file"),
    ("import", ["csv", "--particles", "{inp}/few.csv", "--contacts", "{inp}/few.csv", "--width", "8",
                "-o", "{out}/i.h5"], "missing column"),
    ("import", ["lammps", "--atoms", "{inp}/few.csv", "--contacts", "{inp}/few.csv", "-o", "{out}/i.h5"],
     "ITEM: TIMESTEP"),
    ("import", ["lammps", "--atoms", "{inp}/few.csv", "--contacts", "{inp}/few.csv", "--map", "w=1",
                "-o", "{out}/i.h5"], "unknown quantity"),
    ("import", ["csv", "--particles", "a.csv", "--contacts", "b.csv", "--width", "0", "-o", "{out}/i.h5"],
     "--width"),
    ("import", ["csv", "--particles", "a.csv", "--contacts", "b.csv", "--width", "8", "--contact-tolerance", "-0.1",
                "-o", "{out}/i.h5"], "--contact-tolerance"),
    # qmodel
    ("qmodel", ["--size", "0", "-o", "{out}/q.h5"], "--size"),
    ("qmodel", ["--realizations=-2", "-o", "{out}/q.h5"], "--realizations"),
    ("qmodel", ["--layers", "1", "-o", "{out}/q.h5"], "--layers"),
    ("qmodel", ["--p", "1.5", "-o", "{out}/q.h5"], "--p"),
    ("qmodel", ["--seed", "-1", "-o", "{out}/q.h5"], "--seed"),
    ("qmodel", ["--histogram-every", "0", "-o", "{out}/q.h5"], "--histogram-every"),
    ("qmodel", ["--lattice", "4d", "-o", "{out}/q.h5"], "--lattice"),
    ("qmodel", ["--lattice", "2d", "--p", "0.3", "-o", "{out}/q.h5"], "three bonds"),
    ("qmodel", ["--size", "1000000", "-o", "{out}/q.h5"], "GiB, more than this machine's"),  # 6e4 GiB
    ("qmodel", ["-o", "{inp}/existing.csv"], "exists"),
    ("qmodel", ["-o", "{out}/q.txt"], ".csv"),
    # inspect
    ("inspect", ["{out}/missing.h5"], "no such"),
    ("inspect", ["{inp}/truncated.h5"], "truncated.h5"),
    ("inspect", ["{inp}/foreign.h5"], "not a granstat.packings file"),
    ("inspect", ["{inp}/garbage.h5"], "garbage.h5"),
    ("inspect", ["{inp}/unbalanced.h5"], "unbalanced.h5: 1 realization(s) not static (force residual above 0.001"),
    ("inspect", ["{inp}/diameters.h5"], "diameters.h5: 1 realization(s) whose contacts contradict their geometry"),
    # wall-forces
    ("wall-forces", ["{inp}/text.csv"], "no numeric column"),
    ("wall-forces", ["{inp}/two_columns.csv"], "--column"),
    ("wall-forces", ["{inp}/two_columns.csv", "--column", "F"], "no column 'F'"),
    ("wall-forces", ["{inp}/semicolon.csv"], "--sep"),
    ("wall-forces", ["{inp}/semicolon.csv", "--sep", ";", "--column", "force"], "--decimal"),
    ("wall-forces", ["{out}/missing.csv"], "no such file"),
    ("wall-forces", ["{inp}/few.csv"], "at least 200"),
    ("wall-forces", ["{inp}/negative.csv"], "negative"),
    ("wall-forces", ["{inp}/two_columns.csv", "--column", "force", "--json", "{inp}/existing.json"], "exists"),
    ("wall-forces", ["{inp}/two_columns.csv", "--bin-width", "0"], "--bin-width"),
    ("wall-forces", ["{inp}/two_columns.csv", "--decimal", ";"], "--decimal"),
    ("wall-forces", ["{inp}/two_columns.csv", "--column", "force", "--bootstrap", "1"], "--bootstrap"),
    # compare-runs
    ("compare-runs", ["{inp}/bad_run", "{inp}/bad_run"], "paper_comparison.csv"),
    ("compare-runs", ["{inp}/cols_run", "{inp}/cols_run"], "missing columns"),
    ("compare-runs", ["{out}/nowhere", "{inp}/cols_run"], "not a results directory"),
    ("compare-runs", ["{inp}/cols_run/tables", "{inp}/cols_run"], "no tables/ in it"),
    ("compare-runs", ["{inp}/cols_run", "{inp}/cols_run", "-o", "{inp}/existing.csv"], "exists"),
    # analyse
    ("analyse", ["{out}/missing.h5"], "no such file"),
    ("analyse", ["{inp}/good.h5"], "at least 2"),
    ("analyse", ["{inp}/good.h5", "--bulk", "30", "10"], "bulk"),
    ("analyse", ["{inp}/good.h5", "{inp}/./good.h5"], "given twice"),
    ("analyse", ["{inp}/good.h5", "{inp}/copy.h5"], "counted twice"),
    ("analyse", ["{inp}/good.h5", "--nc-rule-bulk", "steep"], "--nc-rule-bulk"),
    ("analyse", ["{inp}/foreign.h5"], "not a granstat.packings file"),
    ("analyse", ["{inp}/good.h5", "{inp}/unbalanced.h5"], "unbalanced.h5 (realization 0): not static"),
    ("analyse", ["{inp}/good.h5", "{inp}/copy.h5", "--tolerance", "0"], "--tolerance"),
    ("analyse", ["{inp}/good.h5", "{inp}/diameters.h5"], "diameters.h5 (realization 0): particles"),
    ("analyse", ["{inp}/good.h5", "{inp}/copy.h5", "--contact-tolerance", "-1"], "--contact-tolerance"),
    ("analyse", ["{inp}/good.h5", "--json", "{inp}/existing.json"], "exists"),
    # the top level
    (None, [], "COMMAND"),
    ("frobnicate", [], "invalid choice"),
    ("pack", ["--no-such-flag", "-o", "{out}/p.h5"], "unrecognized"),
]


@pytest.mark.parametrize("command, args, names", BAD_INPUTS,
                         ids=[f"{c}-{i}" for i, (c, _, _) in enumerate(BAD_INPUTS)])
def test_bad_input_gives_one_line_and_leaves_nothing(tmp_path, files, command, args, names, capsys):
    """In this process (the table is long, and a fresh interpreter per row cost ~3 s of imports):
    ``main`` returns the exit code and lets nothing but its one line out; an exception escaping it,
    the traceback a user would see, fails the test.  The subprocess path is tested below."""
    from granstat.cli import main

    out = tmp_path / "out"
    out.mkdir()
    before = {p: p.stat().st_mtime_ns for p in files.rglob("*")}
    argv = ([command] if command else []) + [a.format(out=out, inp=files) for a in args]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own exits (none expected: the parser raises UsageError)
        code = exc.code
    stderr = capsys.readouterr().err
    assert code != 0
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert names in lines[0], lines[0]
    assert lines[0].startswith("granstat")
    assert list(out.rglob("*")) == [], "a failed command left a file behind"
    assert {p: p.stat().st_mtime_ns for p in files.rglob("*")} == before, "a failed command touched its inputs"


def test_usage_errors_exit_2_and_failures_exit_1(files, tmp_path):
    """Through the installed entry point, in a fresh interpreter: the exit code and one line."""
    for args, code in ((("qmodel", "--size", "0", "-o", tmp_path / "q.h5"), 2), (("inspect", files / "truncated.h5"), 1)):
        res = granstat(*args)
        assert res.returncode == code and len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert res.stderr.startswith("granstat") and "Traceback" not in res.stderr
    res = granstat("--debug", "wall-forces", files / "few.csv")
    assert "Traceback" in res.stderr  # --debug shows it


def test_a_reader_that_stops_early_ends_the_command_quietly(files):
    """``granstat ... | head``: when the standard output's reader has gone, the command stops
    without a traceback or a message and exits with 141, as a Unix tool stopped by SIGPIPE."""
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the command writes its first line
    try:
        res = subprocess.run([sys.executable, "-m", "granstat.cli", "inspect", str(files / "good.h5")],
                             stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write_end)
    assert res.returncode == 141, res.stderr
    assert "Traceback" not in res.stderr and "pipe" not in res.stderr.lower(), res.stderr


def test_memory_that_cannot_be_had_is_one_line(tmp_path, monkeypatch, capsys):
    """A run that runs out of memory (numpy's and numba's MemoryError) says so in one line and
    exits 1, leaving no output behind."""
    from granstat import cli, qmodel

    def no_memory(self, *args, **kwargs):
        raise MemoryError("Allocation failed (probably too large).")

    monkeypatch.setattr(qmodel.QModel, "run", no_memory)
    assert cli.main(["qmodel", "--size", "8", "--layers", "4", "-o", str(tmp_path / "q.h5")]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == ["granstat qmodel: not enough memory: Allocation failed (probably too large)."]
    assert list(tmp_path.iterdir()) == []


def test_the_q_model_memory_estimate_is_what_a_run_holds():
    """memory_bytes against the peak resident memory of real runs: the difference between a 3D
    layer of 4096^2 and one of 3072^2 sites (64 bytes a site: the weights and three q's of two
    layers) agrees to 10 % (0.4 % here), whatever the interpreter and numba hold besides.  The
    layers are large enough that the run's peak lies above the kernel's compilation (~0.5 GB)."""
    from granstat.qmodel import QModel

    code = ("import resource, sys; from granstat.qmodel import QModel; m = QModel(lattice='3d'); "
            "m.run(3, 8, seed=0); m.run(3, int(sys.argv[1]), seed=0); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)")

    def peak(size: int) -> int:
        out = subprocess.run([sys.executable, "-c", code, str(size)], capture_output=True, text=True, check=True)
        return int(out.stdout.split()[-1])

    peak(8)  # compiles the kernel into numba's cache: what compiling keeps would add ~60 MB to one run
    m = QModel(lattice="3d")
    expected = m.memory_bytes(3, 4096) - m.memory_bytes(3, 3072)
    assert expected == 64 * (4096**2 - 3072**2)
    assert abs((peak(4096) - peak(3072)) / expected - 1.0) < 0.1


def test_version_and_help_show_defaults_and_units():
    from granstat import __version__

    assert __version__ in granstat("--version", check_rc=0).stdout
    text = granstat("pack", "--help", check_rc=0).stdout
    assert "default: 1180" in text and "mean diameters" in text and "{md,fire}" in text
    assert "Input:" in granstat("wall-forces", "--help", check_rc=0).stdout


def test_a_command_line_loads_only_its_own_command(tmp_path):
    """The parser adds the arguments of the named command alone, so ``--version``, the top
    level's usage errors and those of ``pack`` (its defaults and checks are
    :mod:`granstat.params`) load no numba (seconds with the engine's kernels), and a usage error
    of the q-model loads numba but not the engine; the help of every command is that of the full
    parser; a packing that does not come to rest is still one line (:func:`granstat.cli._reported`)."""
    from granstat.cli import _COMMANDS, _reported, build_parser
    from granstat.engine import PackingError

    code = ("import sys\nfrom granstat.cli import main\n"
            "loaded = lambda: [m for m in ('numba', 'granstat.engine', 'granstat.kernels') if m in sys.modules]\n"
            "for argv in (['frobnicate'], []):\n"
            "    assert main(argv) == 2\n"
            "try:\n    main(['--version'])\nexcept SystemExit as exc:\n    assert exc.code == 0\n"
            "print(loaded())\n"
            "open('old.h5', 'w').close()\n"
            "for argv in (['--n', '0'], ['--deformation', '0.5'], ['--friction', '0.3'], ['--force', '--resume']):\n"
            "    assert main(['pack', *argv, '-o', 'p.h5']) == 2\n"
            "assert main(['pack', '-o', 'old.h5']) == 2\n"
            "print(loaded())\n"
            "assert main(['qmodel', '--size', '0', '-o', 'q.h5']) == 2\n"
            "print(loaded())")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-3:] == ["[]", "[]", "['numba']"], res.stdout
    full = build_parser()
    for name, _, _ in _COMMANDS:
        one = build_parser(only=name)
        helps = [p._subparsers._group_actions[0].choices[name].format_help() for p in (full, one)]
        assert helps[0] == helps[1]
    assert _reported(PackingError("not static")) and _reported(OSError()) and not _reported(KeyError("bug"))


def test_run_py_bench_runs_the_named_benchmark_with_its_arguments_and_names_a_missing_one(monkeypatch, capfd):
    """``run.py bench NAME ARGS`` (its set-up left out: this interpreter is the venv's)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("run_py", Path(__file__).resolve().parents[1] / "run.py")
    run_py = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_py)
    monkeypatch.setattr(run_py, "ensure_venv", lambda: None)
    monkeypatch.setattr(run_py, "BIN", Path(sys.executable).parent)
    monkeypatch.setattr(sys, "argv", ["run.py", "bench", "frobnicate"])
    assert run_py.main() == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "'frobnicate'" in err and "engine" in err and "workflow" in err, err
    monkeypatch.setattr(sys, "argv", ["run.py", "bench", "workflow", "no-such-dir"])
    assert run_py.main() == 1
    err = capfd.readouterr().err
    assert "Traceback" not in err and "no-such-dir/benchmarks: no such directory" in err, err
    assert "run.py bench: bench/workflow.py failed (exit status 1)" in err


@pytest.mark.parametrize("item, parsed", [
    ("adaptive_dt=0", ("adaptive_dt", False)), ("adaptive_dt=True", ("adaptive_dt", True)),
    ("gas_spacing=2", ("gas_spacing", 2.0)), ("n=1e3", ("n", 1000)), ("gas=random", ("gas", "random")),
    ("max_steps=1.5", "max_steps is an integer"), ("adaptive_dt=maybe", "adaptive_dt is a boolean"),
    ("gas_spacing=abc", "gas_spacing is a number"), ("gas_spacing=", "no value"),
    ("nope=1", "PackingParams key"), ("n", "PackingParams key")])
def test_a_parameter_override_is_typed_or_named_in_one_line(item, parsed):
    """``key=value`` of the benchmarks: the field's type, or a one-line error naming the item."""
    from granstat.params import parse_override

    if isinstance(parsed, tuple):
        assert parse_override(item) == parsed and type(parse_override(item)[1]) is type(parsed[1])
    else:
        with pytest.raises(ValueError, match=parsed) as exc:
            parse_override(item)
        assert item in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("script, args, message", [
    ("engine.py", ["8", "x"], "expected [SEEDS] [MD_SEEDS]"),
    ("engine.py", ["adaptive_dt=maybe"], "adaptive_dt is a boolean"),
    ("engine.py", ["gas_spacing=0.5"], "'gas_spacing': must be >= 1"),
    ("compare_protocols.py", ["fire", "fire:adaptive_dt=maybe"], "adaptive_dt is a boolean"),
    ("compare_protocols.py", ["fire", "fire:gas_spacing=0.5"], "'gas_spacing': must be >= 1"),
    ("compare_protocols.py", ["fire", "frob"], "unknown protocol 'frob'"),
    ("workflow.py", ["--baseline", "HEAD"], "--baseline needs --run and a revision"),
    ("workflow.py", ["--run", "--baseline"], "--baseline needs --run and a revision"),
    ("workflow.py", ["--run", "--baseline", "no-such-revision"], "no-such-revision^{commit}: not a revision"),
    ("workflow.py", ["--order", "ABA"], "--order needs --baseline and a sequence of A and B"),
    ("workflow.py", ["--run", "--baseline", "HEAD", "--order"], "--order needs --baseline and a sequence"),
    ("workflow.py", ["--run", "--baseline", "HEAD", "--order", "AC"], "--order 'AC': expected 2 to 6 letters"),
    ("workflow.py", ["--run", "--baseline", "HEAD", "--order", "AA"], "--order 'AA': expected 2 to 6 letters"),
    ("phases.py", ["four"], "expected [PARTS] [REPEATS]"),
    ("phases.py", ["3"], "PARTS >= 1 dividing 20000"),
    ("phases.py", ["4", "0"], "REPEATS >= 1"),
    ("phases.py", ["4", "5", "6"], "expected [PARTS] [REPEATS]"),
    ("kernel_profile.py", ["four"], "expected [FED]"),
    ("kernel_profile.py", ["4", "8"], "expected [FED]"),
    ("kernel_ab.py", [], "expected REV [REPS] [FED]"),
    ("kernel_ab.py", ["HEAD", "0"], "expected REV [REPS] [FED]"),
    ("kernel_ab.py", ["HEAD", "9", "two"], "expected REV [REPS] [FED]"),
    ("kernel_ab.py", ["no-such-revision", "9"], "no-such-revision^{commit}: not a revision")])
def test_the_benchmarks_check_every_argument_before_any_work(script, args, message):
    """A bad argument anywhere on the line: one line naming it, exit 1, no packing made."""
    from pathlib import Path

    bench = Path(__file__).resolve().parents[1] / "bench"
    res = subprocess.run([sys.executable, str(bench / script), *args], capture_output=True, text=True, cwd=bench,
                         timeout=120)
    assert res.returncode == 1 and res.stdout == "", (res.stdout, res.stderr)
    assert res.stderr.count("\n") == 1 and message in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_the_kernel_profile_fits_the_kernel_it_instruments():
    """bench/kernel_profile.py inserts its clock reads at anchors in granstat/kernels.py: each must
    still be there once (the profile's own run checks that the copy gives the same bits), the copy
    must be valid Python, and a kernel without an anchor is refused by name."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("kernel_profile", root / "bench" / "kernel_profile.py")
    profile = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(profile)
    source = (root / "src" / "granstat" / "kernels.py").read_text()
    copy = profile.instrumented(source)
    compile(copy, "kernels.py", "exec")
    assert copy.count("_clock()") > 2 * len(profile.PARTS)
    with pytest.raises(ValueError, match="occurs 0 times"):
        profile.instrumented(source.replace("    # --- checks ---\n", "    # checks\n"))


def test_the_kernel_ab_copies_import_side_by_side(tmp_path):
    """bench/kernel_ab.py times two codes in one interpreter: a revision's package and this tree's,
    copied as granstat_base and granstat_work, must import together, each its own modules."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "bench"))
    try:
        spec = importlib.util.spec_from_file_location("kernel_ab", root / "bench" / "kernel_ab.py")
        ab = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(ab)
        ab.copies(ab.git(ab.WHO, "rev-parse", "HEAD"), tmp_path)
    finally:
        sys.path.remove(str(root / "bench"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["granstat_base", "granstat_work"]
    code = ("import granstat_base.engine as b, granstat_work.engine as w; "
            "assert b.kernels.__name__ == 'granstat_base.kernels' and w.kernels.__name__ == 'granstat_work.kernels'; "
            "assert b.PackingParams is not w.PackingParams; print('ok')")
    res = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(tmp_path)},
                         capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr


def _strict_json(path):
    """A JSON file read as a strict reader (jq, a browser) reads it: NaN and Infinity refused."""
    import json

    def refuse(constant):
        raise AssertionError(f"{path}: {constant} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def test_wall_forces_reads_headerless_and_decimal_comma_files(tmp_path):
    rng = np.random.default_rng(1)
    forces = 1.0 + rng.gamma(2.0, 1.0, 2000)
    plain = tmp_path / "plain.csv"
    plain.write_text("\n".join(f"{f:.6f}" for f in forces) + "\n")
    # ten resamples for the errors (the default, 200, takes ~15 s a call): what is read is under test
    res = granstat("wall-forces", plain, "--bootstrap", "10", check_rc=None)
    assert "2000 forces from column '0' (no header row" in res.stderr  # the first force is not lost
    assert "spread over 10 bootstrap resamples" in res.stdout
    comma = tmp_path / "comma.csv"
    comma.write_text("id;F\n" + "\n".join(f"{i};{f:.6f}".replace(".", ",") for i, f in enumerate(forces)) + "\n")
    res2 = granstat("wall-forces", comma, "--sep", ";", "--decimal", ",", "--column", "F", "--bootstrap", "10",
                    "--json", tmp_path / "e.json")
    assert "2000 forces from column 'F' (header row" in res2.stderr
    est = _strict_json(tmp_path / "e.json")
    assert est["samples"] == 2000 and est["column"] == "F" and est["bootstrap"] == 10
    assert res.stdout == res2.stdout  # the same forces give the same estimate


def test_qmodel_files_carry_every_parameter(tmp_path):
    from granstat.io import read_qmodel

    res = granstat("qmodel", "--lattice", "2d3", "--p", "0.3", "--layers", "20", "--size", "64", "--realizations", "2",
                   "--seed", "11", "-o", tmp_path / "q.h5", check_rc=0)
    assert "+- " in res.stderr and "nan" not in res.stderr
    one = granstat("qmodel", "--lattice", "2d", "--layers", "5", "--size", "8", "--realizations", "1",
                   "-o", tmp_path / "one.h5", check_rc=0)
    assert "(one realization: no error bar)" in one.stderr and "nan" not in one.stderr
    granstat("qmodel", "--lattice", "2d3", "--p", "0.3", "--layers", "20", "--size", "64", "--realizations", "2",
             "--seed", "11", "--histogram-every", "4", "-o", tmp_path / "q.csv", check_rc=0)
    q = read_qmodel(tmp_path / "q.h5").parameters()
    assert q["seed"] == 11 and q["layers"] == 20 and q["realizations"] == 2 and q["size"] == 64 and q["p"] == 0.3
    assert q["histogram_every"] == 1
    head = [line for line in (tmp_path / "q.csv").read_text().splitlines() if line.startswith("#")]
    assert "# seed = 11" in head and "# layers = 20" in head and "# lattice = \"2d3\"" in head
    assert "# histogram_every = 4" in head


def test_pack_skip_failed_reports_and_goes_on(tmp_path):
    res = granstat("pack", *SMALL, "--seeds", "0-1", "--max-steps", "300", "--skip-failed", "-o", tmp_path / "p.h5")
    assert res.returncode == 0 and "2 failed the static criterion" in res.stderr and "0-1" in res.stderr
    res = granstat("pack", *SMALL, "--seeds", "0-1", "--max-steps", "300", "-o", tmp_path / "q.h5")
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "max_steps" in res.stderr.strip().splitlines()[-1]


def _wait_for(proc, text, timeout=120):
    """Read the child's stderr until a line containing ``text``; returns what was read."""
    seen = []
    t0 = time.time()
    while time.time() - t0 < timeout:
        line = proc.stderr.readline()
        if not line:
            break
        seen.append(line)
        if text in line:
            return "".join(seen)
    raise AssertionError(f"{text!r} not seen: {''.join(seen)}")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_pack_keeps_its_realizations_and_resumes_to_the_same_bytes(tmp_path, sig):
    from granstat.io import read_packings

    args = ["pack", "--n", "300", "--width", "10", "--seeds", "0-11", "--gas", "lattice", "--gas-spacing", "1.25"]
    reference = tmp_path / "reference.h5"
    granstat(*args, "-o", reference, check_rc=0)
    out = tmp_path / "interrupted.h5"
    # A shell without job control starts background jobs with SIGINT ignored, and an ignored
    # signal stays ignored across exec: give the child the default disposition, as a terminal would.
    proc = subprocess.Popen([sys.executable, "-m", "granstat.cli", *args, "-o", str(out)],
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    _wait_for(proc, "[2/12]")  # printed after realization 1 is appended and the file closed
    proc.send_signal(sig)
    rest = proc.communicate(timeout=60)[1]
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert "interrupted" in rest and "kept in" in rest and "Traceback" not in rest
    kept = [i for i, _ in read_packings(out)]
    assert kept[:2] == [0, 1] and len(kept) < 12
    res = granstat(*args, "--resume", "-o", out, check_rc=0)
    assert f"{len(kept)} realizations already there" in res.stderr
    assert out.read_bytes() == reference.read_bytes()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_sigterm_stops_a_packing_mid_kernel(tmp_path):
    """Ten grains in a box 1000 d wide never all rest (a grain slides on the frictionless floor),
    so this packing runs until its 2e9 steps, hours.  SIGTERM stops its kernel, running in a
    worker thread (granstat.engine.run_kernel), within 256 steps, not when the packing is done: the
    command ends long before the hang guard's 60 s, says so in one line and exits 130."""
    granstat("pack", "--n", "10", "--width", "5", "--seeds", "0", "-o", tmp_path / "warm.h5", check_rc=0)
    # numba's cache is filled: the long run below is inside its kernel within seconds
    out = tmp_path / "long.h5"
    proc = subprocess.Popen([sys.executable, "-m", "granstat.cli", "pack", "--n", "10", "--width", "1000",
                             "--protocol", "md", "--seeds", "0", "--max-steps", "2000000000", "-o", str(out)],
                            stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(6.0)  # imports, the gas, the kernel's load from numba's cache: then inside the kernel
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        rest = proc.communicate(timeout=60)[1]
    finally:
        proc.kill()  # a run that did not stop (no effect on one that did)
        proc.wait()
    assert proc.returncode == 130, rest
    assert rest.strip().splitlines()[-1].startswith("granstat pack: interrupted; 0 complete realizations kept")
    assert "Traceback" not in rest
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temporary files left behind"
    res = granstat("inspect", out, check_rc=0)  # a valid file without realizations: no residual to give
    assert "0 valid realizations, no force balance to check" in res.stdout and "nan" not in res.stdout


def test_inspect_names_stale_temporaries_and_validates_datasets(tmp_path, files):
    path = tmp_path / "p.h5"
    path.write_bytes((files / "good.h5").read_bytes())
    (tmp_path / ".p.h5.abc123.tmp.h5").write_bytes(b"")
    res = granstat("inspect", path, check_rc=0)
    assert "stale temporary file" in res.stdout and "worst force residual" in res.stdout
    with h5py.File(path, "a") as f:
        f["realizations/00000/radius"][0] = -1.0
    res = granstat("inspect", path)
    assert res.returncode == 1 and "radius and mass must be > 0" in res.stderr


def test_outputs_are_created_with_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        granstat("qmodel", "--layers", "5", "--size", "8", "-o", tmp_path / "q.csv", check_rc=0)
    finally:
        os.umask(old)
    assert (tmp_path / "q.csv").stat().st_mode & 0o777 == 0o644


def test_analyse_prints_the_paper_numbers_of_any_packing_file(tmp_path, small_packings):
    """A file written as version 1, and its realizations re-written with plain h5py
    without any provenance: the same numbers, equal to the library's measurement."""
    import json

    from granstat.analysis import AnalysisConfig
    from granstat.measurement import EnsembleMeasurement
    from granstat.io import write_packings
    from granstat.summary import paper_numbers

    v2 = tmp_path / "v2.h5"
    write_packings(v2, list(enumerate(small_packings)))
    bare = tmp_path / "bare.h5"
    with h5py.File(v2) as src, h5py.File(bare, "w") as dst:
        dst.attrs["format"], dst.attrs["format_version"] = "granstat.packings", 2
        for name, g in src["realizations"].items():
            h = dst.create_group(f"realizations/{name}")
            h.attrs["width"] = g.attrs["width"]
            for key in g:
                h[key] = g[key][()]
    for path in (v2, bare):
        granstat("analyse", path, "--bulk", "2", "8", "--json", path.with_suffix(".json"), check_rc=0)
    a, b = (json.loads(p.with_suffix(".json").read_text()) for p in (v2, bare))
    assert a["realizations"] == 4 and abs(sum(a["rho_bulk"]["value"]) - 1) < 0.02
    m = EnsembleMeasurement(AnalysisConfig(bulk=(2.0, 8.0))).accumulate(enumerate(small_packings))
    direct = paper_numbers(m)
    for key in ("rho_bulk", "rho_bottom", "table2_pct", "coordination_bulk"):
        np.testing.assert_allclose(a[key]["value"], direct[key][0])
    # the scatter subsample is seeded by the provenance seed; the printed numbers do not use it
    for key in ("rho_bulk", "rho_bottom", "table2_pct", "coordination_bulk", "top_surface", "f2_bulk"):
        np.testing.assert_allclose(a[key]["value"], b[key]["value"])


def test_analyse_says_when_its_files_were_made_with_different_physics(tmp_path):
    """Files of two ensembles (the amorphous radii and the crystal's) given to one analyse are
    measured together, as asked, but it says in what they differ (and the JSON records it); two
    files of one ensemble (another seed) draw no such note."""
    for name, radii, seeds in (("a.h5", ("0.4", "0.6"), "0-1"), ("b.h5", ("0.4", "0.6"), "2-3"),
                               ("c.h5", ("0.49", "0.51"), "0-1")):
        granstat("pack", *SMALL, "--radii", *radii, "--seeds", seeds, "-o", tmp_path / name, check_rc=0)
    same = granstat("analyse", tmp_path / "a.h5", tmp_path / "b.h5", "--bulk", "2", "5", check_rc=0)
    assert "note: the files were made with different" not in same.stdout
    mixed = granstat("analyse", tmp_path / "a.h5", tmp_path / "c.h5", "--bulk", "2", "5", "--json",
                     tmp_path / "m.json", check_rc=0)
    note = next(line for line in mixed.stdout.splitlines() if line.startswith("note: the files were made"))
    assert "r_min (0.4 in " in note and "0.49 in " in note and "r_max (" in note and "width" not in note
    doc = _strict_json(tmp_path / "m.json")
    assert doc["differing_parameters"]["r_min"] == {str(tmp_path / "a.h5"): 0.4, str(tmp_path / "c.h5"): 0.49}


def test_a_bulk_window_above_the_packings_is_said_to_determine_nothing(tmp_path, small_packings):
    """The small packings' top is at h ~ 15: a bulk of 100 <= h < 120 holds no particle, so every
    bulk number is nan (not the 0 +- 0 fractions and a peak at the first bin that an empty
    histogram gave), the bottom's numbers stand, nothing warns, and analyse says so; packings
    without a single contact (one grain on the floor) are measured too."""
    import warnings

    from granstat.analysis import AnalysisConfig
    from granstat.engine import PackingParams, make_packing
    from granstat.io import write_packings
    from granstat.measurement import EnsembleMeasurement
    from granstat.summary import paper_numbers

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = EnsembleMeasurement(AnalysisConfig(bulk=(100.0, 120.0))).accumulate(enumerate(small_packings))
        numbers = paper_numbers(m)
        lone = [make_packing(PackingParams(n=1, width=5.0), seed=s) for s in range(2)]
        assert lone[0].contact_pairs.shape[0] == 0
        lone_numbers = paper_numbers(EnsembleMeasurement(AnalysisConfig()).accumulate(enumerate(lone)))
    for key in ("rho_bulk", "table2_pct", "coordination_bulk", "f2_bulk", "w2_bulk", "pf_peak"):
        assert np.all(np.isnan(numbers[key][0])) and np.all(np.isnan(numbers[key][1])), key
        assert np.all(np.isnan(lone_numbers[key][0])), key
    assert abs(numbers["rho_bottom"][0].sum() - 1) < 0.02 and 10 < numbers["top_surface"][0] < 20
    np.testing.assert_allclose(lone_numbers["rho_bottom"][0], [1, 0, 0, 0, 0])  # no grain above it
    path = tmp_path / "p.h5"
    write_packings(path, list(enumerate(small_packings)))
    res = granstat("analyse", path, "--bulk", "100", "120", "--json", tmp_path / "n.json", check_rc=0)
    assert "note: no particle lies in the bulk 100 <= h < 120" in res.stdout and "Warning" not in res.stderr
    # JSON has no NaN: what the data do not determine is null, and a strict reader takes the file
    doc = _strict_json(tmp_path / "n.json")
    assert doc["rho_bulk"]["value"] == [None] * 5 and abs(sum(doc["rho_bottom"]["value"]) - 1) < 0.02
