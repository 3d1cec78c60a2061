"""The engine that runs many points of a sweep (Dask): its tasks, workers and result files."""
