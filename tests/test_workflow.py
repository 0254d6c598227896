"""The Snakemake workflow end to end on the CI configuration, and its input validation."""

import shutil

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import ROOT, copy_workflow as _copy_workflow, run_snakemake as _snakemake

from granstat import io

pytestmark = pytest.mark.workflow


@pytest.fixture(scope="module")
def ci_run(reference_run):
    return reference_run


def test_every_named_output_exists(ci_run):
    dry = _snakemake(ci_run, "-n", "all", "--configfile", "config/ci.yaml")
    assert "Nothing to be done" in dry.stdout + dry.stderr
    figures = sorted(p.name for p in (ci_run / "results/figures").iterdir())
    for n in range(1, 13):
        assert any(f.startswith(f"fig{n:02d}_") and f.endswith(".pdf") for f in figures), n
        assert any(f.startswith(f"fig{n:02d}_") and f.endswith(".png") for f in figures), n
    for t in ("table1_rubber.csv", "table1_rubber.tex", "table2_ncnb.csv", "table2_ncnb.tex",
              "paper_comparison.csv", "paper_comparison.md", "wall_force_validation.csv", "depth_profiles.csv",
              "sensitivity.csv", "sensitivity.md"):
        assert (ci_run / "results/tables" / t).stat().st_size > 0
    assert not list((ci_run / "results").rglob("*.tmp*")), "temporary files left behind"


def test_a_change_to_the_analysis_library_reruns_the_analysis_not_the_packings(ci_run, tmp_path):
    """The rules that analyse carry the digest of the analysis library's source
    (``ANALYSIS_CODE``, workflow/rules/common.smk): with it changed, as after an edit of a
    definition or a new observable, a dry run of the finished CI run would measure, aggregate and
    make every table and figure again, and no packing and no q-model run."""
    import re

    wd = shutil.copytree(ci_run, tmp_path / "run", symlinks=True)
    common = wd / "workflow/rules/common.smk"
    common.write_text(common.read_text() + '\nANALYSIS_CODE = ANALYSIS_CODE + "-edited"\n')
    dry = _snakemake(wd, "-n", "all", "--configfile", "config/ci.yaml")
    assert dry.returncode == 0, dry.stderr[-3000:]
    rules = set(re.findall(r"^(?:local)?rule (\w+):$", dry.stdout + dry.stderr, re.M))
    assert {"measure", "aggregate", "table1", "table2", "comparison", "fig05", "fig12"} <= rules
    assert not rules & {"pack", "qmodel"}


def test_bench_workflow_sums_a_benchmark_of_every_job(ci_run):
    """Every job writes a benchmark file (one per log), and bench/workflow.py sums them per rule."""
    import subprocess
    import sys

    logs = [p for p in (ci_run / "results/logs").rglob("*.log")]
    res = subprocess.run([sys.executable, str(ROOT / "bench/workflow.py"), str(ci_run / "results")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    head, *rules = res.stdout.splitlines()
    assert head.startswith(f"{ci_run / 'results'}: {len(logs)} jobs, ")
    listed = {line.split()[0] for line in rules if not line.startswith("    ")}
    assert listed == {p.relative_to(ci_run / "results/logs").parts[0] for p in logs}
    assert {"pack", "measure", "aggregate", "qmodel", "figures", "tables"} <= listed


def _job_starts(run_dir):
    """(rule, ensemble or None) of every job of the first snakemake run in ``run_dir``, in the
    order snakemake started them (its log)."""
    import re

    log = sorted((run_dir / ".snakemake/log").glob("*.snakemake.log"))[0]
    starts = []
    for line in log.read_text().splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line)
        if m:
            starts.append([m.group(1), None])
        m = re.match(r"^\s+output: results/(?:packings|measure)/(\w+)/", line)
        if m and starts:
            starts[-1][1] = m.group(1)
    return starts


def test_jobs_start_in_the_order_that_keeps_both_cores_busy(ci_run):
    """The q-model (both cores, no packings needed) before any packing, and the packings ensemble by
    ensemble, the paper's amorphous role first (workflow/rules/common.smk, Job priorities); each
    batch's measurement as soon as it can.  With equal priorities the order is arbitrary."""
    starts = _job_starts(ci_run)
    rules = [r for r, _ in starts]
    packs = [e for r, e in starts if r == "pack"]
    assert rules.count("qmodel") == 5 and packs, rules
    assert max(i for i, r in enumerate(rules) if r == "qmodel") < rules.index("pack"), rules
    assert packs == sorted(packs, key=["amorphous", "crystalline"].index), packs
    # the first batch packed is measured before the last packing starts
    assert rules.index("measure") < max(i for i, r in enumerate(rules) if r == "pack"), rules


def test_comparison_table_is_complete_and_finite(ci_run):
    df = pd.read_csv(ci_run / "results/tables/paper_comparison.csv")
    paper = yaml.safe_load(open(ROOT / "config/paper_values.yaml"))["values"]
    assert list(df["key"]) == [v["key"] for v in paper]
    # the bottom's tail-fit ratio, Eq. (pwtails), is not determined by the ~150 bottom grains of the CI
    # config's 6 packings (a fit may fail and give NaN); every other number is finite
    finite = df[df["key"] != "pwtails_bottom"]
    assert np.all(np.isfinite(finite["reproduced"])), finite[~np.isfinite(finite["reproduced"])]
    # the analytic rows are exact: Table I recomputed from the paper's inputs
    t1 = df[df["key"].str.startswith("table1_") & (df["key"] != "table1_alpha_rms")]
    assert np.all(np.abs(t1["reproduced"] - t1["paper"]) <= t1["std_error"] + 0.005)


def test_packings_in_the_workflow_are_static(ci_run):
    for path in sorted((ci_run / "results/packings").rglob("*.h5")):
        with h5py.File(path) as f:
            for g in f["realizations"].values():
                assert g.attrs["max_force_residual"] < 1e-4
                assert g.attrs["kinetic_energy_per_particle"] < 1e-12


@pytest.mark.parametrize("edit, key", [
    (lambda c: c.update(frobnicate=1), "frobnicate"),
    (lambda c: c["ensembles"]["amorphous"].update(n=-5), "['ensembles']['amorphous']['n']"),
    (lambda c: c["ensembles"]["amorphous"].update(r_min=0.7), "'ensembles.amorphous' / 'engine': invalid packing parameter 'r_min'"),
    (lambda c: c.update(ensembles={}), "config key 'ensembles.amorphous': no ensemble 'amorphous'"),
    (lambda c: c.update(paper={"crystalline": "nowhere"}), "config key 'paper.crystalline': no ensemble 'nowhere'"),
    (lambda c: c["ensembles"]["crystalline"].update(friction=0.3), "'ensembles.crystalline.friction': needs 'engine: lammps'"),
    (lambda c: c["analysis"].update(intralayer_angle=95), "intralayer_angle"),
])
def test_bad_config_names_the_key_and_creates_nothing(tmp_path, edit, key):
    wd = _copy_workflow(tmp_path)
    cfg = yaml.safe_load(open(wd / "config/ci.yaml"))
    edit(cfg)
    (wd / "config/bad.yaml").write_text(yaml.safe_dump(cfg))
    # replace the default config too, so nothing valid is merged in
    shutil.copy(wd / "config/bad.yaml", wd / "config/config.yaml")
    res = _snakemake(wd, "--cores", "1", "all", "--configfile", "config/bad.yaml", timeout=300)
    assert res.returncode != 0
    assert key in res.stdout + res.stderr
    assert not (wd / "results").exists()


def test_compare_runs_of_a_run_with_itself(ci_run, tmp_path, capsys):
    from granstat.cli import main

    assert main(["compare-runs", str(ci_run / "results"), str(ci_run / "results"), "-o", str(tmp_path / "z.csv")]) == 0
    out = capsys.readouterr().out
    n = len(pd.read_csv(ci_run / "results/tables/paper_comparison.csv"))
    assert f"{n} quantities: {n} identical" in out
    packings = sum(len(io.read_inventory(p)) for p in (ci_run / "results").glob("packings/*/*.h5"))
    assert f"share the seeds of {packings} of {packings} packings" in out
    assert "amorphous: P(f_bulk) chi2/dof = 0.00" in out and "crystalline:" in out
    assert pd.read_csv(tmp_path / "z.csv")["identical"].all()
    assert main(["compare-runs", str(ci_run / "results"), str(tmp_path / "nowhere")]) == 2
    assert "nowhere: not a results directory" in capsys.readouterr().err
    tables_only = tmp_path / "tables_only"  # a run whose packings are gone: nothing to say about seeds
    shutil.copytree(ci_run / "results" / "tables", tables_only / "tables")
    assert main(["compare-runs", str(ci_run / "results"), str(tables_only)]) == 0
    assert "share the seeds" not in capsys.readouterr().out
    # a run of a granstat that measured less (a result added since): compared on what both have
    older = tmp_path / "older"
    shutil.copytree(ci_run / "results" / "tables", older / "tables")
    shutil.copytree(ci_run / "results" / "measure", older / "measure")
    with h5py.File(older / "measure" / "amorphous.h5", "a") as f:
        del f["f_l2l_topological"]
    assert main(["compare-runs", str(ci_run / "results"), str(older)]) == 0
    out = capsys.readouterr().out
    assert "amorphous: not in both runs' measurements (not compared): f_l2l_topological" in out
    assert "amorphous: P(f_bulk) chi2/dof = 0.00" in out


def test_an_ensemble_of_files_under_any_name_plays_the_paper_role(ci_run, tmp_path):
    """`files:` ensembles and the `paper` roles: the CI run's own amorphous packings, given
    as files under another name, give the CI run's Table II byte for byte."""
    wd = _copy_workflow(tmp_path)
    cfg = yaml.safe_load(open(wd / "config/ci.yaml"))
    cfg["ensembles"] = {"my_packings": {"files": str(ci_run / "results/packings/amorphous/*.h5"),
                                        "nc_rule_bulk": "none", "nc_rule_bottom": "angle"},
                        "crystalline": cfg["ensembles"]["crystalline"]}
    cfg["paper"] = {"amorphous": "my_packings"}
    cfg.pop("crosscheck", None)
    (wd / "config/files.yaml").write_text(yaml.safe_dump(cfg))
    shutil.copy(wd / "config/files.yaml", wd / "config/config.yaml")  # nothing else merged in
    res = _snakemake(wd, "--cores", "2", "table2", "--configfile", "config/files.yaml")
    assert res.returncode == 0, res.stderr[-3000:]
    assert not (wd / "results/packings").exists()  # nothing was packed
    for name in ("table2_ncnb.csv", "table2_ncnb.tex"):
        assert (wd / "results/tables" / name).read_bytes() == (ci_run / "results/tables" / name).read_bytes()


def test_an_ensemble_of_files_of_two_systems_is_refused_before_any_job(ci_run, tmp_path):
    """A glob that catches the crystal's packings with the amorphous ones would pool two systems
    into one ensemble: the config check names the key, the parameter and two files, and no job runs."""
    wd = _copy_workflow(tmp_path)
    cfg = yaml.safe_load(open(wd / "config/ci.yaml"))
    cfg["ensembles"] = {"amorphous": {"files": str(ci_run / "results/packings/*/batch0000.h5"),
                                      "nc_rule_bulk": "none", "nc_rule_bottom": "angle"},
                        "crystalline": cfg["ensembles"]["crystalline"]}
    cfg.pop("crosscheck", None)
    (wd / "config/files.yaml").write_text(yaml.safe_dump(cfg))
    shutil.copy(wd / "config/files.yaml", wd / "config/config.yaml")
    res = _snakemake(wd, "--cores", "1", "table2", "--configfile", "config/files.yaml", timeout=300)
    assert res.returncode != 0
    assert "config key 'ensembles.amorphous.files': the files were made with different r_min" in res.stdout + res.stderr
    assert not (wd / "results").exists()


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS not installed (apt-get install lammps; .ci/run does)")
def test_crosscheck_runs_on_the_ci_config(tmp_path):
    wd = _copy_workflow(tmp_path)
    res = _snakemake(wd, "--cores", "2", "crosscheck", "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-3000:]
    df = pd.read_csv(wd / "results/tables/crosscheck.csv")
    values = df[df["statistic"] == "value"]
    assert {"rho_bulk[2]", "table2_pct[2,2]", "coordination_bulk"} <= set(values["quantity"])
    chi2 = df[df["statistic"].str.startswith("chi2")]
    assert len(chi2) >= 4 and np.all(np.isfinite(chi2["chi2_per_dof"]))
    times = df[df["quantity"].str.startswith("wall time")]
    assert len(times) == 2 and times["packings"].min() >= 2
    with h5py.File(next((wd / "results/packings/md_lammps").glob("*.h5"))) as f:
        assert all(g.attrs["engine"] == "lammps" for g in f["realizations"].values())


@pytest.mark.parametrize("target, extra", [("all", ()), ("hard_particles", ()),
                                           ("crosscheck", ("--configfile", "config/crosscheck.yaml"))])
def test_the_shipped_configs_pass_the_config_check(tmp_path, target, extra):
    """The paper config (which feeds the gas) and the crosscheck config (whose LAMMPS ensemble
    needs the fall, merged over the paper's engine keys) plan their jobs without a config error."""
    res = _snakemake(_copy_workflow(tmp_path), "-n", target, *extra, timeout=300)
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    assert "pack" in res.stdout


def test_the_workflow_is_lint_clean(tmp_path):
    res = _snakemake(_copy_workflow(tmp_path), "--lint", timeout=300)
    assert "Congratulations, your workflow is in a good condition" in res.stdout + res.stderr, res.stdout[-3000:]


def test_claim_targets_report_what_they_measure(ci_run):
    """depth_profiles and sensitivity (part of `all`), and the comparison's separate counts and
    'explained by' column."""
    depth = pd.read_csv(ci_run / "results/tables/depth_profiles.csv")
    assert set(depth["ensemble"]) == {"amorphous", "crystalline"}
    full = depth[depth["particles"] >= 1]
    assert np.allclose(full[[f"rho_{k}" for k in range(5)]].sum(axis=1), 1.0, atol=0.01)
    assert np.all((full["coordination"] > 2) & (full["coordination"] < 6.5))
    sens = pd.read_csv(ci_run / "results/tables/sensitivity.csv")
    assert set(sens["definition"]) == {"intralayer rule", "slice rescaling", "top surface", "tail-fit window"}
    assert sens.groupby(["key", "definition"])["default"].sum().eq(1).all()  # one default reading each
    md = (ci_run / "results/tables/paper_comparison.md").read_text()
    assert "numbers that depend on the packing simulations:" in md and "the q-model's numbers:" in md
    comp = pd.read_csv(ci_run / "results/tables/paper_comparison.csv")
    no = comp[~comp["agrees"]]
    assert no["explained_by"].fillna("").str.len().gt(0).all()  # every "no" is explained or says unexplained
    assert (comp.loc[comp["agrees"], "explained_by"].fillna("") == "").all()


def test_hard_particles_target_runs_on_the_ci_config(ci_run, tmp_path):
    wd = tmp_path / "run"  # a copy: the reference run stays as `all` left it
    shutil.copytree(ci_run, wd, symlinks=True)
    res = _snakemake(wd, "--cores", "2", "hard_particles", "--configfile", "config/ci.yaml")
    assert res.returncode == 0, res.stderr[-3000:]
    df = pd.read_csv(wd / "results/tables/hard_particles.csv")
    values = df[df["statistic"] == "value"]
    assert {"rho_bulk_2", "coordination_bulk", "table2_2_2"} <= set(values["key"])
    core = values[values["key"].str.startswith(("rho_bulk", "rho_bottom", "table2_", "coordination"))]
    assert np.all(np.isfinite(core[["soft", "hard"]].to_numpy()))  # tail fits may fail on 3 packings
    assert (df["statistic"].str.startswith("chi2")).sum() >= 8
    assert (wd / "results/figures/hard_particles.png").stat().st_size > 0
