# SDAC hyperparameter presets (sdac_ros/agent/config.py:SDACConfig documents every field).
# A preset named like a built-in ('paper', 'fast') starts from that built-in; `inherit:`
# names another preset. sdac-train / train_node read this file (TrainConfig.preset) and
# apply TrainConfig.sdac overrides on top.
presets:
  # supplement Table 4 + public-code defaults: 512-wide networks, 20 critic epochs,
  # batch 10,000 (latest 1000 steps + replay segments), update every 1000 env steps,
  # trust region ε = 0.001, λ = 0.97, M = 25 / M' = 50 atoms, α = 1, β = 0.001
  paper: {}

  # Same method (distributional critics, TD(λ) targets, Q-surrogates, trust region with
  # gradient integration, every constraint), less arithmetic per environment step:
  # 256-wide networks, 5 critic epochs on a 4,000-sample batch every 2,000 env steps
  # (10 critic sample-passes per env step instead of 200), one torch thread (the fleet
  # and torch share 2 cores; oversubscribed BLAS threads were 2x slower here), and a small
  # initial policy std (σ = e^-3 before tanh): with a_f·(upper − lower) joint offsets,
  # σ = 1 exploration makes every robot fall and the trust region then needs hundreds of
  # recovery steps just to shrink σ. The Fisher on a 10 % subsample makes the step
  # direction noisier (session 8), at a seventh of the cost.
  fast:
    actor_hidden: [256, 256]
    critic_hidden: [256, 256]
    critic_epochs: 5
    batch_size: 4000
    latest_steps: 2000
    segment_length: 100
    update_every: 2000
    init_log_std: -3.0
    torch_threads: 1
    fisher_subsample: 0.1   # Fisher-vector products on 10 % of the batch (paper: all)
