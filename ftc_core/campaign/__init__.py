"""Campaigns: do the paper's fault classes hold in the closed loop, with noise, delay and saturation?

The classes of Section 5 are predictions made from the nominal inputs ``u*``.
A :class:`Campaign` runs many cases around a base scenario -- the full
factorial of varied parameters times noise seeds, or random draws within
ranges -- and puts each case's predicted classes beside what its closed-loop
run did (:func:`~ftc_core.outcome`). It runs on local processes, or on any
``dask.distributed`` cluster; the table is the same either way.

``python -m ftc_core.campaign --vary fa1=-1:1:41 --vary fa2=-0.6:0.6:25 --seeds 5 --out results.parquet``
runs one from the command line; :mod:`ftc_core.campaign.figures` draws the
closed-loop fault-tolerance map and robustness plots (matplotlib).
"""
from .cases import CATEGORIES, COLUMNS, STATUSES
from .core import Campaign, LocalPool, default_chunk_size, local_pool
from .design import MAX_CASES, Design, Factorial, Sampled
from .result import CampaignMap, CampaignResult

__all__ = ["Campaign", "CampaignResult", "CampaignMap", "Design", "Factorial", "Sampled", "CATEGORIES",
           "COLUMNS", "STATUSES", "LocalPool", "local_pool", "default_chunk_size", "MAX_CASES"]
