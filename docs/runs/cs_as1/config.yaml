# session 24: the Cassie recipe + command-driven stride g = 1 + a training harness on the base
# (task.assist_gains, k_p 800 N m/rad, k_d 80 N m s/rad) removed linearly over 400 k steps;
# from scratch. Probe: the shipped policy with g = 1 walks -0.59 / +0.57 m/s at -1 / +1 with
# this harness (0 falls), and falls without it.
base: /work/main/config/train_cassie.yaml
run_dir: runs/cs_as1
num_threads: 1
seed: 0
task:
  stride_gain: 1.0
  assist_gains: [800.0, 80.0]
  assist_anneal_steps: 400000
