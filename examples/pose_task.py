"""TIAGo's shipped scene with the gripper's orientation as a task too (8 task rows), on the compiled engine."""

import warnings

import numpy as np

from mobman_pin import run_scenario
from mobman_pin.control.tasks import BasePoint, FrameOrientation, FramePosition
from mobman_pin.scenario import load_scenario, shipped_scenario

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # TIAGo's URDF has links of unphysical inertia (an InertiaWarning)
    sc = load_scenario(shipped_scenario("tiago"))
    run = run_scenario(sc.replace(tasks=(FramePosition(), FrameOrientation(), BasePoint())))  # the goal configuration's pose
print(run.result.message, "on the", run.engine_name, "engine")
e = run.controller.tasks.error(run.result.X[-1], run.X_d)  # log(R R_d^T) on the orientation rows [rad]
print(f"gripper orientation error: {np.linalg.norm(e[3:6]):.1e} rad")
