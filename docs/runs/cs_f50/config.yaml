# session 33: cs_lkc (shipped policy, Laikago's critic settings, fresh critics) with a faster
# action filter, beta 0.5; sigma scaled by 0.655 to the same filtered noise as the recipe
# (std of a_f = beta*sigma/sqrt(1-(1-beta)^2): 0.378 sigma at beta 0.25, 0.577 sigma at 0.5)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_f50
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  init_log_std: -4.92
  log_std_max: -4.42
task:
  action_filter: 0.5
