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
      advise:
        description: >
          move every case to the cheapest settings whose measured shifts stay
          within the tolerance on the quantities named (python -m dem_cases
          advise; docs/tradeoff.md), after its set and sweep fields
        type: object
        additionalProperties: false
        required: [tolerance]
        properties:
          tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          quantities:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [gamma0, lam, theta, decay_length]}
          table:
            description: >
              a tradeoff table, relative to the working directory or else to the
              drumflow checkout (default, the measured benchmarks/results/tradeoff.csv)
            type: string
            minLength: 1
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
            branch_from:
              description: >
                the name of a case of this campaign whose steady flowing bed every
                case of this group starts from, at its fill step (a branched
                transient, dem_cases.branches), instead of turning its own fill;
                that case must share the grains and the drum (it may itself be branched, but no loop)
              type: string
              minLength: 1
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
      share_fills:
        description: >
          fill once for the cases that share their grains, drum and fill (the
          fill key of dem_cases.fills: any Omega, transient or averaging) and
          start each of them from that fill's restart (rule fill_drum); a
          branched case is another realisation of the case, statistically
          equivalent but not bit for bit the one run from step 0. false: every
          case fills its own drum
        type: boolean
        default: true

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

  analysis_variants:
    description: >
      the same runs coarse-grained again with other analysis choices, by
      name; half the spread of every quantity a verdict measures over them
      joins its systematic error (docs/verdicts.md)
    type: object
    propertyNames:
      pattern: "^[a-z][a-z0-9_]*$"
    additionalProperties:
      description: coarse_grain settings that this variant changes
      type: object
      minProperties: 1
      additionalProperties: false
      properties:
        strip_half_width: {type: number, exclusiveMinimum: 0}
        kernel: {enum: [heaviside, gaussian]}
        kernel_width: {type: number, exclusiveMinimum: 0}
        wall_clearance: {type: number, minimum: 0}
        surface_reference: {enum: [frame, mean]}
        rotation_fit: {enum: [torque, normal]}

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

  verdicts:
    description: >
      the named tolerances of the verdicts and the thresholds of their
      preconditions (drumflow.campaign.verdicts.Settings; docs/verdicts.md gives
      the reasons); every name is optional and keeps its default
    type: object
    additionalProperties: false
    properties:
      creep_curvature: {type: number, exclusiveMinimum: 0, default: 0.3, description: "Relative change of the creep's decay rate across the decades fitted."}
      creep_length: {type: number, exclusiveMinimum: 0, default: 0.15, description: "Relative deviation of the creep decay length from lambda/2."}
      layer_curvature: {type: number, exclusiveMinimum: 0, default: 0.2, description: "Relative change of the layer's shear rate across the layer."}
      gamma0_change: {type: number, exclusiveMinimum: 0, default: 0.1, description: "Relative change of gamma0 over the range of R, theta or restitution the campaign spans."}
      eq14_exponent: {type: number, exclusiveMinimum: 0, default: 0.25, description: "Deviation of alpha in theta = Phi_M + p Omega^alpha from 1."}
      eq17_omega_exponent: {type: number, exclusiveMinimum: 0, default: 0.15, description: "Deviation of the exponent of Omega in R from 1/2."}
      eq17_H_exponent: {type: number, exclusiveMinimum: 0, default: 0.2, description: "Deviation of the exponent of H in R from 1."}
      eq17_prefactor: {type: number, exclusiveMinimum: 0, default: 0.25, description: "Relative deviation of R / (H Omega^(1/2)) from (4 / (3 gamma0))^(1/2)."}
      nu_transition: {type: number, exclusiveMinimum: 0, default: 0.5, description: "Relative deviation of the volume fraction's transition length from lambda."}
      nu_bed: {type: number, exclusiveMinimum: 0, default: 0.04, description: "Deviation of the bed's volume fraction from nu_c* = 0.64."}
      temperature_log_span: {type: number, exclusiveMinimum: 0, default: 0.693147, description: "|ln(T_top / T_bottom)| across the flowing layer: a factor 2."}
      surface_shear_delta_aic: {type: number, exclusiveMinimum: 0, default: 4, description: "Summed Delta AIC (in units of the better fit's reduced chi^2) that prefers one form."}
      creep_nonlocal_delta_chi2: {type: number, exclusiveMinimum: 0, default: 4, description: "Summed creep chi^2 difference, local mu(I) minus non-local fluidity, that tells them apart."}
      froude_rolling_max: {type: number, exclusiveMinimum: 0, default: 0.03, description: "Omega^2 H up to which the surface stays flat at the centre (measured: S-shaped from 0.03, docs/stability.md)."}
      froude_cascading_max: {type: number, exclusiveMinimum: 0, default: 0.5, description: "Omega^2 H from which grains fly across the drum (measured, docs/stability.md): cataracting."}
      H_over_R_min: {type: number, exclusiveMinimum: 0, default: 3, description: "H >> R, as Eq. 17 assumes."}
      R_over_lambda_min: {type: number, exclusiveMinimum: 0, default: 1, description: "R >> lambda, as Eq. 11 assumes."}
