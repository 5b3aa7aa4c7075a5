"""C entry point of the kernels, and the flat image of a compiled model, for native code.

The native FMU (``fmu/native_build.py``) runs the very kernels the core runs: this module wraps
them in one ``numba.cfunc`` taking raw pointers, which ``fmu/native_build.py`` compiles ahead of
time to object code (numba's own compiled IR of ``stepping.rollout``, ``stepping.outputs`` and
``init_kernels.setup_simulation``, linked into the cfunc's module) and links with a C FMI layer.

``crane_kernel(op, model_ptrs, model_shapes, data_ptrs, data_shapes, args, work, info, mat) -> int32``
rebuilds the model's :class:`~crane_model.api.model.KernelData` (read-only arrays, as
``compile_model`` makes them, so numba picks the very specialisations the core compiled) and the
simulation's :class:`~crane_model.kernels.dynamics.SimData` from the pointers (views of the memory, as
``numba.carray`` makes them), then

- ``OP_SETUP``: ``init_kernels.setup_simulation(model, data, args[:N_SETUP], mat, work, info)``
  (``args[N_SETUP]`` the length of ``work``, ``mat`` 2 nq x 2 nq);
- ``OP_ADVANCE``: ``stepping.rollout`` over the grid ``args[0:2]`` (the state's time, the end) in
  steps of at most ``args[2]``, no inputs changed, nothing recorded (``Simulator.advance``);
- ``OP_OUTPUTS``: ``stepping.outputs`` at ``data.sim[Sim.TIME]`` into ``work[:N_OUT]``.

It returns the kernel's status (``init_kernels.InitStatus`` or ``stepping``'s step status).
Nothing in it raises, allocates or counts references.

The flat image of a model (:func:`case_image`) is what the C layer reads at initialisation: a
header, a table of arrays (byte offset, size, shape, type) and the arrays themselves, the
model's (``KernelData``, in field order) and a fresh simulation's (``dynamics.make_data``, in
``SimData``'s order).  The core itself never uses either.
"""

from __future__ import annotations

import hashlib
import struct
from typing import Any

import numpy as np
from numba import cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

from ..kernels import dynamics as D
from ..kernels import init_kernels as IK
from ..kernels import stepping as S
from ..kernels.data import KernelData
from ..kernels.layout import N_SIM, Sim
from ..signals import INPUT_NAMES
from .model import CraneModel

OP_SETUP, OP_ADVANCE, OP_OUTPUTS = 0, 1, 2
MAX_DIMS = 4
IMAGE_MAGIC = b"CRANEIMG"
IMAGE_VERSION = 1
# magic, version, table offset; model and data array counts, nq, ns, work length, outputs, inputs, setup and
# info lengths, total and data bytes, reserved; the layout digest; the discretization and pedestal model
HEADER_FORMAT = "<8sII" + "q" * 12 + "16s32s32s"
TABLE_FORMAT = "<" + "q" * (4 + MAX_DIMS)  # offset, nbytes, dtype code, ndim, shape
DTYPES = {np.dtype(np.float64): 0, np.dtype(np.int64): 1}
ALIGN = 64


def layout(model: CraneModel) -> tuple[list[tuple[str, np.dtype, int]], list[tuple[str, np.dtype, int]]]:
    """(name, dtype, ndim) of every KernelData and SimData array of ``model``, in field order."""
    data = D.make_data(model.kernel)
    return ([(name, a.dtype, a.ndim) for name, a in zip(KernelData._fields, model.kernel, strict=True)],
            [(name, a.dtype, a.ndim) for name, a in zip(D.SimData._fields, data, strict=True)])


def layout_digest(model: CraneModel) -> str:
    """A digest of the arrays' names, types and ranks and of the entry's ABI: an image and an entry
    point agree when their digests do."""
    kernel_layout, data_layout = layout(model)
    text = repr((IMAGE_VERSION, kernel_layout, data_layout, IK.N_SETUP, IK.N_INFO, S.N_OUT, len(INPUT_NAMES),
                 OP_SETUP, OP_ADVANCE, OP_OUTPUTS))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _view_intrinsic(readonly: bool):
    """An intrinsic ``view(pointer, shape, dtype)``: the C-contiguous array at ``pointer`` of that
    shape, read-only to numba when ``readonly`` (what ``compile_model``'s arrays are).  It is
    ``numba.carray`` without its jitted implementation, which numba refuses to compile without
    the NRT (it returns an array its caller did not pass in)."""

    @intrinsic
    def view(typingctx, pointer, shape, dtype):
        ndim = len(shape)
        result = types.Array(dtype.instance_type, ndim, "C", readonly=readonly)

        def codegen(context, builder, signature, args):
            ptr, shp, _ = args
            array = context.make_array(result)(context, builder)
            itemsize = context.get_abi_sizeof(context.get_data_type(result.dtype))
            dims = cgutils.unpack_tuple(builder, shp, ndim)
            strides = []
            stride = context.get_constant(types.intp, itemsize)
            for dim in reversed(dims):
                strides.insert(0, stride)
                stride = builder.mul(stride, dim)
            populate_array(array, data=builder.bitcast(ptr, array.data.type), shape=dims, strides=strides,
                           itemsize=context.get_constant(types.intp, itemsize), meminfo=None)
            return array._getvalue()

        return result(pointer, shape, dtype), codegen

    return view


_view = _view_intrinsic(False)
_view_readonly = _view_intrinsic(True)


_NUMPY_NAME = {np.dtype(np.float64): "np.float64", np.dtype(np.int64): "np.int64"}


def _array_source(ptrs: str, shapes: str, index: int, dtype: np.dtype, ndim: int, readonly: bool) -> str:
    dims = ", ".join(f"{shapes}[{MAX_DIMS * index + d}]" for d in range(ndim))
    return f"{'_view_readonly' if readonly else '_view'}({ptrs}[{index}], ({dims},), {_NUMPY_NAME[dtype]})"


def entry_source(model: CraneModel) -> str:
    """Python source of ``crane_kernel`` for the arrays of ``model``'s layout (types do not depend
    on the discretization: one entry serves every compiled model)."""
    kernel_layout, data_layout = layout(model)
    model_args = ",\n        ".join(_array_source("mp", "ms", i, dt, nd, True)
                                    for i, (_, dt, nd) in enumerate(kernel_layout))
    data_args = ",\n        ".join(_array_source("dp", "ds", i, dt, nd, False)
                                   for i, (_, dt, nd) in enumerate(data_layout))
    n_out = S.N_OUT
    n_in = len(INPUT_NAMES)
    return f'''
def crane_kernel(op, mp, ms, dp, ds, args, work, info, mat):
    model = KernelData(
        {model_args})
    data = SimData(
        {data_args})
    if op == {OP_SETUP}:
        setup = _view(args, ({IK.N_SETUP},), np.float64)
        n_work = int(args[{IK.N_SETUP}])
        n = data.y.shape[0]
        return np.int32(setup_simulation(model, data, setup, _view(mat, (n, n), np.float64),
                                         _view(work, (n_work,), np.float64),
                                         _view(info, ({IK.N_INFO},), np.float64)))
    if op == {OP_ADVANCE}:
        # args: the grid [t, t_end] and the internal step; work: the record row, unused (1 + N_OUT);
        # no input changes (empty arrays over info)
        grid = _view(args, (2,), np.float64)
        rec = _view(work, (1, {1 + n_out}), np.float64)
        change_inputs = _view(info, (0, {n_in}), np.float64)
        change_row = _view(info, (0,), np.int64)
        status, rows, t_good = rollout(model, data, grid, args[2], change_row, change_inputs, rec)
        return np.int32(status)
    if op == {OP_OUTPUTS}:
        outputs(model, data, data.sim[{int(Sim.TIME)}], _view(work, ({n_out},), np.float64))
        return np.int32(0)
    return np.int32(-1)
'''


SIGNATURE = types.int32(types.int32, types.CPointer(types.voidptr), types.CPointer(types.int64),
                        types.CPointer(types.voidptr), types.CPointer(types.int64), types.CPointer(types.float64),
                        types.CPointer(types.float64), types.CPointer(types.float64), types.CPointer(types.float64))


def make_entry(model: CraneModel) -> Any:
    """The compiled ``crane_kernel`` cfunc (compiles the kernels it calls, or loads them from numba's cache)."""
    namespace = {"np": np, "_view": _view, "_view_readonly": _view_readonly, "KernelData": KernelData,
                 "SimData": D.SimData,
                 "setup_simulation": IK.setup_simulation, "rollout": S.rollout, "outputs": S.outputs}
    exec(compile(entry_source(model), "<crane_model.api.native_entry>", "exec"), namespace)  # noqa: S102
    return cfunc(SIGNATURE, nopython=True, error_model="numpy", _nrt=False)(namespace["crane_kernel"])


def case_image(model: CraneModel) -> bytes:
    """The flat image of ``model`` and a fresh simulation's data (module docstring)."""
    data = D.make_data(model.kernel)
    arrays = [np.ascontiguousarray(a) for a in (*model.kernel, *data)]
    table_offset = ALIGN * ((struct.calcsize(HEADER_FORMAT) + ALIGN - 1) // ALIGN)
    offset = table_offset + len(arrays) * struct.calcsize(TABLE_FORMAT)
    table, blobs = [], []
    for a in arrays:
        if a.dtype not in DTYPES or a.ndim > MAX_DIMS:
            raise ValueError(f"no image of an array of {a.dtype} in {a.ndim} dimensions")
        offset = ALIGN * ((offset + ALIGN - 1) // ALIGN)
        shape = list(a.shape) + [0] * (MAX_DIMS - a.ndim)
        table.append(struct.pack(TABLE_FORMAT, offset, a.nbytes, DTYPES[a.dtype], a.ndim, *shape))
        blobs.append((offset, a.tobytes()))
        offset += a.nbytes
    total = offset
    data_bytes = sum(len(b) + ALIGN for _, b in blobs[len(model.kernel):])
    header = struct.pack(
        HEADER_FORMAT, IMAGE_MAGIC, IMAGE_VERSION, table_offset,
        len(model.kernel), len(data), model.nq, model.n_struct, IK.work_size(model.nq, model.n_struct),
        S.N_OUT, len(INPUT_NAMES), IK.N_SETUP, IK.N_INFO, total, data_bytes, 0,
        layout_digest(model).encode(), model.discretization.name.encode(), model.pedestal_model.encode(),
    )
    image = bytearray(total)
    image[: len(header)] = header
    image[table_offset : table_offset + len(table) * struct.calcsize(TABLE_FORMAT)] = b"".join(table)
    for at, blob in blobs:
        image[at : at + len(blob)] = blob
    return bytes(image)


def c_constants() -> list[tuple[str, int]]:
    """``(name, value)`` of every constant the native FMU's C layer shares with the kernels (its
    ``crane_variables.h``): the arrays' counts and indices, the entry's operations, the set-up's and the
    steps' codes, so that the adapter reads them here and never from the kernels themselves."""
    return [
        ("IMAGE_VERSION", IMAGE_VERSION),
        ("N_MODEL_ARRAYS", len(KernelData._fields)),
        ("N_DATA_ARRAYS", len(D.SimData._fields)),
        ("N_SETUP", IK.N_SETUP),
        ("N_INFO", IK.N_INFO),
        ("N_SIM", N_SIM),
        ("SIM_TIME", int(Sim.TIME)),
        ("D_SIM", D.SimData._fields.index("sim")),
        ("D_Y", D.SimData._fields.index("y")),
        ("D_INPUTS", D.SimData._fields.index("inputs")),
        ("OP_SETUP", OP_SETUP),
        ("OP_ADVANCE", OP_ADVANCE),
        ("OP_OUTPUTS", OP_OUTPUTS),
        ("STEP_OUTPUT_NOT_FINITE", S.OUTPUT_NOT_FINITE),
        *((f"I_{m.name}", int(m)) for m in IK.Info),
        *((f"INIT_{m.name}", int(m)) for m in IK.InitStatus),
    ]


def step_status_texts() -> list[str]:
    """The stepping kernels' status messages by code (0, success, is empty)."""
    return ["", *[S.STATUS_TEXT[k] for k in range(1, max(S.STATUS_TEXT) + 1)]]
