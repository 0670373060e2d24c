"""Campaigns: scene -> seeded samples -> kernels -> Parquet chunks, resumable.

    rows         a campaign's rows: the seeded strikes and their requested outputs
    parquet      the Parquet schema, chunks written atomically, manifest and readers
    run          the runner: validation, resume, local writer thread or Dask tasks
    distributed  chunks as tasks on a Dask cluster
    store        campaign directories: local paths or pyarrow.fs / fsspec URLs
    evaluations  the strikes a probability run evaluates, as chunks; resume by replay

Data flows one way: rows <- parquet <- run, and distributed (called by run) uses parquet;
evaluations uses parquet and run.
"""

from .evaluations import read_probability
from .parquet import (
                      campaign_exposure,
                      campaign_files,
                      campaign_mode_count,
                      campaign_provenance,
                      campaign_sampler,
                      is_complete,
                      is_sequence,
                      read_campaign,
                      read_strikes,
)
from .rows import compute_rows
from .run import DEFAULT_CHUNK, run_campaign

__all__ = ["run_campaign", "read_campaign", "read_strikes", "compute_rows", "is_complete",
           "is_sequence", "campaign_sampler", "campaign_exposure", "campaign_provenance",
           "read_probability", "campaign_files", "campaign_mode_count",
           "DEFAULT_CHUNK"]
