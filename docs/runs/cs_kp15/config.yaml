# session 32: cs_lkc settings from the shipped policy on Cassie with kp x1.5; sigma cap scaled by 1/1.5
base: /work/main/config/train_cassie.yaml
robot: docs/runs/cs_kp15/cassie_kp15x.yaml
run_dir: runs/cs_kp15
num_threads: 1
seed: 4
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  log_std_max: -4.4
