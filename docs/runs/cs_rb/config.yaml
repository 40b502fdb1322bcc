# session 40: cs_u1kn (shipped-policy fine-tune, layer-normed critics) with rollback_unsafe:
# an evaluation every round (8000 steps) on the evaluation seed and the three confirm seeds;
# one that falls or breaks a limit puts the last safe actor back
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rb
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
eval_every: 8000
rollback_unsafe: true
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
