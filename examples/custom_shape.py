"""An obstacle shape of your own: a wedge (a ramp), registered once, then used by name in a scenario."""

import numpy as np

from mobman_pin import Polytope, register_shape, run_scenario
from mobman_pin.geometry.shapes import Field
from mobman_pin.scenario import scenario_from_dict


class Wedge(Polytope):
    """A ramp ``length`` x ``width`` [m], rising to ``height`` [m] along its local x, its base centred at ``center``."""

    def __init__(self, *, center, length, width, height, yaw=0.0, name=""):
        x, y = length / 2, width / 2
        vertices = [[-x, -y, 0], [x, -y, 0], [x, y, 0], [-x, y, 0], [x, -y, height], [x, y, height]]
        super().__init__(np.array(vertices, dtype=float), center=center, yaw=yaw, name=name)


register_shape("wedge", Wedge, schema={
    "center": Field("vector3"), "length": Field("positive"), "width": Field("positive"), "height": Field("positive"),
    "yaw_deg": Field("degrees", required=False, default=0.0, argument="yaw"),
})  # fmt: skip
scene = {
    "start": {"x": 0.0, "y": 0.0, "phi_deg": 0.0, "theta_deg": [0, 60, 120]},
    "goal": {"x": 3.0, "y": 1.0, "phi_deg": 0.0, "theta_deg": [30, 40, 60]},
    "obstacles": [{"kind": "wedge", "name": "ramp", "center": [1.5, 0.3, -0.1], "length": 0.8, "width": 0.5, "height": 0.4, "yaw_deg": 20}],
}
run = run_scenario(scenario_from_dict(scene))
print(run.result.message, "on the", run.engine_name, "engine")
print(f"closest approach to the ramp: {run.result.clearance.min():.3f} m")
