"""Dynamics of a named robot: the reduced (eq. 7) and task-space (eq. 8) forms of TIAGo and of the paper robot."""

import numpy as np

from mobman_pin import ClosedFormModel, PaperParams
from mobman_pin.dynamics import robots

tiago = robots.load("tiago")  # example-robot-data's URDF; no environment variable
q, v = robots.home(tiago), np.zeros(tiago.nv)
vdot = tiago.forward_dynamics(q, v, np.zeros(tiago.nv))  # [rad/s^2, m/s^2]: the wheels first
print(tiago)
print("TIAGo at rest, no torque: |v'| =", round(float(np.linalg.norm(vdot)), 3))

paper = robots.load("paper", params=PaperParams(l2=0.6, r2=0.3))  # renders the paper's xacro
q = np.array([0.0, 0.0, 0.3, 0.5, 1.0, -0.4])  # [x, y, phi, th1, th2, th3]
v = np.array([2.0, 1.0, 0.1, 0.0, 0.2])  # [w_r, w_l, th1', th2', th3']
rd = paper.reduced_dynamics(q, v)  # Mbar, Vbar, Gbar, Bbar (eq. 7)
ts = paper.task_space_dynamics(q, v)  # M, V, G, B (eq. 8, corrected)
printed = ClosedFormModel(PaperParams(l2=0.6, r2=0.3), form="printed")  # the paper's forms, misprints and all
print("paper robot: Mbar[0, 0] =", round(float(rd.Mbar[0, 0]), 4), "kg m^2")
