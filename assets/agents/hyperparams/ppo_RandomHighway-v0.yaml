# PPO on truckgym/RandomHighway-v0: a new JTG-conforming highway every episode, roughness A-C, dry or wet.
# The section named by the env id is in the RL Baselines3 Zoo format (n_envs, n_timesteps,
# policy, normalize, env_kwargs, then PPO's constructor arguments), so this file also works as
# `python -m rl_zoo3.train --algo ppo --env truckgym/RandomHighway-v0 --gym-packages truckgym --conf-file
# <this file>`. The `truckgym` section is read by `truckgym train` only. docs/agents.md.
truckgym/RandomHighway-v0:
  n_envs: 2                            # SubprocVecEnv workers (2-core machine)
  n_timesteps: 500000                  # [env steps] 14 h of driving at 10 Hz (the reference policy)
  policy: MlpPolicy
  # observations span 1e-3 (grades) to 1e4 (distance to go): normalise them; the returns too
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs:
    action_mode: target_speed          # the speed-limit policy: 1-D action, 10-110 km/h
    roughness_classes: [A, B, C]       # ISO 8608, drawn per episode
    adhesion_choices: [dry_asphalt, wet_asphalt]
  n_steps: 1024                        # per env: 2048 samples per update
  batch_size: 128
  n_epochs: 10
  gamma: 0.995                         # 20 s horizon at 10 Hz: sees the curve and grade preview through
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_3.0e-4            # linear decay to 0 (zoo syntax)
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.0                 # exploration std 0.37 in action units (18 km/h)
truckgym:
  eval_freq: 100000                    # [env steps] between seeded evaluations
  eval_episodes: 5
  checkpoint_freq: 100000              # [env steps]
  torch_threads: 1                     # the env workers want the cores
