# session 38: cs_ex4d (explorers left out of the policy step) with layer-normed critics
# 4 of the 16 training robots acting with sigma x e (explorer_log_std_offset 1.0)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_ex4dn
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
explorers: 4
explorer_log_std_offset: 1.0
explorer_states: drop
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
