# PPO on truckgym/LongDownhill-v1: one policy over the long-downgrade training distribution
# (three vehicles, payloads, grades, height differences, surfaces, road classes, the emergency
# stop at the bottom on part of the episodes), drawn per episode from the env's np_random.
# The section named by the env id is in the RL Baselines3 Zoo format (n_envs, n_timesteps,
# policy, normalize, env_kwargs, then PPO's constructor arguments), so this file also works as
# `python -m rl_zoo3.train --algo ppo --env truckgym/LongDownhill-v1 --gym-packages truckgym --conf-file
# <this file>`. The `truckgym` section is read by `truckgym train` only. docs/agents.md.
# Budget, measured on this 2-core machine: about 190 env steps/s per process over the three
# vehicles (the tractor-semitrailer's step costs 1.55x the rigid's), so 200k agent steps (2M
# env steps) take about 2.9 h per seed with two seeds side by side (`--seeds 0 1 --jobs 2`),
# about 2 h for one seed with 2 workers, plus 8 evaluations of 4 episodes. More than one
# session: checkpoints every 25k agent steps (~20-30 min), and `--resume` continues.
truckgym/LongDownhill-v1:
  n_envs: 2                            # SubprocVecEnv workers (2-core machine)
  n_timesteps: 200000                  # [agent steps] x action_repeat 10 = 2M env steps (56 h of driving)
  policy: MlpPolicy
  # observations span 1e-3 (grades) to 1e4 (distances): normalise them; the returns too
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs:
    action_mode: descent               # target speed, endurance-brake lever, gear request (the -v1 default)
    observation: descent               # 43 features: the vehicle, the remaining descent, the fade (the -v1 default)
    # one policy for every vehicle: the vehicle features of the observation tell them apart
    vehicle_choices: [rigid_6x4_exhaust, rigid_6x4_retarder, tractor_semitrailer_6axle]
    payload_range: [0.5, 1.3]          # [-] fraction of the rated payload, drawn per episode
    slope_range: [0.03, 0.10]          # [-] descent grade, drawn per episode
    height_difference_range: [150, 600]  # [m] the descent's drop, drawn per episode: 1.5-20 km of descent
    adhesion_choices: [dry_asphalt, wet_asphalt]
    roughness_classes: [A, B, C]       # ISO 8608, drawn per episode
    # [-] the share of episodes ending with the emergency stop one JTG truck stopping sight
    # distance before the bottom (ABS off, as in the long_downgrade suites): enough for the
    # policy to learn to arrive with brakes that can still stop, the rest reach the end
    emergency_stop_probability: 0.3
    # [env steps] the longest road, 1720 m + 600 m / 3 % = 21.7 km, at the registered limit's
    # 22 km/h mean (1.6 steps per metre at 10 Hz), as the long_downgrade_train suite sets it
    max_episode_steps: 35000
  # each action is held for 10 env steps (1 s): the cruise controller ramps at 0.5 m/s^2 and
  # shifts are 2 s apart, so 0.1 s actions move the state too little for the learner to see
  env_wrapper:
    - truckgym.agents.wrappers.ActionRepeat: {repeat: 10}
  # per env: 1024 agent steps per update (2048 for both), about four mean episodes (6.5 km of
  # descent, ~500 agent steps) so that an update sees several vehicles and grades
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.995                         # per 1 s agent step: a 200 s horizon, drums heat over minutes
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_3.0e-4            # linear decay to 0 (zoo syntax)
  policy_kwargs:
    net_arch: [128, 128]               # three vehicles and their payloads in one policy
    log_std_init: -0.5                 # exploration std 0.6 in action units (30 km/h; about one gear band), held 1 s
truckgym:
  eval_freq: 25000                     # [agent steps] between seeded evaluations (~10 min)
  eval_episodes: 4                     # long episodes (mean ~500, up to 3500 agent steps): ~1.5 min each
  checkpoint_freq: 25000               # [agent steps]
  torch_threads: 1                     # the env workers want the cores
