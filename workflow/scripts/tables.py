"""The table rules: Table I, Table II and the paper-vs-reproduction comparison."""

from _common import rule_log

with rule_log(snakemake) as log:
    import pandas as pd
    import yaml

    from granstat import reproduction
    from granstat.io import atomic_output, read_qmodel
    from granstat.measurement import EnsembleMeasurement

    inp = snakemake.input
    out = snakemake.output
    table = snakemake.params.table

    def write(path, text):
        with atomic_output(path) as tmp:
            tmp.write_text(text)

    if table == "table1":
        m = EnsembleMeasurement.load(inp["amorphous"])
        df = reproduction.table_one_rows(m)
        write(out[0], df.to_csv(index=False))
        cols = ["deformation_percent", "gamma", "rho0", "rho1", "nc_rho2_eq_rho3", "alpha_rho2_eq_rho3",
                "nc_rho3_zero", "alpha_rho3_zero"]
        write(out[1], df[cols].to_latex(index=False, float_format="%.2f", na_rep="--"))
        val = reproduction.wall_force_validation(m)
        write(out[2], val.to_csv(index=False))
        write(out[3], "# The wall-force estimator on data whose truth is known\n\n" + reproduction.markdown_table(val))
    elif table == "table2":
        frac, err, coord = reproduction.table_two(EnsembleMeasurement.load(inp["amorphous"]))
        long = frac.stack().rename("percent").to_frame().join(err.stack().rename("std_error"))
        write(out[0], long.reset_index().to_csv(index=False))
        tex = frac.to_latex(float_format="%.1f")
        tex += f"% <n_c + n_b> = {coord.value:.3f} +- {coord.err:.3f}\n"
        write(out[1], tex)
    elif table == "comparison":
        paper = yaml.safe_load(open(inp["paper_values"]))["values"]
        q = {k: read_qmodel(inp[k]) for k in reproduction.QMODEL_RUNS}
        amor, crys = EnsembleMeasurement.load(inp["amorphous"]), EnsembleMeasurement.load(inp["crystalline"])
        batches = tuple([EnsembleMeasurement.load(path) for path in inp[f"{role}_batches"]]
                        for role in ("amorphous", "crystalline"))
        rep = reproduction.reproduced_values(amor, crys, q, batches)
        df = reproduction.explain(reproduction.comparison_table(paper, rep), reproduction.sensitivity_readings(amor, crys))
        write(out[0], df.to_csv(index=False))
        write(out[1], "# Paper values versus this reproduction\n\n" + reproduction.to_markdown(df))
        write(out[2], reproduction.qmodel_fits(q).to_csv(index=False))
    elif table == "analysis_tables":
        ms = {k: EnsembleMeasurement.load(inp[k]) for k in ("amorphous", "crystalline")}
        write(out[0], reproduction.rule_sensitivity(ms).to_csv(index=False))
        write(out[1], reproduction.tail_rates(ms).to_csv(index=False))
    elif table == "sensitivity":
        from granstat import plots

        amor, crys = EnsembleMeasurement.load(inp["amorphous"]), EnsembleMeasurement.load(inp["crystalline"])
        paper = {v["key"]: v for v in yaml.safe_load(open(inp["paper_values"]))["values"]}
        df = reproduction.sensitivity_readings(amor, crys)
        df.insert(1, "paper", [paper[k]["value"] if k in paper else float("nan") for k in df["key"]])
        write(out[0], df.to_csv(index=False))
        write(out[1], "# The paper numbers under every reading of the definitions its footnotes leave open\n\n"
              + reproduction.markdown_table(df))
        plots.save(plots.sensitivity(amor, crys), out[2:])
    elif table == "hard_particles":
        from granstat import plots

        paper = yaml.safe_load(open(inp["paper_values"]))["values"]
        q = {k: read_qmodel(inp[k]) for k in reproduction.QMODEL_RUNS}
        ms = {k: EnsembleMeasurement.load(inp[k]) for k in ("amorphous", "crystalline", "amorphous_hard",
                                                              "crystalline_hard")}
        df = reproduction.softness_comparison(paper, ms, q)
        write(out[0], df.to_csv(index=False))
        write(out[1], "# The paper's softness (deformation 1e-3) against harder particles\n\n"
              + reproduction.markdown_table(df))
        plots.save(plots.hard_particles(ms), out[2:])
    elif table == "depth_profiles":
        from granstat import plots

        ms = {role: EnsembleMeasurement.load(inp[role]) for role in ("amorphous", "crystalline")}
        write(out[0], reproduction.depth_profiles(ms).to_csv(index=False))
        plots.save(plots.depth_profiles(ms), out[1:])
    elif table == "crosscheck":
        import numpy as np

        ms = {k: EnsembleMeasurement.load(inp[k]) for k in ("granstat", "lammps")}
        from granstat.io import read_inventory

        # wall time per static packing of each job (time spent on skipped packings included)
        seconds = {k: np.array([pd.read_csv(t, sep="\t")["s"].iloc[0] / max(len(read_inventory(p)), 1)
                                for t, p in zip(inp[f"{k}_times"], inp[f"{k}_packings"])]) for k in ms}
        df = reproduction.crosscheck(ms["granstat"], ms["lammps"], seconds)
        write(out[0], df.to_csv(index=False))
        write(out[1], "# granstat's engine against LAMMPS, the same physics\n\n" + reproduction.markdown_table(df))
    print(f"{table}: wrote {', '.join(out)}", file=log)
