# session 29/30: Laikago's critic settings on Cassie: critics fitted 4x longer (critic_epochs 20,
# latest_steps 3000) and the policy step over live states only (policy_frozen drop); from the
# shipped policy, fresh critics
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lkc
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
