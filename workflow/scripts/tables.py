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
        t1 = reproduction.table_one()
        sim = reproduction.table_one_simulation(EnsembleMeasurement.load(inp["amorphous"]))
        rows = t1.to_dict("records")
        rows.append({"deformation_percent": "simulation (this work)", "gamma": sim["gamma"], "rho0": sim["rho0"],
                     "rho1": sim["rho1"], "nc_rho2_eq_rho3": sim["nc_rho2_eq_rho3"],
                     "alpha_rho2_eq_rho3": sim["alpha_rho2_eq_rho3"], "nc_rho3_zero": sim["nc_rho3_zero"],
                     "alpha_rho3_zero": sim["alpha_rho3_zero"], "true_rho0": sim["true_rho0"],
                     "true_rho1": sim["true_rho1"], "true_mean_nc": sim["true_mean_nc"]})
        df = pd.DataFrame(rows)
        write(out[0], df.to_csv(index=False))
        cols = ["deformation_percent", "gamma", "rho0", "rho1", "nc_rho2_eq_rho3", "alpha_rho2_eq_rho3",
                "nc_rho3_zero", "alpha_rho3_zero"]
        write(out[1], df[cols].to_latex(index=False, float_format="%.2f"))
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
    print(f"{table}: wrote {', '.join(out)}", file=log)
