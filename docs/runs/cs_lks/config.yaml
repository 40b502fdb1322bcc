# session 31: cs_lkc settings with a 3x smaller trust region (eps 0.0007; train.yaml 0.002), from the session-30 shipped policy
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_lks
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
  trust_region_eps: 0.0007
