# session 39: cs_ex4dn (explorers left out of the policy step, layer-normed critics) with the
# 4 explorers at the policy's own sigma, their mean pushed 0.03 along the reward critics' ascent
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_exp
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
explorers: 4
explorer_log_std_offset: 0.0
explorer_push: 0.03
explorer_states: drop
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
