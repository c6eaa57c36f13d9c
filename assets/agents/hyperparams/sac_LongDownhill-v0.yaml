# SAC on truckgym/LongDownhill-v0: the seed paper's road with a randomised descent (2-10 %), roughness (A-C) and surface (dry, wet).
# RL Baselines3 Zoo format in the env id's section (also a `rl_zoo3.train --conf-file`); the
# `truckgym` section is read by `truckgym train` only. docs/agents.md.
truckgym/LongDownhill-v0:
  n_envs: 2
  n_timesteps: 300000                  # [env steps] off-policy: fewer samples, slower updates
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    action_mode: target_speed          # the speed-limit policy: 1-D action, 10-110 km/h
    slope_range: [0.02, 0.10]          # [-] descent grade, drawn per episode
    roughness_classes: [A, B, C]       # ISO 8608, drawn per episode
    adhesion_choices: [dry_asphalt, wet_asphalt]
  learning_rate: 3.0e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.995
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [256, 256]
truckgym:
  eval_freq: 50000
  eval_episodes: 5
  checkpoint_freq: 50000
  torch_threads: 1
