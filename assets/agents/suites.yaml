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
