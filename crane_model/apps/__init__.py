"""The applications of the model: the command line ``crane-sim`` (``cli``, its adapters' commands
plugged in through entry points), the benchmarks (``bench``), the results' CSV and plots (``report``),
the pictures and animation of a lift (``animation``), progress bars (``progress``), the paper
reproduced (``paper``), the verification report (``verification``) and the sea-state sweeps with their
operability verdicts (``sweep``). They import the model API, the kernels and the sea domain, never an
adapter; nothing below imports them.
"""
