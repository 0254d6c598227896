# granstat: the paper-scale reproduction of Snoeijer et al., PRE 70, 011301 (2004).
# Units: lengths in mean diameters, forces in mean-particle weights, heights from the wall.
# Every key is documented in config/README.md (and validated by workflow/schemas/config.schema.yaml).

base_seed: 20040701          # seeds derive from (base_seed, ensemble name, realization index)
batch_size: 50               # realizations per `pack` job (does not change any packing)

ensembles:
  amorphous:                 # Sec. II: radii uniform in 0.4-0.6
    realizations: 1100
    n: 1180
    r_min: 0.4
    r_max: 0.6
    width: 24.0
    deformation: 1.0e-3      # 0.1 % under own weight (the paper's; 1e-4 = its "harder particles")
    protocol: fire           # fire (fast) or md (the paper's damped MD until static)
    nc_rule_bulk: none       # Table II / Fig. 5b count every contact in the amorphous bulk
    nc_rule_bottom: angle    # intralayer (almost horizontal) contacts excluded at the bottom
  crystalline:               # Sec. IV-A: radii uniform in 0.49-0.51
    realizations: 1100
    n: 1180
    r_min: 0.49
    r_max: 0.51
    width: 24.0
    deformation: 1.0e-3
    protocol: fire
    nc_rule_bulk: angle      # horizontal neighbours of a crystal row are not "above"
    nc_rule_bottom: angle
  # Sec. II-A, footnote [foothard]: "harder particles (deformation 0.01 %) gave similar results".
  # 300 realizations each (~3x the steps per packing of the soft ones): combined errors of a
  # soft-hard difference ~2.2x the soft ensemble's own, e.g. 0.002 on <n_c + n_b> and ~0.003 on
  # the bulk rho_{n_c}: enough to tell "similar" from a change of the contact geometry. Made
  # only by the hard_particles target, not by `all`.
  amorphous_hard:
    realizations: 300
    n: 1180
    r_min: 0.4
    r_max: 0.6
    width: 24.0
    deformation: 1.0e-4
    protocol: fire
    nc_rule_bulk: none
    nc_rule_bottom: angle
  crystalline_hard:
    realizations: 300
    n: 1180
    r_min: 0.49
    r_max: 0.51
    width: 24.0
    deformation: 1.0e-4
    protocol: fire
    nc_rule_bulk: angle
    nc_rule_bottom: angle

hard_particles: {amorphous: amorphous_hard, crystalline: crystalline_hard}   # soft (the paper roles) vs hard

engine:                      # overrides of granstat.engine.PackingParams (config/README.md)
  deposition: feed           # the preparation with a dilute limit (README, Preparation): the dilute gas (3.0)
                             # fed onto the deposit at bounded impacts; `fall` = the gas falling all at once

analysis:
  bulk: [10.0, 30.0]
  extra_weight_slices: [[2.0, 3.0]]
  intralayer_angle: 20.0     # degrees from horizontal
  nslices: 64

qmodel:
  fig10:                     # Sec. VI-B: 2D square lattice, p = 0.3 bulk, 0.9 into the bottom layer
    lattice: 2d3
    p: 0.3
    p_bottom: 0.9
    injection: false
    layers: 200
    size: 200000
    realizations: 2
  fig12:                     # Sec. VII-B: 3D (fcc) q-model, with and without injection
    lattice: 3d
    layers: 1000
    size: 512
    realizations: 8
    histogram_every: 10      # Fig. 12 reads the moments, recorded at every depth
  fig12_2d:                  # the 2D analogue (1/sqrt(t) relaxation)
    lattice: 2d
    layers: 1000
    size: 200000
    realizations: 8
    histogram_every: 10
  seed: 12

figures:
  formats: [pdf, png]
  scatter_size: 4000         # (f, phi) points per panel of Fig. 3
  example_realization: 0     # the packing drawn in Figs. 1, 2b and 7a
