# session 39: cs_u1kn (shipped-policy fine-tune, layer-normed critics) with the simulated step
# check under twice the policy's noise (step_check_robots 48 x 250 steps, step_check_noise 2)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_scs
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
step_check_robots: 48
step_check_steps: 250
step_check_noise: 2.0
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
