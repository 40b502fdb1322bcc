# session 31: cs_lkc settings again, from the session-30 shipped policy (cs_lkc 192 k), seed 2
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lkd
num_threads: 1
seed: 2
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
