# Cassie crouched: base 0.98 m, CoM over the sole centre (session 34 experiment)
base: cassie
default_q: [0.0, 0.0, 0.8362, -1.5903, -1.5397, 0.0, 0.0, 0.8362, -1.5903, -1.5397]
init_height: 0.9830
