"""Many runs, one engine: Dask.distributed tasks on a local cluster or any cluster (``--scheduler``)."""
