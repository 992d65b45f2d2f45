$schema: "https://json-schema.org/draft/2020-12/schema"
title: drumflow campaign config
description: >
  What a campaign is (campaign), and the numerical controls of each step
  (dem, coarse_grain, fit). Physical parameters live in the scenes; a group
  may set or sweep any scene field by its dotted name. The scene classes
  validate every case again (dem_cases.spec.parse_scene).
type: object
additionalProperties: false
required: [campaign, dem, coarse_grain, fit]

$defs:
  dotted_fields:
    description: scene fields by dotted name, e.g. drum.omega, phases.average or seed
    type: object
    propertyNames:
      pattern: "^[a-z_][a-z0-9_]*(\\.[a-z_][a-z0-9_]*)*$"

properties:
  campaign:
    type: object
    additionalProperties: false
    required: [name, groups]
    properties:
      name:
        description: prefix of every case name; keeps campaigns apart under results/
        type: string
        pattern: "^[A-Za-z][A-Za-z0-9-]*$"
      set:
        description: scene fields fixed for every group (numerical controls such as phases.average)
        $ref: "#/$defs/dotted_fields"
      groups:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [scene]
          properties:
            scene:
              description: a built-in scene (default, smoke) or a scene YAML path relative to the working directory
              type: string
              minLength: 1
            label:
              description: the group's part of the case names (default, the scene file's stem)
              type: string
              pattern: "^[A-Za-z][A-Za-z0-9-]*$"
            set:
              description: scene fields fixed for this group
              $ref: "#/$defs/dotted_fields"
            sweep:
              description: scene fields and their values; every combination is one case
              allOf:
                - $ref: "#/$defs/dotted_fields"
                - additionalProperties:
                    type: array
                    minItems: 1
                    uniqueItems: true

  dem:
    type: object
    additionalProperties: false
    required: [dump_format, particle_steps_per_core_second]
    properties:
      dump_format:
        description: binary dumps read about 50 times faster than text ones
        enum: [text, binary]
      particle_steps_per_core_second:
        description: >
          throughput of LIGGGHTS on one core, measured on the target machine;
          sets the runtime estimate that a cluster job asks for
        type: number
        exclusiveMinimum: 0
      grains_per_rank:
        description: >
          grains per MPI rank of a LIGGGHTS run (ranks = grains / this,
          at least 1, at most --cores); below about 3000 grains a second
          rank gains less than a second case run beside it
        type: integer
        minimum: 1
        default: 3000

  coarse_grain:
    description: postproc.profiles.ProfileSettings (lengths in grain diameters)
    type: object
    additionalProperties: false
    required: [strip_half_width, kernel, kernel_width]
    properties:
      strip_half_width: {type: number, exclusiveMinimum: 0}
      kernel: {enum: [heaviside, gaussian]}
      kernel_width: {type: number, exclusiveMinimum: 0}
      wall_clearance: {type: number, minimum: 0}
      z_top:
        description: highest output depth above the free surface
        type: number
        minimum: 0

  fit:
    type: object
    additionalProperties: false
    required: [form, wall_margin]
    properties:
      form:
        description: profile form of model.velocity_profile
        enum: [asymptotic, full]
      wall_margin:
        description: depth (d) above the deepest bin left out of the fits (grains slip on the wall)
        type: number
        minimum: 0
