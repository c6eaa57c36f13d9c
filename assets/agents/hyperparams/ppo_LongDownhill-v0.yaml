# PPO on truckgym/LongDownhill-v0: the seed paper's road with a randomised descent (2-10 %), roughness (A-C) and surface (dry, wet).
# The section named by the env id is in the RL Baselines3 Zoo format (n_envs, n_timesteps,
# policy, normalize, env_kwargs, then PPO's constructor arguments), so this file also works as
# `python -m rl_zoo3.train --algo ppo --env truckgym/LongDownhill-v0 --gym-packages truckgym --conf-file
# <this file>`. The `truckgym` section is read by `truckgym train` only. docs/agents.md.
truckgym/LongDownhill-v0:
  n_envs: 2                            # SubprocVecEnv workers (2-core machine)
  n_timesteps: 80000                   # [agent steps] x action_repeat 10 = 800k env steps, 22 h of driving
  policy: MlpPolicy
  # observations span 1e-3 (grades) to 1e4 (distance to go): normalise them; the returns too
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs:
    action_mode: target_speed          # the speed-limit policy: 1-D action, 10-110 km/h
    slope_range: [0.02, 0.10]          # [-] descent grade, drawn per episode
    roughness_classes: [A, B, C]       # ISO 8608, drawn per episode
    adhesion_choices: [dry_asphalt, wet_asphalt]
  # each target speed is held for 10 env steps (1 s): the cruise controller ramps at 0.5 m/s^2,
  # so 0.1 s actions move the speed too little for the learner to see (agents/wrappers.py)
  env_wrapper:
    - truckgym.agents.wrappers.ActionRepeat: {repeat: 10}
  # per env: 1024 agent steps per update, about four episodes of different roads; with 128
  # (one episode per update) each update chased the road class it had just seen
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.99                          # per 1 s agent step: a 100 s horizon
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_3.0e-4            # linear decay to 0 (zoo syntax)
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -0.5                 # exploration std 0.6 in action units (30 km/h), held 1 s
truckgym:
  eval_freq: 10000                     # [agent steps] between seeded evaluations
  eval_episodes: 5
  checkpoint_freq: 10000               # [agent steps]
  torch_threads: 1                     # the env workers want the cores
