algo: ppo
env: truckgym/LongDownhill-v0
timesteps: 500000
seed: 0
n_envs: 2
policy: MlpPolicy
hyperparams:
  n_steps: 1024
  batch_size: 128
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
    - 64
    - 64
    log_std_init: -1.0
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
eval_freq: 100000
eval_episodes: 5
checkpoint_freq: 100000
vec_env: subproc
torch_threads: 1
source: truckgym.assets/agents/hyperparams/ppo_LongDownhill-v0.yaml
versions:
  truckgym: 0.1.0
  stable_baselines3: 2.9.2
  gymnasium: 1.4.0
  torch: 2.13.0+cpu
  python: 3.11.7
result:
  model: /tmp/ref_ppo/model.zip
  vecnormalize: /tmp/ref_ppo/vecnormalize.pkl
  timesteps: 501760
  wall_time_s: 2023.265520248
  steps_per_s: 247.99513211617287
  episodes: 214
  last_eval_mean_return: 158.0119996
  last_eval_metrics:
    a_v: 0.2781029251320073
    a_w_z: 0.25680954423915503
    completed: 1.0
    distance: 3678.111763707181
    failed: 0.0
    max_brake_temperature: 30.276999467623455
    max_ltr: 0.1835073667295017
    max_ltr_axle: 0.1835073667295017
    max_sideslip_deg: 0.4584246812058189
    max_speed_kmh: 91.34447251244214
    mean_downhill_speed_kmh: 58.89973629458088
    mean_speed_kmh: 52.965096871068454
    truncated: 0.0
