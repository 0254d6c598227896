$schema: "https://json-schema.org/draft/2020-12/schema"
title: granstat workflow configuration
description: >
  Every key is required (no schema defaults are relied on, so cluster jobs see
  exactly what the config says). Units: lengths in mean diameters, forces in
  mean-particle weights, heights from the bottom wall.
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
    description: the packing ensembles; both 'amorphous' and 'crystalline' are needed for every figure
    minProperties: 1
    required: [amorphous, crystalline]
    additionalProperties: false
    properties:
      amorphous: {$ref: "#/$defs/ensemble"}
      crystalline: {$ref: "#/$defs/ensemble"}
  engine:
    type: object
    description: overrides of granstat.engine.PackingParams for every ensemble
    additionalProperties: false
    properties:
      damping_ratio: {type: number, minimum: 0}
      steps_per_collision: {type: number, exclusiveMinimum: 0}
      skin: {type: number, exclusiveMinimum: 0}
      gas_spacing: {type: number, minimum: 1}
      gas_speed: {type: number, minimum: 0}
      ke_tol: {type: number, exclusiveMinimum: 0}
      force_tol: {type: number, exclusiveMinimum: 0}
      hold_checks: {type: integer, minimum: 1}
      check_every: {type: integer, minimum: 1}
      settle_ke: {type: number, exclusiveMinimum: 0}
      max_steps: {type: integer, minimum: 1}
  analysis:
    type: object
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
        type: array
        items: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2}
      intralayer_angle: {type: number, minimum: 0, exclusiveMaximum: 90}
      nslices: {type: integer, minimum: 4, maximum: 4096}
  qmodel:
    type: object
    additionalProperties: false
    required: [fig10, fig12, fig12_2d, seed]
    properties:
      fig10: {$ref: "#/$defs/qmodel_run"}
      fig12: {$ref: "#/$defs/qmodel_run"}
      fig12_2d: {$ref: "#/$defs/qmodel_run"}
      seed: {type: integer, minimum: 0}
  figures:
    type: object
    additionalProperties: false
    required: [formats, scatter_size, example_realization]
    properties:
      formats:
        type: array
        items: {enum: [pdf, png, svg]}
        minItems: 1
      scatter_size: {type: integer, minimum: 1}
      example_realization: {type: integer, minimum: 0}
$defs:
  ensemble:
    type: object
    additionalProperties: false
    required: [realizations, n, r_min, r_max, width, deformation, protocol, nc_rule_bulk, nc_rule_bottom]
    properties:
      realizations: {type: integer, minimum: 1}
      n: {type: integer, minimum: 1}
      r_min: {type: number, exclusiveMinimum: 0}
      r_max: {type: number, exclusiveMinimum: 0}
      width: {type: number, exclusiveMinimum: 0}
      deformation: {type: number, exclusiveMinimum: 0, maximum: 0.05}
      protocol: {enum: [md, fire]}
      nc_rule_bulk: {enum: [none, angle, topological]}
      nc_rule_bottom: {enum: [none, angle, topological]}
  qmodel_run:
    type: object
    additionalProperties: false
    required: [lattice, layers, size, realizations]
    properties:
      lattice: {enum: ["2d", "2d3", "3d"]}
      p: {type: number, minimum: 0, maximum: 1}
      p_bottom: {type: number, minimum: 0, maximum: 1}
      injection: {type: boolean}
      layers: {type: integer, minimum: 2}
      size: {type: integer, minimum: 3}
      realizations: {type: integer, minimum: 1}
