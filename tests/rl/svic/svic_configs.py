"""Settings the SVIC tests share."""

import math

from rl.svic import SVICConfig

# pole.c's boxes (rl.ase_ace): θ at 0, ±1°, ±6° of ±12°, θ̇ at ±50°/s, ẋ at ±0.5 m/s, x at ±0.8 m
POLE_C_BOXES = SVICConfig(include_cart_position=True, resolution=(6, 3, 3, 3), num_partitions=1,
                          collision_free=True, track_limit=2.4, num_actions=2, force=10.0,
                          lower=(-math.radians(12), -math.radians(150), -1.5),
                          upper=(math.radians(12), math.radians(150), 1.5),
                          angle_edges=tuple(math.radians(d) for d in (-6, -1, 0, 1, 6)))
