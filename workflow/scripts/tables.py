"""The table rules: Table I, Table II and the paper-vs-reproduction comparison."""

from _common import rule_log

with rule_log(snakemake) as log:
    import pandas as pd
    import yaml

    from granstat import reproduction
    from granstat.analysis import EnsembleMeasurement
    from granstat.io import atomic_output, read_qmodel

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
        q = {k: read_qmodel(inp[k]) for k in ("fig10", "fig12_inj", "fig12_noinj", "fig12_2d_inj", "fig12_2d_noinj")}
        rep = reproduction.reproduced_values(EnsembleMeasurement.load(inp["amorphous"]),
                                             EnsembleMeasurement.load(inp["crystalline"]), q)
        df = reproduction.comparison_table(paper, rep)
        write(out[0], df.to_csv(index=False))
        write(out[1], "# Paper values versus this reproduction\n\n" + reproduction.to_markdown(df))
        write(out[2], reproduction.qmodel_fits(q).to_csv(index=False))
    elif table == "analysis_tables":
        ms = {k: EnsembleMeasurement.load(inp[k]) for k in ("amorphous", "crystalline")}
        write(out[0], reproduction.rule_sensitivity(ms).to_csv(index=False))
        write(out[1], reproduction.tail_rates(ms).to_csv(index=False))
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
