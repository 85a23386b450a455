"""The project's weight file for Rust (``*.safetensors``): the safetensors layout, checked.

Layout (https://huggingface.co/docs/safetensors, written here by hand: no extra package):

* 8 bytes: little-endian u64 ``N``, the header's length;
* ``N`` bytes: a UTF-8 JSON object: for each tensor ``{"dtype": "F32", "shape": [...],
  "data_offsets": [begin, end]}`` (offsets into the data section), and ``"__metadata__"``, a
  string -> string map: ``format`` (``inertial-nav-weights``), ``format_version`` (``1``),
  ``architecture`` (``thesis-cnn-lstm``), ``n_out``, ``window``, ``channels``, ``lstm_gates``
  (``ifgo``: PyTorch's order), ``padding`` (``causal-left``), and ``crc32`` of the data section
  (8 lowercase hex digits) so that a corrupted file is caught at load time;
* the data section: every tensor as little-endian f32, row-major, in header order.

Tensors (PyTorch's layout; the LSTM's two bias vectors folded into one, ``b_ih + b_hh``):
``conv{1..4}.weight [out, in, 2]``, ``conv{1..4}.bias [out]``, ``lstm.weight_ih [400, 72]``,
``lstm.weight_hh [400, 100]``, ``lstm.bias [400]``, ``dense.weight [n_out, 100]``,
``dense.bias [n_out]``.
"""
from __future__ import annotations

import json
import struct
import zlib

import numpy as np

FORMAT = "inertial-nav-weights"
FORMAT_VERSION = "1"


def tensors_of(model) -> dict[str, np.ndarray]:
    """The model's tensors in the file's names and order (LSTM biases folded)."""
    sd = {k: v.detach().cpu().numpy().astype("<f4") for k, v in model.state_dict().items()}
    out: dict[str, np.ndarray] = {}
    for i in range(4):
        out[f"conv{i + 1}.weight"] = sd[f"convs.{i}.weight"]
        out[f"conv{i + 1}.bias"] = sd[f"convs.{i}.bias"]
    out["lstm.weight_ih"] = sd["lstm.weight_ih_l0"]
    out["lstm.weight_hh"] = sd["lstm.weight_hh_l0"]
    out["lstm.bias"] = (sd["lstm.bias_ih_l0"] + sd["lstm.bias_hh_l0"]).astype("<f4")
    out["dense.weight"] = sd["dense.weight"]
    out["dense.bias"] = sd["dense.bias"]
    return out


def encode(tensors: dict[str, np.ndarray], metadata: dict[str, str]) -> bytes:
    """The file's bytes."""
    data = b"".join(np.ascontiguousarray(t, dtype="<f4").tobytes() for t in tensors.values())
    header: dict = {}
    offset = 0
    for name, t in tensors.items():
        size = t.size * 4
        header[name] = {"dtype": "F32", "shape": list(t.shape), "data_offsets": [offset, offset + size]}
        offset += size
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, **metadata,
            "crc32": f"{zlib.crc32(data) & 0xFFFFFFFF:08x}"}
    header = {"__metadata__": meta, **header}
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)  # safetensors pads the header to 8 bytes
    return struct.pack("<Q", len(h)) + h + data


def decode(blob: bytes) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Tensors and metadata of a file written by :func:`encode` (checks the CRC)."""
    (n,) = struct.unpack("<Q", blob[:8])
    header = json.loads(blob[8:8 + n])
    data = blob[8 + n:]
    meta = header.pop("__metadata__")
    if f"{zlib.crc32(data) & 0xFFFFFFFF:08x}" != meta["crc32"]:
        raise ValueError("weights: CRC32 mismatch")
    tensors = {k: np.frombuffer(data[v["data_offsets"][0]:v["data_offsets"][1]], dtype="<f4").reshape(v["shape"])
               for k, v in header.items()}
    return tensors, meta
