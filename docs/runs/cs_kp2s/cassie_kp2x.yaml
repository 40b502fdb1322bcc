# Cassie with its PD stiffness x2 (session 32 experiment)
base: ../../../config/robots/cassie.yaml
kp: [5000, 5000, 2816, 3072, 5000, 5000, 5000, 2816, 3072, 5000]
