"""Time series of a run, in pure numpy: statistical errors of time averages
(``errors``), where the steady state starts (``equilibration``) and when a
run is accurate enough to stop (``stopping``).

Both the engine and the analysis use it, so it lives in neither: it imports
nothing from ``engine``, ``analysis`` or numba.
"""
