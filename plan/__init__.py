"""The run plan: what the workflow runs, as plain Python (no numba, no
Snakemake), so that it can be imported cheaply while the DAG is built and
tested directly.

- ``plan.naming``: the numbers that name a run, written so that they read
  back exactly (a configured value is run as configured, never rounded).
"""
