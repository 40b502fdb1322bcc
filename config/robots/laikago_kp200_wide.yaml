# Laikago at PD stiffness 200 (config/robots/laikago_kp200.yaml) standing with its feet
# 0.2 rad further out (hip ab/ad), a second documented deviation from the paper's robot.
#
# Why: with the feet under the hips Laikago's support is narrow for its height (feet at
# y ≈ ±0.12 m, base 0.44 m up: it tips over sideways past ≈ 15° of roll), and it rolls over
# under small joint-target noise: with the 5 cm reference foot lift, σ = 0.02 of exploration
# noise made 7 of 8 robots fall in 10 s (bench/probe_gait.py). With the hips at ±0.2 rad the
# same probe keeps all 8 up at σ = 0.03, so SDAC can explore with a σ like Mini-Cheetah's
# instead of e^-5 (session-7 record, docs/sessions/2026-12-14-session7.md).
base: laikago_kp200
# standing pose q_ref, rad: hip ab/ad 0.2 rad outwards (positive moves a foot to +y, i.e.
# left, on every leg: − on the right legs FR, RR, + on the left legs FL, RL)
default_q: [-0.2, -0.6, 1.2,  0.2, -0.6, 1.2,  -0.2, -0.6, 1.2,  0.2, -0.6, 1.2]
