"""Sixteen runs of the paper scenario at once, over every core, with the gains varied (the compiled engine)."""

import numpy as np

from mobman_pin.engine import simulate_batch
from mobman_pin.pipeline import build_controller
from mobman_pin.scenario import build_robot, paper_scenario

sc = paper_scenario()
controller = build_controller(build_robot(sc), sc)
kp = np.linspace(1.0, 4.0, 16)  # [1/s^2], and kv = kp [1/s]
batch = simulate_batch(controller, np.tile(sc.q_start, (16, 1)), duration=30.0, dt=sc.dt, kp=kp, kv=kp)
print(batch.status.count("converged"), "of 16 converged in", round(batch.wall_time, 1), "s")
