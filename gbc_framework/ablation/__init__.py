"""Comparative ablation runs: variants × dataset × seeds, resumable, local processes or Dask."""
