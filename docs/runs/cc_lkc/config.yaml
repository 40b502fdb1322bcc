# session 33: the coupled-tarsus leg with cs_lkc's critic settings (512-wide, critic_epochs 20,
# latest_steps 3000, policy_frozen drop), from scratch; never tried on this leg
base: /work/main/config/train_cassie_coupled.yaml
run_dir: runs/cc_lkc
num_threads: 1
seed: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
