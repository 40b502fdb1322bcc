# branch of cs_pla at its 168 k best checkpoint with the sigma cap lowered to e^-4.5
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_plb
num_threads: 1
seed: 0
sdac:
  log_std_max: -4.5
task:
  foot_lift_height: 0.02
  placement_gains: [-1.0, 0.3, 1.0]
