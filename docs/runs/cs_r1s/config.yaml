# session 27: cs_r1sh (alpha = 1 from the shipped policy) with the exploration noise lowered as
# the gait speeds up (a log-std cap schedule, as in the Laikago recipe): cs_r1sh's fleet began
# to fall at 96-144 k under sigma ~ e^-4.4
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_r1s
num_threads: 1
seed: 0
critic_warmup_updates: 16
log_std_max_schedule: {72000: -4.75, 120000: -5.0}
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 1.0
  log_std_max: -4.5
