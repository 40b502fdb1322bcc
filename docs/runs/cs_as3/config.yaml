# session 24: the shipped policy with its log σ head raised by 1.5 (runs/cassie_ls3.safetensors;
# --init-policy) + stride g = 1 + harness k_p 800, k_d 80 removed over 240 k steps, σ cap
# e^-3 lowered to e^-4.5 as the harness goes (probe: with the harness, the shipped policy +
# g = 1 walks -0.46 / +0.50 m/s at -1 / +1 under σ = e^-3, none of 30 fall; without, all fall)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as3
num_threads: 1
seed: 0
critic_warmup_updates: 16
log_std_max_schedule: {120000: -3.5, 180000: -4.0, 240000: -4.5}
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  init_log_std: -3.0
  log_std_max: -3.0
task:
  stride_gain: 1.0
  assist_gains: [800.0, 80.0]
  assist_anneal_steps: 240000
