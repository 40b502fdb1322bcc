# session 27: an intermediate risk level, alpha = 0.75, from the shipped policy: alpha = 0.5 (the
# recipe) leaves Cassie runs with ~90 % recovery steps after 100 k, alpha = 1 gives the reward
# steps back and the fleet falls within 150 k
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_r75
num_threads: 1
seed: 0
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 0.75
