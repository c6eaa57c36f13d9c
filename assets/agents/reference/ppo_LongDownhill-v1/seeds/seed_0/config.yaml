algo: ppo
env: truckgym/LongDownhill-v1
timesteps: 200000
seed: 0
n_envs: 2
policy: MlpPolicy
hyperparams:
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_3.0e-4
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -0.5
env_kwargs:
  action_mode: descent
  observation: descent
  vehicle_choices:
  - rigid_6x4_exhaust
  - rigid_6x4_retarder
  - tractor_semitrailer_6axle
  payload_range:
  - 0.5
  - 1.3
  slope_range:
  - 0.03
  - 0.1
  height_difference_range:
  - 150
  - 600
  adhesion_choices:
  - dry_asphalt
  - wet_asphalt
  roughness_classes:
  - A
  - B
  - C
  emergency_stop_probability: 0.3
  max_episode_steps: 35000
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
eval_freq: 25000
eval_episodes: 4
checkpoint_freq: 10240
vec_env: dummy
torch_threads: 1
action_repeat: 10
source: truckgym.assets/agents/hyperparams/ppo_LongDownhill-v1.yaml
versions:
  truckgym: 0.1.0
  stable_baselines3: 2.9.2
  gymnasium: 1.4.0
  torch: 2.13.0+cpu
  python: 3.11.7
registered_kwargs:
  action_mode: descent
  observation: descent
  vehicle: rigid_6x4_exhaust
  reward_weights:
    brake_limit: 50.0
    brake: 20.0
result:
  model: /work/runs/ppo_v1/seed_0/model.zip
  vecnormalize: /work/runs/ppo_v1/seed_0/vecnormalize.pkl
  timesteps: 200704
  env_steps: 2007040
  wall_time_s: 2831.7633433729934
  steps_per_s: 9.401915616397309
  env_steps_per_s: 94.01915616397308
  episodes: 26
  last_eval_mean_return: 19.147295
  last_eval_metrics:
    a_v: 0.48937889739453005
    a_w_z: 0.4727311237542439
    completed: 0.5
    distance: 8947.034038919695
    failed: 0.0
    max_brake_temperature: 203.0935689518424
    max_ltr: 0.33580686421067374
    max_ltr_axle: 0.33580686421067374
    max_sideslip_deg: 0.8158157238037426
    max_speed_kmh: 73.02701860499558
    mean_downhill_speed_kmh: 40.93237788337739
    mean_speed_kmh: 41.551738626098334
    truncated: 0.0
