"""Export a thesis model: ONNX, the project's weight file for Rust, and the metadata JSON.

``train.py`` calls :func:`export` for trained models. ``--untrained`` exports a freshly initialised, seeded model
(optionally moved a few Adam steps on random data with ``--steps``). That model is an UNTRAINED
PARITY FIXTURE: it checks that tract (Rust) computes what onnxruntime computes on the ONNX file;
it is not a navigation model and its outputs mean nothing.

    python training/export.py --untrained --seed 9 --steps 3 --out models/thesis-untrained

writes ``models/thesis-untrained.onnx``, ``.safetensors`` and ``.json``.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from thesis_model import (CHANNELS, CONV_CHANNELS, DROPOUT, HIDDEN, KERNEL, WINDOW,  # noqa: E402
                          CnnLstm, ThesisModel, folded_parameter_count)
import weights_format  # noqa: E402

CHANNEL_ORDER = ["acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z", "mag_x", "mag_y", "mag_z"]


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def untrained_model(seed: int, steps: int, n_out: int) -> ThesisModel:
    """A seeded model, moved ``steps`` Adam steps (lr 1e-4, batch 128, RMSE) on random data."""
    torch.manual_seed(seed)
    model = ThesisModel(n_out)
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    g = torch.Generator().manual_seed(seed + 1)
    model.train()
    for _ in range(steps):
        x = torch.randn(128, WINDOW, CHANNELS, generator=g)
        y = torch.randn(128, n_out, generator=g)
        loss = torch.sqrt(torch.mean((model(x) - y) ** 2))
        opt.zero_grad()
        loss.backward()
        opt.step()
    return model.eval()


UNITS = {"acc": "m/s^2", "gyr": "rad/s", "mag": "uT"}


def export(model: CnnLstm, out: Path, info: dict) -> None:
    """Writes ``out.onnx``, ``out.safetensors`` and ``out.json``. ``info``: ``status``, ``rate_hz``,
    ``window``, ``stride``, ``median_window``, ``channels`` (names), ``mean``/``std``
    (standardisation), ``output`` (names, semantics, description), ``training``, ``split``,
    ``data_version``, ``data_hash``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    model = model.eval()
    window, n_ch = info["window"], model.in_channels
    arch_name = "thesis-cnn-lstm" if (n_ch, model.pool) == (CHANNELS, 1) else "cnn-lstm"
    onnx_path = out.with_suffix(".onnx")
    dummy = torch.zeros(1, window, n_ch)
    torch.onnx.export(model, (dummy,), str(onnx_path), input_names=["imu"], output_names=["output"],
                      opset_version=17, dynamic_axes={"imu": {0: "batch"}, "output": {0: "batch"}},
                      dynamo=False)
    weights = weights_format.encode(weights_format.tensors_of(model), {
        "architecture": arch_name, "n_out": str(model.n_out), "window": str(window),
        "channels": str(n_ch), "pool": str(model.pool), "lstm_gates": "ifgo", "padding": "causal-left"})
    w_path = out.with_suffix(".safetensors")
    w_path.write_bytes(weights)
    names = info["channels"]
    meta = {
        "schema": "inertial-nav-model-metadata/1",
        "status": info["status"],
        "architecture": {
            "name": arch_name, "in_channels": n_ch, "conv_channels": [n_ch] + list(CONV_CHANNELS[1:]),
            "kernel": KERNEL, "padding": "causal-left (one zero step before each convolution)",
            "activation": "elu", "pool": model.pool, "dropout": DROPOUT, "lstm_units": HIDDEN,
            "n_out": model.n_out, "parameters": folded_parameter_count(model),
            "parameters_pytorch": sum(p.numel() for p in model.parameters()),
        },
        "input": {"shape": [1, window, n_ch], "layout": "[batch, time, channel]",
                  "frame": "device (Android/W3C: x right, y up the screen, z out of it)"},
        "rate_hz": info["rate_hz"], "window": window, "stride": info["stride"],
        "channels": names, "units": [UNITS[n[:3]] for n in names],
        "preprocessing": {
            "resampling": f"linear interpolation onto a {info['rate_hz']} Hz grid",
            "median_filter": {"kernel": info["median_window"], "centred": True},
            "standardisation": {"mean": info["mean"], "std": info["std"], "from": "training part only"}},
        "output": info["output"],
        "training": info["training"],
        "split": info["split"], "data_version": info["data_version"], "data_hash": info.get("data_hash"),
        "git_commit": git_commit(),
        "weights": {"file": w_path.name, "bytes": len(weights), "sha256": hashlib.sha256(weights).hexdigest(),
                    "crc32": f"{zlib.crc32(weights) & 0xFFFFFFFF:08x}"},
        "onnx": {"file": onnx_path.name, "opset": 17,
                 "sha256": hashlib.sha256(onnx_path.read_bytes()).hexdigest()},
    }
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {onnx_path}, {w_path} ({len(weights)} bytes), {out.with_suffix('.json')}")


def untrained_info(seed: int, steps: int, n_out: int) -> dict:
    """Metadata of the untrained parity fixture: placeholders, said so."""
    return {
        "status": "UNTRAINED PARITY FIXTURE: random weights, not a navigation model",
        "rate_hz": 100.0, "window": WINDOW, "stride": WINDOW, "median_window": 5,
        "channels": CHANNEL_ORDER, "mean": [0.0] * CHANNELS, "std": [1.0] * CHANNELS,
        "output": {"names": [f"y{i}" for i in range(n_out)], "semantics": "none",
                   "description": "placeholder: untrained, meaningless"},
        "training": {"optimizer": "adam", "lr": 1e-4, "batch": 128, "loss": "rmse", "seed": seed,
                     "steps": steps, "data": "random normal (no data set)"},
        "split": None, "data_version": None,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--untrained", action="store_true", required=True,
                   help="export a seeded untrained parity fixture (the only mode for now)")
    p.add_argument("--seed", type=int, default=9)
    p.add_argument("--steps", type=int, default=3, help="Adam steps on random data")
    p.add_argument("--n-out", type=int, default=2)
    p.add_argument("--out", type=Path, default=Path("models/thesis-untrained"))
    a = p.parse_args()
    export(untrained_model(a.seed, a.steps, a.n_out), a.out, untrained_info(a.seed, a.steps, a.n_out))


if __name__ == "__main__":
    main()
