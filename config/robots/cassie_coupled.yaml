# Cassie with the coupled-tarsus leg (sim_bridge/models/cassie_coupled.xml): the passive
# tarsus follows the knee through a joint equality (the push-rod four-bar), so it keeps its
# orientation relative to the thigh as on the robot, where cassie.xml welds it to the shin.
# Every other field, the actuators and the standing pose are cassie.yaml's (the two models
# agree in the standing pose). The tarsus is not actuated: actions and observations are
# cassie's 10 joints.
base: cassie.yaml
model: cassie_coupled.xml
