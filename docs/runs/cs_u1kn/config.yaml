# session 38: cs_u1k (the shipped-policy fine-tune recipe, no explorers) with layer-normed critics
# (sdac.critic_layer_norm; fresh critics, 16 warm-up critic updates)
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_u1kn
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
