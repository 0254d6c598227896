# The crosscheck target at the paper's scale: the same physics (1180 particles, radii 0.4-0.6,
# width 24, deformation 1e-3, the same initial gas from the same seeds, damped MD to the same
# static criterion) through granstat's engine and through LAMMPS. About 20 minutes on 2 cores:
#   snakemake --cores 2 crosscheck --configfile config/crosscheck.yaml
# Both engines damp the floor contact tangentially (floor_damping 1, README, Protocols): without
# it a grain sliding on the frictionless floor keeps about one packing in ten from the static
# criterion within max_steps. Packings that still miss it are left out and logged, in both alike.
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
    floor_damping: 1.0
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
    floor_damping: 1.0
    nc_rule_bulk: none
    nc_rule_bottom: angle
    skip_failed: true

engine:
  max_steps: 1500000
  deposition: fall           # the deposition both engines run (config/config.yaml feeds the gas)

crosscheck: {granstat: md_granstat, lammps: md_lammps}
