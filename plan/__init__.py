"""The run plan: what the workflow runs, as plain Python (no numba, no
Snakemake), so that it can be imported cheaply while the DAG is built and
tested directly.

- ``plan.scale``: a scale's settings, sorted and typed (``Scale``);
- ``plan.runs``: the runs each figure needs (``Scene``, with its replica),
  which run each starts from, and its warm-up;
- ``plan.strains``: what a run discards and produces as planned (fixed, or
  decided by accuracy targets);
- ``plan.schedule``: the critical path of dependent runs and the make-span
  on a cluster;
- ``plan.naming``: the numbers that name a run, written so that they read
  back exactly (a configured value is run as configured, never rounded).
"""
