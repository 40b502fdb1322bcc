# session 28: a command-driven stride in the reference without any harness, gain raised in
# stages (this run: 0.1, with the paper's risk level alpha = 1 so that reward steps can use the stride) from the shipped policy with fresh critics; 64 robots
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_sg1r1
num_threads: 1
num_envs: 64
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  risk_level: 1.0
task:
  stride_gain: 0.1
