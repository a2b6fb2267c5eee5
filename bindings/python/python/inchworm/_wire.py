"""The frames of inchworm's remote protocol in Python (the Rust crate ``inchworm-wire`` is the
reference; its docs give the layout): a 40-byte little-endian header, then typed array
sections, each 8-byte aligned. Only what a client needs: encode requests, decode replies.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any, Sequence, Union

import numpy as np

MAGIC = b"IWRP"
PROTOCOL_VERSION = 1
HEADER = struct.Struct("<4sHBBQQQIHH")
SECTION = struct.Struct("<BBBB")
MAX_SECTIONS = 24

FLAG_REPLY = 1
FLAG_ERROR = 2
FLAG_OUTCOMES = 4

#: Message kinds (also the last chunk of their key expressions).
KINDS = {"spec": 1, "make": 2, "reset": 3, "step": 4, "get_state": 5, "set_state": 6, "render": 7, "close": 8, "outcomes": 9}

#: Array roles.
ROLES = {
    "meta": 1, "actions": 2, "obs": 3, "rewards": 4, "terminated": 5, "truncated": 6, "final_mask": 7,
    "final_obs": 8, "seeds": 9, "seed_mask": 10, "reset_mask": 11, "index": 12, "state": 13, "frames": 14,
    "frame_size": 15, "success": 16, "collided": 17, "sim_unstable": 18, "displacement_cm": 19,
    "clearance_cm": 20, "shape_error_cm2": 21, "max_slope_rad": 22, "exact_model": 23,
}  # fmt: skip
ROLE_NAMES = {v: k for k, v in ROLES.items()}

#: The outcome roles: the info keys of the single environment.
OUTCOME_KEYS = ("success", "collided", "sim_unstable", "displacement_cm", "clearance_cm", "shape_error_cm2", "max_slope_rad")


def outcomes_of(arrays: dict) -> dict:
    """The outcome arrays of a reply as the native vector env reports them (``fidelity``: the
    model of each step's steepest shape, by name)."""
    out = {k: arrays[k].copy() for k in OUTCOME_KEYS}
    out["fidelity"] = ["exact" if e else "small_slope" for e in arrays["exact_model"]]
    return out

U8, BOOL, U32, U64, F32, F64, JSON = 1, 2, 3, 4, 5, 6, 7
_NUMPY = {U8: np.dtype(np.uint8), BOOL: np.dtype(np.bool_), U32: np.dtype("<u4"), U64: np.dtype("<u8"), F32: np.dtype("<f4"), F64: np.dtype("<f8"), JSON: np.dtype(np.uint8)}


class Garbled(Exception):
    """A reply that is not a well-formed answer to the request sent."""


def _pad(n: int) -> bytes:
    return b"\0" * (-n % 8)


def section(role: str, dtype: int, dims: Sequence[int], data: bytes) -> bytes:
    """One encoded section (descriptor, dims, data, padding)."""
    head = SECTION.pack(ROLES[role], dtype, len(dims), 0) + struct.pack(f"<{len(dims)}I", *dims)
    return b"".join((head, _pad(len(head)), data, _pad(len(data))))


def array_section(role: str, dtype: int, values: np.ndarray) -> bytes:
    """A section of a numpy array (converted to the dtype, C order)."""
    a = np.ascontiguousarray(values, dtype=_NUMPY[dtype])
    return section(role, dtype, a.shape, a.tobytes())


def json_section(value: Any) -> bytes:
    """The ``meta`` section holding ``value`` as JSON."""
    text = json.dumps(value, allow_nan=False).encode()
    return section("meta", JSON, (len(text),), text)


def request(kind: str, request_id: int, group_id: int, client_id: int, num_envs: int, sections: Sequence[bytes], flags: int = 0) -> bytes:
    """An encoded request frame."""
    header = HEADER.pack(MAGIC, PROTOCOL_VERSION, KINDS[kind], flags, request_id, group_id, client_id, num_envs, len(sections), 0)
    return b"".join((header, *sections))


#: The dims of a section by its number of dimensions.
_DIMS = [struct.Struct(f"<{k}I") for k in range(5)]


def decode_reply(data: Union[bytes, bytearray], kind: str, request_id: int) -> tuple[bool, int, dict[str, Any]]:
    """``(is_error, num_envs, arrays by role)`` of a reply to request ``request_id`` of
    ``kind``; JSON sections come back parsed. The arrays are views of ``data`` (no copy:
    writable if ``data`` is a ``bytearray``). Raises ``Garbled`` for anything malformed."""
    if len(data) < HEADER.size:
        raise Garbled(f"a reply has at least {HEADER.size} bytes, got {len(data)}")
    magic, version, k, flags, rid, _gid, _cid, num_envs, count, reserved = HEADER.unpack_from(data, 0)
    if magic != MAGIC or version != PROTOCOL_VERSION:
        raise Garbled(f"not an inchworm v{PROTOCOL_VERSION} frame (magic {magic!r}, version {version})")
    if not flags & FLAG_REPLY or k != KINDS[kind] or rid != request_id:
        raise Garbled(f"reply of kind {k} to request {rid}, expected {kind} to {request_id}")
    if count > MAX_SECTIONS or reserved:
        raise Garbled(f"bad header ({count} sections)")
    pos, out, end = HEADER.size, {}, len(data)
    for _ in range(count):
        if pos + 4 > end:
            raise Garbled("truncated section")
        role, dtype, ndim, _ = SECTION.unpack_from(data, pos)
        dt, name = _NUMPY.get(dtype), ROLE_NAMES.get(role)
        if dt is None or ndim > 4 or name is None or pos + 4 + 4 * ndim > end:
            raise Garbled(f"bad section (role {role}, dtype {dtype}, {ndim} dimensions)")
        dims = _DIMS[ndim].unpack_from(data, pos + 4)
        pos += 4 + 4 * ndim
        pos += -pos % 8
        size = math.prod(dims) * dt.itemsize
        if pos + size > end:
            raise Garbled("truncated array data")
        if dtype == JSON:
            out[name] = json.loads(bytes(data[pos : pos + size]).decode())
        else:
            out[name] = np.ndarray(dims, dt, data, pos)
        pos += size + (-size % 8)
    if pos != end:
        raise Garbled(f"{end - pos} bytes after the last section")
    return bool(flags & FLAG_ERROR), num_envs, out
