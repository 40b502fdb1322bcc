# session 40: cs_rb (cs_u1kn + rollback_unsafe, an evaluation every round) with rollback_margin 0.01:
# a safe actor more than 0.01 m/s above the best kept one (mean RMS v_x over the four seeds)
# rolls back too, so the actor stays near the best while the critics learn
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_rbw
num_threads: 1
seed: 0
init_policy: policies/cassie.safetensors
critic_warmup_updates: 16
eval_every: 8000
rollback_unsafe: true
rollback_margin: 0.01
sdac:
  actor_hidden: [512, 512]
  critic_hidden: [512, 512]
  critic_epochs: 20
  latest_steps: 3000
  policy_frozen: drop
  critic_layer_norm: true
