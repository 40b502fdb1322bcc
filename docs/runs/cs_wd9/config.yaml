# session 26: cs_wd4 at 464 k (feasible under the capped wall: tilt 0.009-0.018, evaluations
# 0.462 without a fall, improving ~0.005 per 24 k) with a 3x larger trust region for the
# policy step (trust_region_eps 0.006): do feasible reward steps then go faster?
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd9
init_from: runs/snap_wd4
num_threads: 1
seed: 0
critic_warmup_updates: 0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
  trust_region_eps: 0.006
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  assist_torque_max: 600.0
