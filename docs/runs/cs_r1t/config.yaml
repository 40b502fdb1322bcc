# session 27: cs_r1sh (alpha = 1 from the shipped policy) with 2.5x tighter training limits for
# tilt and CoM height: at alpha = 1 the constraint lets the stochastic fleet fall in ~5 % of its
# episodes at the limit, which the evaluation (fall rate 0) does not
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_r1t
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 1.0
  cost_limits: [0.01, 0.01, 0.4]
