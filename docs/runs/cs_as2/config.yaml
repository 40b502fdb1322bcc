# session 24: from the shipped policy (--init-policy): stride g = 0.6 + harness k_p 400,
# k_d 40 removed over 240 k steps (probe: -0.38 / +0.43 m/s at -1 / +1, 0 falls with it;
# 12 of 12 fall at +-1 without it)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as2
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  log_std_max: -4.5
task:
  stride_gain: 0.6
  assist_gains: [400.0, 40.0]
  assist_anneal_steps: 240000
