"""What the grader and its worker send each other: plain data as JSON, never pickles.

The worker runs a student's code, so anything it sends is untrusted: unpickling it in the grader
would let a crafted message run code there. This format can only build data: None, booleans,
numbers, strings, bytes, lists, tuples, dicts, sets, numpy arrays and scalars (any dtype but
object, whose elements travel one by one), numpy Generators (by their bit generator's name and
state), named tuples (rebuilt with the same field names) and any other object as a
SimpleNamespace of its attributes. ``encode(value) -> bytes`` and ``decode(bytes) -> value``.
"""

from __future__ import annotations

import base64
import collections
import json
import keyword
import types

import numpy as np

# The bit generators a Generator may travel with (numpy's own; each rebuilt from its state).
BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


class WireError(TypeError):
    """A value that cannot travel (a function, a module, an open file ...)."""


def encode(value, attributes=None) -> bytes:
    """``value`` as JSON bytes. ``attributes(obj) -> dict`` gives the attributes an object other
    than the types above travels with (default: its ``__dict__``)."""
    return json.dumps(_to_json(value, attributes or _default_attributes, 0)).encode()


def decode(data: bytes):
    """The value ``encode`` wrote; refuses anything else with a ValueError."""
    return _from_json(json.loads(data.decode()))


def _default_attributes(obj) -> dict:
    return dict(vars(obj)) if hasattr(obj, "__dict__") else {}


def _b64(raw: bytes) -> str:
    return base64.b64encode(raw).decode("ascii")


def _to_json(value, attributes, depth):
    if depth > 200:
        raise WireError("the value is nested more than 200 levels deep")
    down = depth + 1
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):  # before int and float: np.float64 is a float
        if value.dtype.hasobject:
            raise WireError("a numpy object scalar cannot travel")
        return {"s": [value.dtype.str, _b64(value.tobytes())]}
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, complex):
        return {"c": [value.real, value.imag]}
    if isinstance(value, (bytes, bytearray)):
        return {"b": _b64(bytes(value))}
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            return {"ao": [list(value.shape), [_to_json(x, attributes, down) for x in value.ravel()]]}
        return {"a": [value.dtype.str, list(value.shape), _b64(np.ascontiguousarray(value).tobytes())]}
    if isinstance(value, np.random.Generator):
        bits = value.bit_generator
        name = type(bits).__name__
        if name not in BIT_GENERATORS:
            raise WireError(f"a Generator over {name} cannot travel")
        return {"g": [name, _to_json(bits.state, attributes, down)]}
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        fields = [str(f) for f in type(value)._fields]
        return {"nt": [type(value).__name__, fields, [_to_json(x, attributes, down) for x in value]]}
    if isinstance(value, tuple):
        return {"t": [_to_json(x, attributes, down) for x in value]}
    if isinstance(value, list):
        return [_to_json(x, attributes, down) for x in value]
    if isinstance(value, dict):
        return {"d": [[_to_json(k, attributes, down), _to_json(v, attributes, down)] for k, v in value.items()]}
    if isinstance(value, (set, frozenset)):
        return {"set" if isinstance(value, set) else "fs": [_to_json(x, attributes, down) for x in value]}
    if callable(value) or isinstance(value, types.ModuleType):
        raise WireError(f"a {type(value).__name__} cannot travel")
    return {"o": [type(value).__name__, {str(k): _to_json(v, attributes, down) for k, v in attributes(value).items()}]}


def _name(text, fallback) -> str:
    return text if isinstance(text, str) and text.isidentifier() and not keyword.iskeyword(text) else fallback


def _from_json(node):
    if node is None or isinstance(node, (bool, int, float, str)):
        return node
    if isinstance(node, list):
        return [_from_json(x) for x in node]
    if not (isinstance(node, dict) and len(node) == 1):
        raise ValueError("not a message of rlbook.check.wire")
    ((tag, body),) = node.items()
    if tag == "t":
        return tuple(_from_json(x) for x in body)
    if tag == "d":
        return {_from_json(k): _from_json(v) for k, v in body}
    if tag == "a":
        dtype, shape, raw = body
        dtype = np.dtype(dtype)
        if dtype.hasobject:
            raise ValueError("an object array must travel element by element")
        return np.frombuffer(base64.b64decode(raw), dtype=dtype).reshape(shape).copy()
    if tag == "ao":
        shape, items = body
        out = np.empty(len(items), dtype=object)
        out[:] = [_from_json(x) for x in items]
        return out.reshape(shape)
    if tag == "s":
        dtype = np.dtype(body[0])
        if dtype.hasobject:
            raise ValueError("a numpy object scalar cannot travel")
        return np.frombuffer(base64.b64decode(body[1]), dtype=dtype)[0]
    if tag == "c":
        return complex(body[0], body[1])
    if tag == "b":
        return base64.b64decode(body)
    if tag == "set":
        return {_from_json(x) for x in body}
    if tag == "fs":
        return frozenset(_from_json(x) for x in body)
    if tag == "g":
        name, state = body
        if name not in BIT_GENERATORS:
            raise ValueError(f"unknown bit generator {name!r}")
        bits = getattr(np.random, name)()
        bits.state = _from_json(state)
        return np.random.Generator(bits)
    if tag == "nt":
        typename, fields, values = body
        fields = [_name(f, f"field_{i}") for i, f in enumerate(fields)]
        record = collections.namedtuple(_name(typename, "Record"), fields, rename=True)
        return record(*[_from_json(x) for x in values])
    if tag == "o":
        return types.SimpleNamespace(**{str(k): _from_json(v) for k, v in body[1].items()})
    raise ValueError(f"unknown tag {tag!r} in a message of rlbook.check.wire")
