# The reference PPO policy's training run (truckgym train; docs/agents.md), in two parts:
#   truckgym train --algo ppo --env truckgym/LongDownhill-v0 --seed 0 --out out/ref
#     (the packaged ppo_LongDownhill-v0.yaml: 80,896 agent steps = 808,960 env steps in 1678 s,
#     482 env steps/s, 2 SubprocVecEnv workers)
#   truckgym train --algo ppo --env truckgym/LongDownhill-v0 --seed 0 --out out/ref --resume --timesteps 140000
#     (from the 80,000-step checkpoint: the `result` below is this part's)
# Together: 140,416 agent steps = 1,404,160 env steps (39 h of driving) in 2796 s of training.
algo: ppo
env: truckgym/LongDownhill-v0
timesteps: 140000
seed: 0
n_envs: 2
policy: MlpPolicy
hyperparams:
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_3.0e-4
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
env_kwargs:
  action_mode: target_speed
  slope_range:
  - 0.02
  - 0.1
  roughness_classes:
  - A
  - B
  - C
  adhesion_choices:
  - dry_asphalt
  - wet_asphalt
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
eval_freq: 10000
eval_episodes: 5
checkpoint_freq: 10000
vec_env: subproc
torch_threads: 1
action_repeat: 10
source: truckgym.assets/agents/hyperparams/ppo_LongDownhill-v0.yaml
versions:
  truckgym: 0.1.0
  stable_baselines3: 2.9.2
  gymnasium: 1.4.0
  torch: 2.13.0+cpu
  python: 3.11.7
result:
  model: model.zip
  vecnormalize: vecnormalize.pkl
  timesteps: 140416
  env_steps: 1404160
  wall_time_s: 1117.7235254070001
  steps_per_s: 54.05272290211529
  env_steps_per_s: 540.527229021153
  episodes: 227
  last_eval_mean_return: 124.85359779999999
  last_eval_metrics:
    a_v: 0.3648210524120258
    a_w_z: 0.360021229048638
    completed: 1.0
    distance: 3678.4886017660783
    failed: 0.0
    max_brake_temperature: 22.031946367269047
    max_ltr: 0.254503926690279
    max_ltr_axle: 0.254503926690279
    max_sideslip_deg: 0.5598466864536805
    max_speed_kmh: 110.56559085241744
    mean_downhill_speed_kmh: 100.08504054615707
    mean_speed_kmh: 88.75082065469192
    truncated: 0.0
