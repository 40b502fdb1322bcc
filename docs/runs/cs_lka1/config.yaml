# session 31: cs_lkc settings with the paper risk level alpha = 1 (reward steps back), from the session-30 shipped policy
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lka1
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  risk_level: 1.0
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
