"""Fleet runs: many logs (or evaluation runs) on a Dask cluster — :mod:`.executor` runs the tasks,
:mod:`.batch` diagnoses one log of a library and scores it against its truth file."""
