# The same pipeline, scaled down for CI (a few minutes on 2 cores): width 12 with half the
# particles keeps the paper's pile height; a few realizations; short q-model runs.
base_seed: 7
batch_size: 3

ensembles:
  amorphous:
    realizations: 6
    n: 590
    r_min: 0.4
    r_max: 0.6
    width: 12.0
    deformation: 1.0e-3
    protocol: fire
    nc_rule_bulk: none
    nc_rule_bottom: angle
  crystalline:
    realizations: 3
    n: 590
    r_min: 0.49
    r_max: 0.51
    width: 12.0
    deformation: 1.0e-3
    protocol: fire
    nc_rule_bulk: angle
    nc_rule_bottom: angle
  amorphous_hard: {realizations: 3, n: 590, r_min: 0.4, r_max: 0.6, width: 12.0, deformation: 1.0e-4,
                   protocol: fire, nc_rule_bulk: none, nc_rule_bottom: angle}
  crystalline_hard: {realizations: 3, n: 590, r_min: 0.49, r_max: 0.51, width: 12.0, deformation: 1.0e-4,
                     protocol: fire, nc_rule_bulk: angle, nc_rule_bottom: angle}
# the crosscheck target (`snakemake crosscheck --configfile config/ci.yaml`, needs LAMMPS):
# the same small damped-MD packings from granstat's engine and from LAMMPS, with the floor's
# tangential damping in both (without it a grain sliding on the frictionless floor keeps about
# one seed in ten moving for millions of steps)
  md_granstat: {engine: granstat, protocol: md, realizations: 4, n: 150, r_min: 0.4, r_max: 0.6, width: 8.0,
                deformation: 1.0e-3, floor_damping: 1.0, nc_rule_bulk: none, nc_rule_bottom: angle, skip_failed: true}
  md_lammps: {engine: lammps, realizations: 4, n: 150, r_min: 0.4, r_max: 0.6, width: 8.0,
              deformation: 1.0e-3, floor_damping: 1.0, nc_rule_bulk: none, nc_rule_bottom: angle, skip_failed: true}

# the dense gas falling at once: a short deposit, so that CI stays fast (the paper config feeds the
# dilute gas; the feed is what LAMMPS cannot run, and this file has a LAMMPS ensemble)
engine: {gas: lattice, gas_spacing: 1.25, deposition: fall}

analysis:
  bulk: [10.0, 30.0]
  extra_weight_slices: [[2.0, 3.0]]
  intralayer_angle: 20.0
  nslices: 64

qmodel:
  fig10: {lattice: 2d3, p: 0.3, p_bottom: 0.9, injection: false, layers: 60, size: 20000, realizations: 1}
  fig12: {lattice: 3d, layers: 100, size: 160, realizations: 4, histogram_every: 10}
  fig12_2d: {lattice: 2d, layers: 100, size: 20000, realizations: 4, histogram_every: 10}
  seed: 12

figures:
  formats: [pdf, png]
  scatter_size: 500
  example_realization: 0

crosscheck: {granstat: md_granstat, lammps: md_lammps}
