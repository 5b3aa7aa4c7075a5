"""The kernels: the equations of motion, the rope and drive forces, the RK4 stepping and the
compiled set-up, as numba functions over flat arrays (no Python object at run time).

``layout`` names every index; ``data.KernelData`` is a compiled model's arrays, ``dynamics.SimData``
a simulation's state and scratch; ``jit`` holds the compile options every kernel shares and the key of
numba's on-disk cache. Everything above (crane_model's model API, the domains, the applications)
calls in here; nothing in here imports from above, except the vocabulary on the ground floor
(``crane_model.signals``, ``crane_model.errors``).
"""
