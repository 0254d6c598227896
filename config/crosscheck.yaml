# The crosscheck target at the paper's scale: the same physics (1180 particles, radii 0.4-0.6,
# width 24, deformation 1e-3, the same initial gas from the same seeds, damped MD to the same
# static criterion) through granstat's engine and through LAMMPS. About 20 minutes on 2 cores:
#   snakemake --cores 2 crosscheck --configfile config/crosscheck.yaml
# Packings that miss the static criterion within max_steps (a grain sliding on the frictionless
# floor, about one in ten with damped MD) are left out and logged, in both engines alike.
batch_size: 3

ensembles:
  md_granstat:
    engine: granstat
    protocol: md
    realizations: 16
    n: 1180
    r_min: 0.4
    r_max: 0.6
    width: 24.0
    deformation: 1.0e-3
    nc_rule_bulk: none
    nc_rule_bottom: angle
    skip_failed: true
  md_lammps:
    engine: lammps
    realizations: 16
    n: 1180
    r_min: 0.4
    r_max: 0.6
    width: 24.0
    deformation: 1.0e-3
    nc_rule_bulk: none
    nc_rule_bottom: angle
    skip_failed: true

engine:
  max_steps: 1500000
  deposition: fall           # the deposition both engines run (config/config.yaml feeds the gas)

crosscheck: {granstat: md_granstat, lammps: md_lammps}
