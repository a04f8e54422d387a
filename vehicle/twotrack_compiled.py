"""The two-track equations compiled by Numba from their Python source.

:mod:`vehicle.twotrack_equations` (tyre, ABS / TCS channel, substep)
is plain-float Python; this module registers its functions with Numba and compiles
``advance``, the loop over the substeps of one communication step. Importing it imports
Numba (about 0.3 s), so only :class:`vehicle.twotrack.TwoTrackVehicle` imports it, and only
when a compiled model is made.
"""

from __future__ import annotations

import numba
from numba.extending import register_jitable

from vehicle import twotrack_equations as eq

for _function in (eq.tyre_forces, eq.modulated_limit, eq.ackermann, eq.wheel_slips, eq.substep):
    register_jitable(_function)

advance = numba.njit(cache=True, error_model="numpy")(eq.advance)
"""Compiled :func:`vehicle.twotrack_equations.advance` (same arguments)."""
