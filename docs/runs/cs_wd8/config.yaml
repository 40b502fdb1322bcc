# session 26: cs_wd4's 384 k policy (feasible under the wall, evaluations 0.471 without a fall)
# with fresh critics, the wall capped at 300 N m (task.assist_torque_max, after cs_wd4's
# harness blow-up at 384 k) and σ e^-3: do trust-region steps on the reward make it faster?
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_wd8
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
task:
  assist_gains: [800.0, 80.0]
  assist_deadband_deg: 6.0
  assist_torque_max: 300.0
