# Cassie with its PD stiffness x3 (session 33 experiment)
base: ../../../config/robots/cassie.yaml
kp: [7500, 7500, 4224, 4608, 7500, 7500, 7500, 4224, 4608, 7500]
