"""Parity fixture for the model in Rust: onnxruntime's outputs on the ONNX file, for fixed inputs.

    python scripts/model_fixture.py [models/thesis-untrained [tests/fixtures/model_parity.json]]
    python scripts/model_fixture.py models/dl-velocity tests/fixtures/dl-velocity_parity.json

Reads ``MODEL.onnx`` and ``MODEL.safetensors`` (written together by ``training/export.py``), runs
onnxruntime on a few seeded inputs ``[1, 200, 9]`` (rounded to 6 decimals, the values stored), checks
that a NumPy forward pass over the weight file agrees (so the file holds what the ONNX graph
computes), and writes ``tests/fixtures/model_parity.json``: ``{model, onnx_sha256, cases: [{name,
input: [200][9], output: [n_out]}]}``. The Rust test (``tests/native/model_parity.rs``) and the wasm test
compare tract's outputs with these to 1e-4; CI needs no Python.
"""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import onnxruntime as ort

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "training"))
import weights_format  # noqa: E402


def inputs(window: int = 200, channels: int = 9) -> list[tuple[str, np.ndarray]]:
    rng = np.random.default_rng(20261213)
    t = np.arange(window)[:, None] / 100.0
    walk = np.concatenate([np.sin(2 * np.pi * 2.0 * t + np.arange(3)), 0.5 * np.cos(2 * np.pi * 1.0 * t + np.arange(3)),
                           np.ones((window, 3)) * [0.3, -1.2, 0.8]], axis=1)
    cases = [("standard_normal", rng.standard_normal((window, 9))),
             ("wide", 3.0 * rng.standard_normal((window, 9))),
             ("walk_like", walk + 0.1 * rng.standard_normal((window, 9)))]
    return [(n, np.round(x[:, :channels], 6).astype(np.float32)[None]) for n, x in cases]


def numpy_forward(w: dict[str, np.ndarray], x: np.ndarray, pool: int = 1) -> np.ndarray:
    """The thesis network over the weight file, in NumPy (float64): an independent reference."""
    h = x[0].astype(np.float64)  # [T, C]
    for i in range(1, 5):
        k, b = w[f"conv{i}.weight"].astype(np.float64), w[f"conv{i}.bias"].astype(np.float64)
        prev = np.vstack([np.zeros((1, h.shape[1])), h[:-1]])  # causal: one zero step on the left
        y = prev @ k[:, :, 0].T + h @ k[:, :, 1].T + b
        h = np.where(y > 0, y, np.expm1(np.minimum(y, 0)))
    if pool > 1:  # average of `pool` consecutive steps (AvgPool1d)
        h = h.reshape(h.shape[0] // pool, pool, h.shape[1]).mean(axis=1)
    wi, wh, bl = (w[n].astype(np.float64) for n in ("lstm.weight_ih", "lstm.weight_hh", "lstm.bias"))
    n = wh.shape[1]
    hs, cs = np.zeros(n), np.zeros(n)
    sig = lambda v: 1 / (1 + np.exp(-v))  # noqa: E731
    for t in range(h.shape[0]):
        g = wi @ h[t] + wh @ hs + bl
        i_, f_, g_, o_ = sig(g[:n]), sig(g[n:2 * n]), np.tanh(g[2 * n:3 * n]), sig(g[3 * n:])
        cs = f_ * cs + i_ * g_
        hs = o_ * np.tanh(cs)
    return w["dense.weight"].astype(np.float64) @ hs + w["dense.bias"]


def main() -> None:
    base = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "models" / "thesis-untrained"
    onnx_path, w_path = base.with_suffix(".onnx"), base.with_suffix(".safetensors")
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    weights, meta = weights_format.decode(w_path.read_bytes())
    window, channels, pool = int(meta["window"]), int(meta["channels"]), int(meta.get("pool", "1"))
    cases = []
    for name, x in inputs(window, channels):
        y = sess.run(None, {"imu": x})[0][0]
        ref = numpy_forward(weights, x, pool)
        err = float(np.max(np.abs(ref - y)))
        assert err < 1e-5, f"{name}: the weight file disagrees with the ONNX graph by {err}"
        print(f"{name}: onnxruntime {y.tolist()}, numpy over the weight file max |diff| {err:.2e}")
        cases.append({"name": name, "input": [[float(v) for v in row] for row in x[0]],
                      "output": [float(v) for v in y]})
    fixture = {"model": f"models/{w_path.name}", "onnx": f"models/{onnx_path.name}",
               "onnx_sha256": hashlib.sha256(onnx_path.read_bytes()).hexdigest(),
               "onnxruntime": ort.__version__, "tolerance": 1e-4, "cases": cases}
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "tests" / "fixtures" / "model_parity.json"
    out.write_text(json.dumps(fixture, separators=(",", ":")) + "\n")
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
