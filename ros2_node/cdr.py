"""CDR encoding of ROS 2 messages given as dicts: one generated Python encoder per message type.

mcap_ros2's dynamic encoder (``mcap_ros2._dynamic.serialize_dynamic``) walks the parsed message
definition for every message and writes each field through a method call: 2 us for a Float64, 47 us
for a JointState, over 1 ms for a MarkerArray (examples/bench_cdr.py), most of the time of writing a
run's log.  :func:`encoder` instead writes, once per type, the
Python source of a function specialised to that type (nested messages inlined, consecutive
fixed-size fields packed by one precompiled ``struct.Struct``, alignment padding worked out while
generating wherever the offset is known and at run time only after a string or a dynamic array),
``exec``s it and caches it.

The bytes are mcap_ros2's, for the same input:

- the 4-byte encapsulation header ``00 01 00 00`` (CDR little endian), alignment counted from the
  end of the header;
- a missing field or None takes the field's default (0, 0.0, False, "" or the definition's
  default); a falsy nested message (None, {}) is an all-default one; a message without fields is a
  single uint8 0; a fixed-size array shorter than its size is padded with defaults and a longer
  one cut, a bounded array is cut to its bound (a bounded string is not cut: mcap_ros2 does not);
- values are packed as mcap_ros2 packs them after its coercion (``float()``, ``int()``,
  ``bool()``, ``str()``).  The generated code hands the value to ``struct`` as it is wherever
  ``struct`` accepts exactly the values whose coercion would not change the packed bytes (a float or
  int for a float field, an int or bool for an integer field, anything for a bool: ``?`` packs its
  truth as 0/1); ``struct`` refuses the others (a float for an integer field, a string, None in an
  array ...).

Fallback to mcap_ros2's encoder (never a wrong byte):

- for a whole type, when its definition has a feature the generator does not handle: a ``wstring``
  field (mcap_ros2 cannot write one either: it raises), an array field with a default value
  (mcap_ros2 raises for those), a nested type missing from the definition, or a definition the
  generator fails on;
- for one message, when its input is not the plain form the generated code expects: a message that
  is not a ``dict`` (a ``SimpleNamespace``, a dict subclass), an array that is not a ``list`` or
  ``tuple`` (``bytes``, ``array.array``, numpy arrays; complex arrays: not a ``list``), a missing
  field whose name is also a ``dict`` attribute (``values``, ``items``: mcap_ros2 reads the dict's
  method then), or any exception while encoding (a value ``struct`` refuses, out of range, not a
  number): mcap_ros2's encoder then encodes the message (coercing what it coerces) or raises its
  own error.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from functools import cache
from typing import Any

# mcap_ros2's message-definition parsing (its vendored rosidl parser,
# mcap_ros2._vendor.rosidl_adapter.parser, driven by the same splitting of the concatenated
# definition that serialize_dynamic does) and its encoder, the reference and the fallback: one
# parse for both, so the generated encoder cannot read a definition differently.
from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef, serialize_dynamic
from mcap_ros2._vendor.rosidl_adapter.parser import Field, MessageSpecification

Encoder = Callable[[Any], bytes]

# struct codes (standard sizes, little endian under "<") of the primitive types; bool packs with "?"
# (the truth of the value, as mcap_ros2's `1 if bool(value) else 0`), byte as uint8, char as int8
CODES = {"bool": "?", "byte": "B", "char": "b", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
         "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q", "float32": "f", "float64": "d"}
SIZES = {name: struct.calcsize("<" + code) for name, code in CODES.items()}
_ZEROS = tuple(b"\0" * n for n in range(8))


class Unsupported(Exception):
    """A definition the generator leaves to mcap_ros2's encoder."""


class _Unusual(Exception):
    """An input the generated code leaves to mcap_ros2's encoder (raised by the generated code)."""


def _unusual() -> Any:
    raise _Unusual


class _Packers(dict):
    """``Struct(fmt % n).pack`` by ``n``, made on first use: the packers of variable-length arrays."""

    def __init__(self, fmt: str):
        super().__init__()
        self.fmt = fmt

    def __missing__(self, n: int):
        pack = self[n] = struct.Struct(self.fmt % n).pack
        return pack


def _default(field: Field) -> Any:
    if field.default_value is not None:
        return field.default_value
    kind = field.type.type
    return "" if kind == "string" else 0.0 if kind in ("float32", "float64") else False if kind == "bool" else 0


def _meet(a: tuple[int, int], b: tuple[int, int]) -> tuple[int, int]:
    """What is known of an offset that is either ``a`` or ``b``: (modulus, residue) with the
    largest modulus dividing both on which they agree."""
    m = min(a[0], b[0])
    while m > 1 and a[1] % m != b[1] % m:
        m //= 2
    return m, a[1] % m


class _Generator:
    """Writes the source of one type's encoder.  ``state`` = (m, r): the body offset (bytes written
    after the header) is r modulo m (m in 1, 2, 4, 8), known while generating; ``pending`` = the
    struct codes and argument expressions of fixed-size fields not yet packed."""

    def __init__(self, msgdefs: dict[str, MessageSpecification]):
        self.msgdefs = msgdefs
        self.ns: dict[str, Any] = {"_unusual": _unusual, "_Unusual": _Unusual, "_E": {}, "_ZEROS": _ZEROS,
                                   "_str": str, "_type": type, "_dict": dict, "_list": list, "_tuple": tuple,
                                   "_len": len, "_bytes": bytes, "_bytearray": bytearray,
                                   "_pI": struct.Struct("<I").pack}
        self.lines: list[str] = []
        self.indent = 1
        self.pending: list[tuple[str, str]] = [("xBxx", "1")]  # the encapsulation header: kind 1 = CDR_LE
        self.state = (8, 0)
        self.started = False  # `b` (the bytearray) exists
        self.count = 0

    # ------------------------------------------------------------------ helpers
    def name(self, prefix: str) -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def const(self, value: Any) -> str:
        name = self.name("_k")
        self.ns[name] = value
        return name

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.indent + line)

    def flush(self) -> None:
        if not self.pending:
            return
        fmt = "<" + "".join(code for code, _ in self.pending)
        args = ", ".join(arg for _, arg in self.pending if arg)
        pack = self.name("_p")
        self.ns[pack] = struct.Struct(fmt).pack
        if self.started:
            self.emit(f"b += {pack}({args})")
        else:
            self.emit(f"b = _bytearray({pack}({args}))")
            self.started = True
        self.pending = []

    def align(self, size: int) -> None:
        """Pad to a multiple of ``size`` (from the end of the header, as CDR counts)."""
        m, r = self.state
        if size <= 1:
            return
        if size <= m:
            pad = -r % size
            if pad:
                self.pending.append((f"{pad}x", ""))
                self.state = (m, (r + pad) % m)
        else:  # the offset is not known well enough while generating: pad at run time
            self.flush()
            self.emit(f"b += _ZEROS[(4 - _len(b)) % {size}]")
            self.state = (size, 0)

    def advance(self, size: int) -> None:
        m, r = self.state
        self.state = (m, (r + size) % m)

    def fixed(self, code: str, size: int, arg: str) -> None:
        self.align(size)
        self.pending.append((code, arg))
        self.advance(size)

    def get(self, var: str, name: str) -> str:
        """The expression of field ``name`` of the dict ``var``, as mcap_ros2's ``_get_property``
        reads it: a missing key is None, unless the name is also a dict attribute (then mcap_ros2
        reads the attribute: left to it)."""
        if hasattr(dict, name):
            return f"({var}[{name!r}] if {name!r} in {var} else _unusual())"
        return f"{var}.get({name!r})"

    def definition(self, field: Field) -> MessageSpecification:
        ftype = field.type
        nested = self.msgdefs.get(f"{ftype.pkg_name}/{ftype.type}")
        if nested is None:
            raise Unsupported(f"no definition of {ftype.pkg_name}/{ftype.type} (field {field.name})")
        return nested

    # ------------------------------------------------------------------ fields
    def message(self, spec: MessageSpecification, var: str) -> None:
        """The fields of ``spec`` from the dict in the variable ``var``."""
        if not spec.fields:  # ROS 2's IDL gives an empty message one uint8 member
            self.fixed("B", 1, "0")
        for field in spec.fields:
            ftype = field.type
            if ftype.type == "wstring":
                raise Unsupported(f"wstring field {field.name}")
            if ftype.is_array and field.default_value is not None:
                raise Unsupported(f"array field {field.name} with a default value")
            value = self.get(var, field.name)
            if not ftype.is_primitive_type():
                if ftype.is_array:
                    self.message_array(field, value)
                else:
                    nested = self.name("m")
                    self.emit(f"{nested} = {value} or _E")
                    self.emit(f"if _type({nested}) is not _dict: _unusual()")
                    self.message(self.definition(field), nested)
            elif ftype.is_array:
                if ftype.type == "string":
                    self.string_array(field, value)
                elif ftype.is_fixed_size_array():
                    self.primitive_fixed_array(field, value)
                else:
                    self.primitive_dynamic_array(field, value)
            elif ftype.type == "string":
                self.string(self.string_value(value, _default(field)))
            else:
                self.primitive(field, value)

    def primitive(self, field: Field, value: str) -> None:
        kind, default = field.type.type, _default(field)
        if kind == "bool" and not default:
            arg = value  # "?" packs None as 0, mcap_ros2's default False
        else:
            arg = f"(v if (v := {value}) is not None else {self.const(default)})"
        self.fixed(CODES[kind], SIZES[kind], arg)

    def string_value(self, value: str, default: str) -> str:
        data = self.name("s")
        self.emit(f"{data} = v.encode() if _type(v := {value}) is _str else "
                  f"{self.const(default.encode())} if v is None else _str(v).encode()")
        return data

    def string(self, data: str) -> None:
        self.fixed("I", 4, f"_len({data}) + 1")
        self.flush()
        self.emit(f"b += {data}")
        self.emit("b.append(0)")
        self.state = (1, 0)

    def sequence(self, value: str, field: Field, *, complex_items: bool, missing: str = "()") -> str:
        """The variable holding the array field's value, checked: None is empty; a list (or, of
        primitives, a tuple) or mcap_ros2's; cut to a bounded array's bound."""
        array = self.name("a")
        self.emit(f"{array} = {value}")
        self.emit(f"if {array} is None: {array} = {missing}")
        if complex_items:
            self.emit(f"elif _type({array}) is not _list: _unusual()")
        else:
            self.emit(f"elif _type({array}) is not _list and _type({array}) is not _tuple: _unusual()")
        ftype = field.type
        if ftype.is_upper_bound and ftype.array_size is not None:
            self.emit(f"if _len({array}) > {ftype.array_size}: {array} = {array}[:{ftype.array_size}]")
        return array

    def primitive_fixed_array(self, field: Field, value: str) -> None:
        kind, size = field.type.type, field.type.array_size
        fill = self.const((_default(field),) * size)
        array = self.sequence(value, field, complex_items=False, missing=fill)
        self.emit(f"if _len({array}) != {size}: {array} = (_tuple({array}) + {fill})[:{size}]")
        # an element None: struct refuses it (left to mcap_ros2), but "?" packs it as 0 (False, the default)
        self.align(SIZES[kind])
        self.pending.append((f"{size}{CODES[kind]}", f"*{array}"))
        self.advance(SIZES[kind] * size)

    def primitive_dynamic_array(self, field: Field, value: str) -> None:
        kind = field.type.type
        array = self.sequence(value, field, complex_items=False)
        self.fixed("I", 4, f"_len({array})")
        self.flush()
        size = SIZES[kind]
        before = self.state
        self.emit(f"if {array}:")
        self.indent += 1
        if size > before[0]:
            self.emit(f"b += _ZEROS[(4 - _len(b)) % {size}]")
            pad = ""
        else:
            pad = f"{-before[1] % size}x" if before[1] % size else ""
        packers = self.const(_Packers(f"<{pad}%d{CODES[kind]}"))
        self.emit(f"b += {packers}[_len({array})](*{array})")
        self.indent -= 1
        # no element: the count's state; some: a whole number of aligned elements (a multiple of the size)
        self.state = _meet(before, (size, 0) if size > 1 else (1, 0))

    def string_array(self, field: Field, value: str) -> None:
        ftype = field.type
        array = self.sequence(value, field, complex_items=False)
        if ftype.is_fixed_size_array():
            size = ftype.array_size
            fill = self.const((None,) * size)
            self.emit(f"if _len({array}) != {size}: {array} = (_tuple({array}) + {fill})[:{size}]")
        else:
            self.fixed("I", 4, f"_len({array})")
        self.flush()
        item = self.name("x")
        self.emit(f"for {item} in {array}:")
        self.indent += 1
        data = self.name("s")
        self.emit(f"{data} = {item}.encode() if _type({item}) is _str else "
                  f"{self.const(_default(field).encode())} if {item} is None else _str({item}).encode()")
        self.emit("b += _ZEROS[(4 - _len(b)) % 4]")
        self.emit(f"b += _pI(_len({data}) + 1)")
        self.emit(f"b += {data}")
        self.emit("b.append(0)")
        self.indent -= 1
        self.state = (1, 0)

    def message_array(self, field: Field, value: str) -> None:
        ftype = field.type
        spec = self.definition(field)
        array = self.sequence(value, field, complex_items=True)
        if ftype.is_fixed_size_array():
            size = ftype.array_size
            self.emit(f"if _len({array}) != {size}: {array} = (_list({array}) + [_E] * {size})[:{size}]")
        else:
            self.fixed("I", 4, f"_len({array})")
        self.flush()
        # the offset at an item's start: what holds both before the first item and after any item
        entry = start = self.state
        while True:
            end = self._dry_run(spec, start)
            met = _meet(start, end)
            if met == start:
                break
            start = met
        self.state = start
        item = self.name("m")
        self.emit(f"for {item} in {array}:")
        self.indent += 1
        self.emit(f"if _type({item}) is not _dict: _unusual()")
        self.message(spec, item)
        self.flush()
        self.indent -= 1
        self.state = _meet(entry, start)

    def _dry_run(self, spec: MessageSpecification, start: tuple[int, int]) -> tuple[int, int]:
        """The offset state after one item of ``spec`` begun in state ``start`` (nothing emitted)."""
        saved = (len(self.lines), list(self.pending), self.state, self.started, self.indent)
        self.pending, self.state = [], start
        self.started = True
        self.message(spec, "_dry")
        self.flush()
        end = self.state
        lines, self.pending, self.state, self.started, self.indent = saved
        del self.lines[lines:]
        return end

    # ------------------------------------------------------------------ the function
    def function(self, spec: MessageSpecification, *, strict: bool) -> str:
        self.emit("if _type(m) is not _dict: _unusual()")
        self.message(spec, "m")
        if self.started:
            self.flush()
            self.emit("return _bytes(b)")
        else:  # all fixed-size: one pack gives the whole message
            fmt = "<" + "".join(code for code, _ in self.pending)
            pack = self.name("_p")
            self.ns[pack] = struct.Struct(fmt).pack
            self.emit(f"return {pack}({', '.join(arg for _, arg in self.pending if arg)})")
        body = self.lines
        if strict:
            return "def encode(m):\n" + "\n".join(body) + "\n"
        # any exception, or an input left to mcap_ros2: its encoder (bytes or its own error)
        return ("def encode(m):\n    try:\n" + "\n".join("    " + line for line in body)
                + "\n    except Exception:\n        return _fallback(m)\n")


def _msgdefs(type_name: str, definition: str) -> dict[str, MessageSpecification]:
    """The parsed definitions by name, as serialize_dynamic builds them (its Time/Duration stand-ins
    first, replaced by the definition's own when it has them)."""
    msgdefs: dict[str, MessageSpecification] = {"builtin_interfaces/Time": TimeDefinition,
                                                 "builtin_interfaces/Duration": TimeDefinition}

    def add(name: str, short_name: str, spec: MessageSpecification) -> None:
        msgdefs[name] = spec
        msgdefs[short_name] = spec

    _for_each_msgdef(type_name, definition, add)
    return msgdefs


@cache
def generated(type_name: str, definition: str, strict: bool = False) -> tuple[Encoder, str] | None:
    """The generated encoder of ``type_name`` and its source, or None when the type is left to
    mcap_ros2 (see the module's text).  ``strict``: without the fallback, for tests (an input the
    generated code leaves to mcap_ros2 raises ``_Unusual``, any error propagates)."""
    try:
        msgdefs = _msgdefs(type_name, definition)
        gen = _Generator(msgdefs)
        source = gen.function(msgdefs[type_name], strict=strict)
    except Unsupported:
        return None
    namespace = gen.ns
    namespace["_fallback"] = reference(type_name, definition)
    exec(compile(source, f"<cdr encoder of {type_name}>", "exec"), namespace)  # noqa: S102 - our own source
    return namespace["encode"], source


@cache
def reference(type_name: str, definition: str) -> Encoder:
    """mcap_ros2's own encoder of ``type_name``: the fallback and the reference of the tests."""
    return serialize_dynamic(type_name, definition)[type_name]


@cache
def encoder(type_name: str, definition: str) -> Encoder:
    """The CDR encoder of ``type_name`` (``pkg/msg/Type``) given its full definition (rosbag2's
    concatenated form, ``mcap_log.message_definition``): message (a dict) -> bytes, mcap_ros2's bytes.
    Generated once per type; a type the generator does not handle gets mcap_ros2's encoder."""
    made = generated(type_name, definition)
    return made[0] if made is not None else reference(type_name, definition)
