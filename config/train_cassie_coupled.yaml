# Training recipe for Cassie with the coupled-tarsus leg (config/robots/cassie_coupled.yaml):
# config/train_cassie.yaml with the reference retuned for this leg. Run: sdac-train --config
# config/train_cassie_coupled.yaml. Why (session 17, docs/sessions/2026-12-16-session17.md):
# - a 2 cm reference lift: on this leg the knee sags ~8 mm more under the robot's weight,
#   and the 1 cm lift never takes the feet off the ground (contact timing 0.50);
# - ankle gains [+0.15, 0.3]: the welded leg's pitch gain -0.3 topples this one (50 % of the
#   robots fell open loop at σ = 0.018); with these gains the open-loop reference stands
#   3-5x more exploration noise than train_cassie.yaml's on its own leg (falls 0.00 / 0.12 /
#   0.56 at σ 0.018 / 0.025 / 0.035, against 0.02 / 0.43 / 0.90).
# Result (run cc_a, seed 0, one thread): best 0.432-0.448 within every limit at 216-264 k
# steps, then the fleet fell more (19 % at 392 k), as every Cassie run does on the welded
# leg: not better than train_cassie.yaml (shipped 0.420), so the shipped Cassie policy
# stays on cassie.xml.
base: train_cassie.yaml
robot: cassie_coupled
run_dir: runs/cassie_coupled
task:
  foot_lift_height: 0.02
  ankle_gains: [0.15, 0.3]
