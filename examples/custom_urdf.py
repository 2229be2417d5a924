"""Any differential-drive URDF: name its wheel joints and end-effector frame (here the paper robot's own file)."""

import numpy as np

from mobman_pin import MobileManipulator
from mobman_pin.dynamics.description import default_urdf_path

path = default_urdf_path()  # any URDF file: meshes through package:// are found in the installed robot packages
robot = MobileManipulator.from_urdf(path, wheel_joints=("right_wheel_joint", "left_wheel_joint"), ee_frame="A")
q = np.zeros(robot.nq)  # [x, y, phi, joints...]
tau = np.zeros(robot.nv)  # [tau_r, tau_l, joint efforts...] [N m]
print(robot)
print("X =", robot.output(q).round(3), "(end effector A, then the base point L) [m]")
print("v' =", robot.forward_dynamics(q, np.zeros(robot.nv), tau).round(3))
