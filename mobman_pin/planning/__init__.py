"""Deprecated: the old home of the control law and the distances (now :mod:`mobman_pin.control` and :mod:`mobman_pin.geometry`)."""
