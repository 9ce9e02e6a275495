"""Shared test settings.

- hypothesis: a profile sized for a 2-core CI machine;
- numba: one thread unless a test asks for more (the test systems are small,
  and idle worker threads only cost time on a shared machine).
"""
import numba
from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None)
settings.load_profile("ci")
numba.set_num_threads(1)
