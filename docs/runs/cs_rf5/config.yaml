# session 29: trust-region offsets capped at half the reach (sdac.reach_fraction 0.5) so a
# violated tilt constraint still leaves room for J; from the shipped policy, fresh critics
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rf5
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  reach_fraction: 0.5
