"""Studies beside the thesis: the peer comparison, grid sweeps, the compare page.

:mod:`~flexarm_core.study.peers` runs the thesis controllers and their peers (input
shaping, LQR) on one manoeuvre over payloads and seeds; :mod:`~flexarm_core.study.sweep`
runs a scenario over a grid of keys (in-process or on dask.distributed);
:mod:`~flexarm_core.study.compare` writes the study as ``compare.md`` and its figures.
"""
