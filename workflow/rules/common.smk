# Helpers shared by all rule files -- config validation, batches, parameters.
import glob
import math

import granstat
from snakemake.utils import validate


validate(config, schema="../schemas/config.schema.yaml", set_default=False)


ENSEMBLE_KEYS = ("n", "r_min", "r_max", "width", "deformation", "protocol", "floor_damping")
GENERATED_KEYS = ("realizations", "n", "r_min", "r_max", "width", "deformation")
PAPER_ROLES = ("amorphous", "crystalline")


def ensemble_source(ensemble, cfg=None):
    """'granstat' or 'lammps' (packings made by the workflow), or 'files' (given packing files)."""
    ens = (cfg or config)["ensembles"][ensemble]
    return "files" if "files" in ens else ens.get("engine", "granstat")


def roles(cfg=None):
    """The ensemble that plays each of the paper's roles (amorphous, crystalline) in its figures and tables."""
    cfg = cfg or config
    return {role: cfg.get("paper", {}).get(role, role) for role in PAPER_ROLES}


def _check_config(cfg):
    """Cross-key checks the JSON schema cannot express; each names the key."""
    from granstat.analysis import AnalysisConfig
    from granstat.io import differing_parameters
    from granstat.params import PHYSICS_KEYS, PackingParams
    from granstat.lammps import unsupported as lammps_unsupported

    for role, name in roles(cfg).items():
        if name not in cfg["ensembles"]:
            key = f"paper.{role}" if role in cfg.get("paper", {}) else f"ensembles.{role}"
            raise ValueError(f"config key '{key}': no ensemble {name!r} (the paper's {role} figures need one)")
    for name, ens in cfg["ensembles"].items():
        source = ensemble_source(name, cfg)
        if source == "files":
            extra = sorted(set(ens) - {"files", "nc_rule_bulk", "nc_rule_bottom"})
            if extra:
                raise ValueError(f"config key 'ensembles.{name}.{extra[0]}': an ensemble of files takes only "
                                 "'files' and the n_c rules")
            if not glob.glob(ens["files"]):
                raise ValueError(f"config key 'ensembles.{name}.files': no file matches {ens['files']!r}")
            # one ensemble: its files made with one system and preparation (those that state theirs)
            differing = differing_parameters(sorted(glob.glob(ens["files"])), PHYSICS_KEYS)
            if differing:
                key, values = next(iter(differing.items()))
                (a, va), (b, vb) = values[0], next(v for v in values if v[1] != values[0][1])
                raise ValueError(f"config key 'ensembles.{name}.files': the files were made with different "
                                 f"{key} ({va!r} in {a}, {vb!r} in {b}); an ensemble is one system and "
                                 "preparation: give each its own ensemble")
            continue
        missing = [k for k in GENERATED_KEYS if k not in ens] + ([] if source == "lammps" or "protocol" in ens
                                                                   else ["protocol"])
        if missing:
            raise ValueError(f"config key 'ensembles.{name}.{missing[0]}' is required for engine {source!r}")
        if source == "granstat" and ens.get("friction", 0):
            raise ValueError(f"config key 'ensembles.{name}.friction': needs 'engine: lammps'")
        try:
            params = PackingParams(**packing_params(name, cfg))
        except ValueError as exc:
            raise ValueError(f"config 'ensembles.{name}' / 'engine': {exc}") from None
        why = lammps_unsupported(params) if source == "lammps" else None
        if why:
            raise ValueError(f"config 'ensembles.{name}' / 'engine': {why}")
    for name in cfg["ensembles"]:
        try:
            AnalysisConfig.from_dict(analysis_config(name, cfg))
        except ValueError as exc:
            raise ValueError(f"config 'analysis': {exc}") from None
    for role, name in cfg.get("hard_particles", {}).items():
        if name not in cfg["ensembles"]:
            raise ValueError(f"config key 'hard_particles.{role}': no ensemble {name!r}")
    cc = cfg.get("crosscheck")
    if cc:
        for key in ("granstat", "lammps"):
            if cc[key] not in cfg["ensembles"]:
                raise ValueError(f"config key 'crosscheck.{key}': no ensemble {cc[key]!r}")
            if ensemble_source(cc[key], cfg) != key:
                raise ValueError(f"config key 'crosscheck.{key}': ensemble {cc[key]!r} is not made by {key}")


def packing_params(ensemble, cfg=None):
    """Keyword arguments of granstat.params.PackingParams for one generated ensemble
    (LAMMPS runs the paper's damped MD: protocol 'md')."""
    cfg = cfg or config
    ens = cfg["ensembles"][ensemble]
    out = {k: ens[k] for k in ENSEMBLE_KEYS if k in ens}
    if ensemble_source(ensemble, cfg) == "lammps":
        out["protocol"] = "md"
    # an ensemble's own floor_damping (e.g. for its md protocol) wins over engine's
    return {**cfg["engine"], **out}


def engine_options(ensemble):
    """Engine and friction of a generated ensemble, for granstat.ensemble.packing_maker."""
    ens = config["ensembles"][ensemble]
    return {"engine": ensemble_source(ensemble), "friction": ens.get("friction", 0.0),
            "rolling_friction": ens.get("rolling_friction", 0.1)}


def analysis_config(ensemble, cfg=None):
    """Keyword arguments of granstat.analysis.AnalysisConfig for one ensemble."""
    cfg = cfg or config
    ens = cfg["ensembles"][ensemble]
    a = cfg["analysis"]
    return {"bulk": a["bulk"], "extra_weight_slices": a["extra_weight_slices"],
            "intralayer_angle": a["intralayer_angle"], "nslices": a["nslices"],
            "nc_rule_bulk": ens["nc_rule_bulk"], "nc_rule_bottom": ens["nc_rule_bottom"],
            **{k: a[k] for k in ("static_tolerance", "contact_tolerance") if k in a}}


def ensemble_files(ensemble):
    """The packing files of an ensemble of files, sorted (one batch each)."""
    return sorted(glob.glob(config["ensembles"][ensemble]["files"]))


def n_batches(ensemble):
    if ensemble_source(ensemble) == "files":
        return len(ensemble_files(ensemble))
    return math.ceil(config["ensembles"][ensemble]["realizations"] / config["batch_size"])


def packing_file(ensemble, batch):
    """The packing file of one batch: made by the pack rule, or given (an ensemble of files)."""
    if ensemble_source(ensemble) == "files":
        return ensemble_files(ensemble)[int(batch)]
    return f"results/packings/{ensemble}/batch{batch}.h5"


def measurement(ensemble):
    return f"results/measure/{ensemble}.h5"


def batch_ids(ensemble):
    return [f"{b:04d}" for b in range(n_batches(ensemble))]


def batch_measurements(ensemble):
    """The measurements of an ensemble's batches, which its aggregate merges (and which give the
    comparison's crystal-against-amorphous readings their jackknife errors)."""
    return expand("results/measure/{ensemble}/batch{batch}.h5", ensemble=ensemble, batch=batch_ids(ensemble))


def batch_indices(ensemble, batch):
    """Realization indices of one batch (the seeds depend on these indices only)."""
    bs = config["batch_size"]
    n = config["ensembles"][ensemble]["realizations"]
    b = int(batch)
    return list(range(b * bs, min((b + 1) * bs, n)))


def batch_of(ensemble, index):
    return f"{index // config['batch_size']:04d}"


CONDA_ENV = "../envs/granstat.yaml"


GENERATORS = ("kernels", "engine", "params", "interrupt", "ensemble", "lammps", "qmodel", "cli")
"""granstat's modules that make packings and q-model results (the pack and qmodel rules), and the
command line, which no rule runs."""


def analysis_code():
    """SHA-256 of the source of every other granstat module: the analysis, the formats, the
    tables and the figures.  A param of the rules that analyse (measure, the tables, the
    figures), so that a change to that library -- a definition, an observable added -- runs
    them again, as snakemake does for a change to a rule's own script; read as empty, a
    measurement made before an observable existed would be reused.  The generators are left
    out: their results are the expensive ones, and a change that keeps them to the bit (the
    tests and bench/kernel_ab.py say whether it does) must not remake them; after one that
    moves them, remake them with `--forcerun pack qmodel` (README, Running)."""
    import hashlib
    from pathlib import Path

    digest = hashlib.sha256()
    for path in sorted(Path(granstat.__file__).parent.glob("*.py")):
        if path.stem not in GENERATORS:
            for part in (path.name.encode(), b"\0", path.read_bytes()):
                digest.update(part)
    return digest.hexdigest()


ANALYSIS_CODE = analysis_code()


def figure_outputs(name):
    return [f"results/figures/{name}.{ext}" for ext in config["figures"]["formats"]]


_check_config(config)

ENSEMBLES = list(config["ensembles"])


# Job priorities: of the jobs ready to start, snakemake starts those of the highest priority first
# (its scheduler maximises the summed priority of the jobs it starts together, then the cores they
# use). Priorities change only the order of the jobs, never an output. Left equal, the order is
# arbitrary, and on two cores a paper run left one core idle for ~2 minutes: the q-model (both
# cores) waited for the last packing to end, and Table I's wall-force validation (~85 s on one core)
# waited for the last packing of the amorphous ensemble, which came near the end. So:
# * a job that analyses packings or q-model results starts as soon as its inputs are there;
# * the q-model, which needs no packing, starts before any packing (at the start of a run, when
#   both cores are free);
# * the packings go ensemble by ensemble: the ensemble playing the paper's amorphous role first
#   (whose analysis takes longest), then the crystalline one, then the rest in the config's order,
#   so that one ensemble's analysis runs beside the next one's packings.
PACKING_ORDER = [e for e in dict.fromkeys([*roles().values(), *ENSEMBLES]) if ensemble_source(e) != "files"]
ANALYSIS_PRIORITY = 2 * len(PACKING_ORDER) + 1  # above any two packings started together
# above any two one-core jobs started together: at its priority only, a figure and a packing that
# became ready with it outscored it, and the last q-model run then waited for the packings to end
QMODEL_PRIORITY = 2 * ANALYSIS_PRIORITY + 1


def pack_priority(ensemble):
    """From ``len(PACKING_ORDER)`` for the first ensemble to make down to 1 for the last."""
    return len(PACKING_ORDER) - PACKING_ORDER.index(ensemble)

from granstat.reproduction import FIG12_RUNS, QMODEL_RUNS  # the run names, defined once


def qmodel_params(run):
    """fig10 as configured; figNN_inj / figNN_noinj: the figNN sweep with / without injection."""
    if run == "fig10":
        return dict(config["qmodel"]["fig10"])
    base, variant = run.rsplit("_", 1)
    return {**config["qmodel"][base], "injection": variant == "inj"}


def example_packing(ensemble):
    if ensemble_source(ensemble) == "files":
        return ensemble_files(ensemble)[0]
    return packing_file(ensemble, batch_of(ensemble, config["figures"]["example_realization"]))


def pack_benchmarks(ensemble):
    """Wall times of the pack jobs of a generated ensemble (snakemake's benchmark files)."""
    return expand("results/benchmarks/pack/{ensemble}/batch{batch}.tsv", ensemble=ensemble, batch=batch_ids(ensemble))
