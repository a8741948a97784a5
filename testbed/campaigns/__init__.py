"""Campaigns of many runs: the sweep file and the runs it expands to (``sweep_file``: grids over field paths,
random draws per seed, run keys), flying them on dask.distributed with their rows stored as they finish and the
results table (``dask_runs``) and the sweep's report with its rates and figures (``sweep_report``).  It sits above
``flight``: each run is one flight of its own plan.
"""
