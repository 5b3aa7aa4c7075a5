"""Sea-state sweeps and their operability verdicts (``crane-sim sweep`` and ``crane-sim operability``):
a sweep file (``sweep_file``) expands into lift cases (``case``: one lift in an irregular sea, built on
the sea domain, crane_model.sea), run on Dask or in this process with one Parquet file per case
(``run``), tabulated (``columns``), decided per cell against a standard's criteria with stated
confidence (``operability``, ``statistics``), weighted by a scatter diagram for a year's operability
(``annual``) and reported (``report``). docs/sweep.md has the file formats and the methods.
"""
