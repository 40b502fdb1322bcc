# session 37: control of cs_x4e16: the same larger trust region (trust_region_eps 0.016)
# without explorers (cs_u1k's settings otherwise)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_x0e16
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
  trust_region_eps: 0.016
