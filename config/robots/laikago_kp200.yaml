# Laikago with PD stiffness 200 N m/rad instead of the public code's 100 (a variant of
# laikago.yaml: every other field, and the MJCF model, are Laikago's; the model's position
# actuators take this kp when it is compiled, see sim_bridge/robot.py).
#
# Why: at kp 100 the robot sags under its 22 kg and falls under small exploration noise or a
# reference foot lift (bench/probe_gait.py; session-4 record), so SDAC's first updates are
# all recovery steps and the robot never learns to step. At kp 200 it trots in place on the
# 5 cm reference lift within every limit. This is a deviation from the paper's setup and is
# named as one in the policy card.
base: laikago.yaml
# PD stiffness, N m/rad (written into the model's position actuators)
kp: [200, 200, 200,  200, 200, 200,  200, 200, 200,  200, 200, 200]
