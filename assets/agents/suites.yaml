# Scenario suites of `truckgym benchmark` (truckgym.agents.benchmark). docs/agents.md.
# A suite is a list of groups; a group is one env id, its fixed `kwargs` (env arguments,
# docs/envs.md, plus gymnasium.make's max_episode_steps) and a `grid` whose full factorial
# product gives one scenario per combination. Scenario k (in order) is reset with seed
# `seed + k`, so every controller drives exactly the same episodes (road, roughness profile,
# initial speed). The controllers' action_mode is added by the benchmark.

standard:
  seed: 1000
  groups:
    # the seed paper's road: 2000 m descents of 2-10 %, ISO 8608 classes A-C, dry and wet
    - env: truckgym/LongDownhill-v0
      grid:
        slope: [0.02, 0.04, 0.06, 0.08, 0.10]
        roughness_class: [A, B, C]
        adhesion: [dry_asphalt, wet_asphalt]
    # random JTG-conforming highways (5 km, grades up to 5 %), a new one per seed
    - env: truckgym/RandomHighway-v0
      grid:
        roughness_class: [A, B, C]
        adhesion: [dry_asphalt, wet_asphalt]

# two short scenarios (10 s of driving each) for tests and a quick look
quick:
  seed: 0
  groups:
    - env: truckgym/LongDownhill-v0
      kwargs: {max_episode_steps: 100}
      grid:
        slope: [0.06]
        roughness_class: [B]
        adhesion: [dry_asphalt]
    - env: truckgym/RandomHighway-v0
      kwargs: {max_episode_steps: 100}
      grid:
        roughness_class: [C]
        adhesion: [wet_asphalt]

# Long downgrades: the training distribution and the held-out evaluation suite of the
# descent agents (docs/envs.md "Versions"). LongDownhill-v1: the `descent` action and
# observation; the paper road with a descent of `height_difference / slope` (1720 m of road
# besides it). Vehicles: the three presets; payloads 0.5-1.3 of the rated payload; grades
# 3-10 %; height differences 150-600 m; dry and wet asphalt; ISO 8608 classes A-C; part of the
# groups end with the emergency stop one JTG stopping sight distance before the bottom.
# max_episode_steps: 1.6 steps per metre of the group's longest road (the registered limit's
# 22 km/h mean at 10 Hz), rounded up. The held-out suite has other seeds and no combination
# (vehicle, payload, slope, height difference, surface, class, stop) of the training suite.
long_downgrade_train:
  seed: 15000
  groups:
    # the physics grid: vehicle x payload x grade x height difference (81 scenarios)
    - env: truckgym/LongDownhill-v1
      kwargs: {adhesion: dry_asphalt, roughness_class: B, max_episode_steps: 35000}
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        payload: [0.5, 1.0, 1.3]
        slope: [0.03, 0.06, 0.10]
        height_difference: [150, 300, 600]
    # the surface: adhesion x roughness class at rated payload (24)
    - env: truckgym/LongDownhill-v1
      kwargs: {payload: 1.0, height_difference: 300, max_episode_steps: 15000}
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        slope: [0.04, 0.08]
        adhesion: [dry_asphalt, wet_asphalt]
        roughness_class: [A, C]
    # the emergency stop at the bottom (24)
    - env: truckgym/LongDownhill-v1
      kwargs:
        emergency_stop_at: bottom
        height_difference: 300
        roughness_class: B
        max_episode_steps: 12500
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        payload: [0.5, 1.3]
        slope: [0.05, 0.09]
        adhesion: [dry_asphalt, wet_asphalt]

long_downgrade_heldout:
  seed: 25000
  groups:
    # payloads, grades and height differences between the training ones (36)
    - env: truckgym/LongDownhill-v1
      kwargs: {adhesion: dry_asphalt, roughness_class: B, max_episode_steps: 19000}
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        payload: [0.7, 1.15]
        slope: [0.045, 0.075, 0.09]
        height_difference: [200, 450]
    # wet asphalt on every class (18)
    - env: truckgym/LongDownhill-v1
      kwargs: {payload: 0.9, height_difference: 250, adhesion: wet_asphalt, max_episode_steps: 14500}
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        slope: [0.035, 0.07]
        roughness_class: [A, B, C]
    # the emergency stop at the bottom, on a class-C road (24)
    - env: truckgym/LongDownhill-v1
      kwargs:
        emergency_stop_at: bottom
        height_difference: 400
        roughness_class: C
        max_episode_steps: 13500
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        payload: [0.8, 1.2]
        slope: [0.06, 0.10]
        adhesion: [dry_asphalt, wet_asphalt]

# Choosing the seed to ship (`truckgym publish-reference`): episodes of the training
# distribution that neither the training suite nor the held-out one has (other seeds, other
# combinations), so that the held-out suite stays unseen by every choice made (15 scenarios).
long_downgrade_validation:
  seed: 35000
  groups:
    - env: truckgym/LongDownhill-v1
      kwargs: {height_difference: 350, adhesion: dry_asphalt, roughness_class: B, max_episode_steps: 17000}
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
        payload: [0.6, 1.25]
        slope: [0.04, 0.08]
    - env: truckgym/LongDownhill-v1
      kwargs:
        payload: 1.0
        slope: 0.065
        height_difference: 250
        adhesion: wet_asphalt
        roughness_class: A
        emergency_stop_at: bottom
        max_episode_steps: 9000
      grid:
        vehicle: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]

# The learnt-limits descents as benchmark episodes (docs/agents.md, "The reward is not what holds
# it back"): the exhaust-brake rigid at rated payload, 300 m of drop at 4, 7 and 10 %, class B,
# dry, the emergency stop at the bottom; for comparing a policy's return with constant speeds
# (`cruise_low:<km/h>`) on the grades where the slope table's limits differ.
descent_300m:
  seed: 45000
  groups:
    - env: truckgym/LongDownhill-v1
      kwargs:
        vehicle: rigid_6x4_exhaust
        payload: 1.0
        height_difference: 300
        adhesion: dry_asphalt
        roughness_class: B
        emergency_stop_at: bottom
        max_episode_steps: 15000
      grid:
        slope: [0.04, 0.07, 0.10]
