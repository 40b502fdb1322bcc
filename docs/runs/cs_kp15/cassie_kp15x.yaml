# Cassie with its PD stiffness x1.5 (session 32 experiment)
base: ../../../config/robots/cassie.yaml
kp: [3750.0, 3750.0, 2112.0, 2304.0, 3750.0, 3750.0, 3750.0, 2112.0, 2304.0, 3750.0]
