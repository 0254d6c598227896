$schema: "https://json-schema.org/draft/2020-12/schema"
title: granstat workflow configuration
description: >
  The keys listed under 'required' must be given (no schema defaults are relied on, so
  cluster jobs see exactly what the config says); the optional ones are marked so and
  their defaults documented in config/README.md. Units: lengths in mean diameters,
  forces in mean-particle weights, heights from the bottom wall.
type: object
additionalProperties: false
required: [base_seed, batch_size, ensembles, engine, analysis, qmodel, figures]
properties:
  base_seed:
    type: integer
    minimum: 0
    description: seeds derive from (base_seed, ensemble name, realization index)
  batch_size:
    type: integer
    minimum: 1
    description: realizations per pack job; does not change any packing
  ensembles:
    type: object
    description: >
      the packing ensembles, under any names; the ensembles that play the paper's
      amorphous and crystalline roles are named by 'paper' (default: the ensembles
      called amorphous and crystalline)
    additionalProperties: {$ref: "#/$defs/ensemble"}
  paper:
    type: object
    description: optional; which ensemble plays each of the paper's roles in its figures and tables
    additionalProperties: false
    properties:
      amorphous: {type: string, description: "the amorphous packings (Secs. II-V); default 'amorphous'"}
      crystalline: {type: string, description: "the crystalline packings (Sec. IV-A); default 'crystalline'"}
  hard_particles:
    type: object
    description: optional; the harder-particle ensembles compared with the paper's by the hard_particles target
    additionalProperties: false
    required: [amorphous, crystalline]
    properties:
      amorphous: {type: string, description: "the amorphous ensemble of harder particles"}
      crystalline: {type: string, description: "the crystalline ensemble of harder particles"}
  crosscheck:
    type: object
    description: optional; the two ensembles of the same physics compared by the crosscheck target
    additionalProperties: false
    required: [granstat, lammps]
    properties:
      granstat: {type: string, description: an ensemble made by granstat's engine}
      lammps: {type: string, description: an ensemble made by LAMMPS}
  engine:
    type: object
    description: overrides of granstat.params.PackingParams for every ensemble
    additionalProperties: false
    properties:
      damping_ratio: {type: number, minimum: 0, description: "damping ratio of a mean particle's wall contact (optional; default 0.2)"}
      steps_per_collision: {type: number, exclusiveMinimum: 0, description: "time steps per Hertz collision time of the impact with the shortest one, each pair's own (optional; default 8)"}
      steps_per_static_period: {type: number, exclusiveMinimum: 0, description: "cap of the MD step, in steps per small-oscillation period of the stiffest static contact (present, under twice its load, with adaptive_dt) (optional; default 13)"}
      skin: {type: number, exclusiveMinimum: 0, description: "Verlet-list skin, d (optional; default 0.3)"}
      fast_skin: {type: number, exclusiveMinimum: 0, description: "Longest Verlet-list skin of a pair: a grain moving faster than a free fall through one diameter reaches as far as it moves in 40 steps, up to fast_skin / 2, d; >= skin (optional; default 2.0)"}
      gas_spacing: {type: number, minimum: 1, description: "mean spacing of the initial gas in units of 2 r_max (optional; default 3.0)"}
      deposition: {enum: [fall, feed], description: "the gas falls from rest all at once, or is carried down at feed_speed and released feed_height above the deposit (optional; default fall; the paper config sets feed, which has a dilute limit)"}
      feed_speed: {type: number, exclusiveMinimum: 0, description: "feed deposition: speed at which the gas is carried down, d / sqrt(d/g) (optional; default 5)"}
      feed_height: {type: number, minimum: 0, description: "feed deposition: release height above the top of the deposit, d (optional; default 2)"}
      gas: {enum: [lattice, random], description: "positions of the initial gas: a jittered square lattice, or uniform and non-overlapping in the same box (optional; default random)"}
      adaptive_dt: {type: boolean, description: "MD step from the impacts the Verlet list allows and the contacts present, instead of the worst cases of the whole run (optional; default true)"}
      floor_damping: {type: number, minimum: 0, description: "tangential damping of the floor contact in units of its normal damping; zero at rest (optional; default 0)"}
      gas_speed: {type: number, minimum: 0, description: "standard deviation of each initial velocity component (optional; default 0.5)"}
      ke_tol: {type: number, exclusiveMinimum: 0, description: "static criterion, kinetic energy per particle in m g d (optional; default 1e-12)"}
      force_tol: {type: number, exclusiveMinimum: 0, description: "static criterion, max |net force| / (m g) (optional; default 1e-4)"}
      hold_checks: {type: integer, minimum: 1, description: "consecutive checks at which the static criterion must hold (optional; default 3)"}
      check_every: {type: integer, minimum: 1, description: "steps between static checks (optional; default 200)"}
      settle_ke: {type: number, exclusiveMinimum: 0, description: "fire protocol, KE per particle at which FIRE takes over (optional; default 1e-2)"}
      max_steps: {type: integer, minimum: 1, description: "step cap per packing (optional; default 1e7)"}
  analysis:
    type: object
    description: what to measure (granstat.analysis.AnalysisConfig)
    additionalProperties: false
    required: [bulk, extra_weight_slices, intralayer_angle, nslices]
    properties:
      bulk:
        type: array
        items: {type: number, minimum: 0}
        minItems: 2
        maxItems: 2
        description: bulk region lo <= h < hi
      extra_weight_slices:
        description: "further regions [lo, hi) whose P(w) is measured (Fig. 5a: 2 < h < 3)"
        type: array
        items: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
      intralayer_angle: {type: number, minimum: 0, exclusiveMaximum: 90, description: "degrees from horizontal within which a contact is intralayer (rule angle)"}
      nslices: {type: integer, minimum: 4, maximum: 4096, description: "number of 1-d slices for the rescaling and Fig. 11"}
      static_tolerance: {type: number, exclusiveMinimum: 0, description: "largest force residual per particle (m g) of a packing that is measured (optional; default 1e-3)"}
      contact_tolerance: {type: number, exclusiveMinimum: 0, description: "largest mismatch between a measured packing's contacts and its geometry, as a fraction of r_i + r_j (optional; default 0.02)"}
  qmodel:
    type: object
    description: the q-model runs (Secs. VI-VII)
    additionalProperties: false
    required: [fig10, fig12, fig12_2d, seed]
    properties:
      fig10: {$ref: "#/$defs/qmodel_run", description: "Fig. 10: random connectivity"}
      fig12: {$ref: "#/$defs/qmodel_run", description: "Fig. 12: 3D relaxation, run with and without injection"}
      fig12_2d: {$ref: "#/$defs/qmodel_run", description: "the 2D analogue of Fig. 12"}
      seed: {type: integer, minimum: 0, description: "seed of every q-model run"}
  figures:
    type: object
    description: figure output
    additionalProperties: false
    required: [formats, scatter_size, example_realization]
    properties:
      formats:
        description: file formats of every figure
        type: array
        items: {enum: [pdf, png, svg]}
        minItems: 1
      scatter_size: {type: integer, minimum: 1, description: "(f, phi) points per panel of Fig. 3"}
      example_realization: {type: integer, minimum: 0, description: "the packing drawn in Figs. 1, 2b and 7a"}
$defs:
  ensemble:
    type: object
    description: >
      generated ('engine' granstat or lammps: realizations, n, r_min, r_max, width,
      deformation, and protocol for granstat) or given ('files'); the n_c rules always
    additionalProperties: false
    required: [nc_rule_bulk, nc_rule_bottom]
    properties:
      engine: {enum: [granstat, lammps], description: "optional; who makes the packings; default granstat"}
      files: {type: string, description: "a glob of granstat.packings files (instead of an engine)"}
      realizations: {type: integer, minimum: 1, description: number of packings}
      n: {type: integer, minimum: 1, description: particles per packing}
      r_min: {type: number, exclusiveMinimum: 0, description: "smallest radius (d); radii uniform in [r_min, r_max]"}
      r_max: {type: number, exclusiveMinimum: 0, description: "largest radius (d)"}
      width: {type: number, exclusiveMinimum: 0, description: "period of the box in x (d)"}
      deformation: {type: number, exclusiveMinimum: 0, maximum: 0.05, description: "overlap / d of a mean particle on the wall under its own weight"}
      protocol: {enum: [md, fire], description: "granstat engine: md (damped MD until static, the paper's) or fire; LAMMPS always runs md"}
      floor_damping: {type: number, minimum: 0, description: "optional, generated: the floor's tangential damping for this ensemble (engine.floor_damping otherwise); it removes md's sliding zero mode"}
      friction: {type: number, minimum: 0, description: "optional, engine lammps: tangential Coulomb coefficient; default 0"}
      rolling_friction: {type: number, minimum: 0, description: "optional, engine lammps with friction: rolling resistance; default 0.1"}
      skip_failed: {type: boolean, description: "optional; leave out (and log) packings that miss the static criterion instead of stopping; default false"}
      nc_rule_bulk: {enum: [none, angle, topological], description: which contacts count in n_c in the bulk}
      nc_rule_bottom: {enum: [none, angle, topological], description: which contacts count in n_c at the bottom}
  qmodel_run:
    type: object
    additionalProperties: false
    required: [lattice, layers, size, realizations]
    properties:
      lattice: {enum: ["2d", "2d3", "3d"], description: "2d: two supporting sites; 2d3: Fig. 10a's three; 3d: fcc stacking"}
      p: {type: number, minimum: 0, maximum: 1, description: "probability that a site cuts one of its bonds (optional; default 0)"}
      p_bottom: {type: number, minimum: 0, maximum: 1, description: "p for the transmission into the last layer (optional; default p)"}
      injection: {type: boolean, description: "add mg = 1 per site and layer (optional; default true; fig12 runs both)"}
      layers: {type: integer, minimum: 2, description: "number of layers (depth t)"}
      size: {type: integer, minimum: 3, description: "linear size of a layer: size sites in 2D, size^2 in 3D"}
      realizations: {type: integer, minimum: 1, description: independent columns}
      histogram_every: {type: integer, minimum: 1, description: "P(w) and P(qw) at every this many depths and at the last (optional; default 1); the moments at every depth"}
