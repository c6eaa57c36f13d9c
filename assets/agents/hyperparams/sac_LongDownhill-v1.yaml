# SAC on truckgym/LongDownhill-v1: one policy over the long-downgrade training distribution
# (the same env_kwargs as ppo_LongDownhill-v1.yaml, so that the two are compared on one task).
# RL Baselines3 Zoo format in the env id's section (also a `rl_zoo3.train --conf-file`); the
# `truckgym` section is read by `truckgym train` only. docs/agents.md.
# Budget: about 190 env steps/s per process over the three vehicles (measured with PPO on this
# 2-core machine); one gradient step per vector step (2 agent steps, 20 env steps) adds about
# 10 %: 150k agent steps (1.5M env steps) take about 2.4 h per seed with two seeds side by
# side, about 1.6 h for one seed with 2 workers. Checkpoints (with the replay buffer) every
# 20k agent steps; `--resume` continues.
truckgym/LongDownhill-v1:
  n_envs: 2                            # SubprocVecEnv workers (2-core machine)
  n_timesteps: 150000                  # [agent steps] x action_repeat 10 = 1.5M env steps
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}  # SAC's entropy tuning wants the raw reward scale
  env_kwargs:
    action_mode: descent               # target speed, endurance-brake lever, gear request (the -v1 default)
    observation: descent               # 43 features: the vehicle, the remaining descent, the fade (the -v1 default)
    vehicle_choices: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
    payload_range: [0.5, 1.3]          # [-] fraction of the rated payload, drawn per episode
    slope_range: [0.03, 0.10]          # [-] descent grade, drawn per episode
    height_difference_range: [150, 600]  # [m] the descent's drop, drawn per episode: 1.5-20 km of descent
    adhesion_choices: [dry_asphalt, wet_asphalt]
    roughness_classes: [A, B, C]       # ISO 8608, drawn per episode
    emergency_stop_probability: 0.3    # [-] share of episodes with the stop before the bottom
    max_episode_steps: 35000           # [env steps] 21.7 km (600 m at 3 %) at 22 km/h, as the suites
  # 1 s decisions as PPO's: the cruise ramps at 0.5 m/s^2, shifts are 2 s apart, and the
  # episodes (up to 3500 agent steps) fit the replay buffer many times over
  env_wrapper:
    - truckgym.agents.wrappers.ActionRepeat: {repeat: 10}
  learning_rate: 3.0e-4
  buffer_size: 150000                  # [agent steps] the whole run
  batch_size: 256
  learning_starts: 5000                # [agent steps] about ten episodes of random actions first
  gamma: 0.995                         # per 1 s agent step: a 200 s horizon, drums heat over minutes
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [256, 256]
truckgym:
  eval_freq: 20000                     # [agent steps] between seeded evaluations (~10 min)
  eval_episodes: 4
  checkpoint_freq: 20000               # [agent steps]
  torch_threads: 1
