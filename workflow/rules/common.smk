# Helpers shared by all rule files -- config validation, batches, parameters.
import math

import granstat
from snakemake.utils import validate


validate(config, schema="../schemas/config.schema.yaml", set_default=False)


def _check_config(cfg):
    """Cross-key checks the JSON schema cannot express; each names the key."""
    from granstat.analysis import AnalysisConfig
    from granstat.engine import PackingParams

    for name, ens in cfg["ensembles"].items():
        if ens["r_min"] > ens["r_max"]:
            raise ValueError(
                f"config key 'ensembles.{name}.r_min' ({ens['r_min']}) exceeds 'ensembles.{name}.r_max' ({ens['r_max']})"
            )
        try:
            PackingParams(**packing_params(name, cfg))
        except ValueError as exc:
            raise ValueError(f"config 'ensembles.{name}' / 'engine': {exc}") from None
        try:
            AnalysisConfig.from_dict(analysis_config(name, cfg))
        except ValueError as exc:
            raise ValueError(f"config 'analysis': {exc}") from None
    lo, hi = cfg["analysis"]["bulk"]
    if not lo < hi:
        raise ValueError(f"config key 'analysis.bulk': lower bound {lo} must be below upper bound {hi}")


ENSEMBLE_KEYS = ("n", "r_min", "r_max", "width", "deformation", "protocol")


def packing_params(ensemble, cfg=None):
    """Keyword arguments of granstat.engine.PackingParams for one ensemble."""
    cfg = cfg or config
    ens = cfg["ensembles"][ensemble]
    return {**{k: ens[k] for k in ENSEMBLE_KEYS}, **cfg["engine"]}


def analysis_config(ensemble, cfg=None):
    """Keyword arguments of granstat.analysis.AnalysisConfig for one ensemble."""
    cfg = cfg or config
    ens = cfg["ensembles"][ensemble]
    a = cfg["analysis"]
    return {"bulk": a["bulk"], "extra_weight_slices": a["extra_weight_slices"],
            "intralayer_angle": a["intralayer_angle"], "nslices": a["nslices"],
            "nc_rule_bulk": ens["nc_rule_bulk"], "nc_rule_bottom": ens["nc_rule_bottom"]}


def n_batches(ensemble):
    return math.ceil(config["ensembles"][ensemble]["realizations"] / config["batch_size"])


def batch_ids(ensemble):
    return [f"{b:04d}" for b in range(n_batches(ensemble))]


def batch_indices(ensemble, batch):
    """Realization indices of one batch (the seeds depend on these indices only)."""
    bs = config["batch_size"]
    n = config["ensembles"][ensemble]["realizations"]
    b = int(batch)
    return list(range(b * bs, min((b + 1) * bs, n)))


def batch_of(ensemble, index):
    return f"{index // config['batch_size']:04d}"


CONDA_ENV = "../envs/granstat.yaml"


def figure_outputs(name):
    return [f"results/figures/{name}.{ext}" for ext in config["figures"]["formats"]]


_check_config(config)

ENSEMBLES = list(config["ensembles"])

QMODEL_RUNS = ["fig10", "fig12_inj", "fig12_noinj", "fig12_2d_inj", "fig12_2d_noinj"]


def qmodel_params(run):
    """fig10 as configured; figNN_inj / figNN_noinj: the figNN sweep with / without injection."""
    if run == "fig10":
        return dict(config["qmodel"]["fig10"])
    base, variant = run.rsplit("_", 1)
    return {**config["qmodel"][base], "injection": variant == "inj"}


def example_packing(ensemble):
    return f"results/packings/{ensemble}/batch{batch_of(ensemble, config['figures']['example_realization'])}.h5"
