# session 32: cs_lkc settings from the shipped policy, a share of the training episodes on backward commands
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_fb50
num_threads: 1
seed: 3
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
task:
  command_focus_fraction: 0.50
  command_focus_ranges: {vx: [-1.0, -0.4]}
