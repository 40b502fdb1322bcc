# Cassie crouched: base 0.95 m, CoM over the sole centre (session 34 experiment)
base: cassie
default_q: [0.0, 0.0, 1.1249, -1.8964, -1.5224, 0.0, 0.0, 1.1249, -1.8964, -1.5224]
init_height: 0.9530
