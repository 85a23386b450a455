"""Train a CNN-LSTM on a data set written by ``inav dataset``, keep the epoch with the lowest
validation loss, and export it (ONNX, the weight file for Rust, the metadata JSON).

Two models (``--model``):

* ``thesis``: the thesis's network (9 channels, no pooling, LSTM over all 200 steps), for
  ``--target heading`` data sets: outputs ``(cos θ, sin θ)`` of the walking heading. The method
  ``dl-heading``.
* ``velocity``: the generalising model (6 channels, what a browser has; average pooling by 4
  after the convolutions, so the LSTM sees 50 steps), for ``--target velocity`` data sets:
  outputs the mean walking velocity over the window in the gravity-aligned frame whose yaw is the
  device's own forward heading (x forward, y left, m/s). The method ``dl-velocity``.
* ``velocity-speed``: the ``velocity`` network with a third output, the walking speed over the
  window (the truth's path length over the window's duration), for ``--target velocity-speed``
  data sets. The same method: direction from the velocity, length from the speed.

Seeded (``--seed``: initialisation, batch order, dropout), 2 threads by default, a tqdm progress
bar per epoch; Adam, RMSE loss, batches of 128 (the thesis's); the learning rate is ``--lr``.

    python training/train.py --data out/ds/b1-velocity --model velocity --epochs 40 --out out/models/b1-velocity
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from thesis_model import CnnLstm  # noqa: E402
import export  # noqa: E402

MODELS = {
    # name: (in_channels, pool, expected target, output names, output semantics)
    "thesis": (9, 1, "heading", ["cos_heading", "sin_heading"],
               "heading-cos-sin: (cos, sin) of the walking heading over the window, counter-clockwise "
               "from east in the truth frame of the training data (IPIN: east-north-up)"),
    "velocity": (6, 4, "velocity-attitude-frame", ["v_forward_mps", "v_left_mps"],
                 "velocity-yaw-frame: mean horizontal walking velocity over the window, m/s, in the "
                 "gravity-aligned frame whose yaw is the device's forward heading (x forward, y left)"),
    "velocity-speed": (6, 4, "velocity-speed", ["v_forward_mps", "v_left_mps", "speed_mps"],
                       "velocity-speed-yaw-frame: the velocity-yaw-frame outputs and, third, the walking "
                       "speed over the window (path length over duration, m/s); the method takes the "
                       "direction from the velocity and the length from the speed"),
}


def load_part(d: Path, part: str) -> tuple[np.ndarray, np.ndarray]:
    return np.load(d / f"{part}_x.npy"), np.load(d / f"{part}_y.npy")


def rmse(model: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, batch: int = 512) -> float:
    model.eval()
    se, n = 0.0, 0
    with torch.no_grad():
        for i in range(0, len(x), batch):
            p = model(x[i:i + batch])
            se += float(torch.sum((p - y[i:i + batch]) ** 2))
            n += p.numel()
    return (se / max(n, 1)) ** 0.5


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, required=True, help="folder written by `inav dataset`")
    p.add_argument("--model", choices=sorted(MODELS), required=True)
    p.add_argument("--epochs", type=int, default=40)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--patience", type=int, default=10, help="stop after this many epochs without a better validation loss")
    p.add_argument("--out", type=Path, required=True, help="output path stem (writes .onnx, .safetensors, .json)")
    a = p.parse_args()

    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    in_ch, pool, target, out_names, semantics = MODELS[a.model]
    manifest = json.loads((a.data / "manifest.json").read_text())
    settings = manifest["settings"]
    if settings["target"] != target:
        sys.exit(f"{a.data}: target {settings['target']!r}, model {a.model} needs {target!r}")
    xtr, ytr = load_part(a.data, "train")
    xva, yva = load_part(a.data, "val")
    if xtr.shape[2] != in_ch:
        sys.exit(f"{a.data}: {xtr.shape[2]} channels, model {a.model} takes {in_ch}")
    xtr, ytr, xva, yva = (torch.from_numpy(v) for v in (xtr, ytr, xva, yva))
    model = CnnLstm(n_out=ytr.shape[1], in_channels=in_ch, pool=pool)
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    g = torch.Generator().manual_seed(a.seed)
    best = (float("inf"), -1, None)
    history = []
    t0 = time.time()
    for epoch in range(a.epochs):
        model.train()
        order = torch.randperm(len(xtr), generator=g)
        bar = tqdm(range(0, len(xtr), a.batch), desc=f"epoch {epoch + 1}/{a.epochs}", leave=False, mininterval=5)
        for i in bar:
            idx = order[i:i + a.batch]
            loss = torch.sqrt(torch.mean((model(xtr[idx]) - ytr[idx]) ** 2))
            opt.zero_grad()
            loss.backward()
            opt.step()
            bar.set_postfix(rmse=f"{float(loss.detach()):.4f}")
        tr, va = rmse(model, xtr, ytr), rmse(model, xva, yva)
        history.append({"epoch": epoch + 1, "train_rmse": round(tr, 5), "val_rmse": round(va, 5)})
        print(f"epoch {epoch + 1}: train RMSE {tr:.4f}, val RMSE {va:.4f} ({time.time() - t0:.0f} s)", flush=True)
        if va < best[0]:
            best = (va, epoch + 1, {k: v.clone() for k, v in model.state_dict().items()})
        elif epoch + 1 - best[1] >= a.patience:
            break
    model.load_state_dict(best[2])
    stats = manifest["standardization"]
    info = {
        "status": f"TRAINED on experiment {manifest['experiment']} of training/split.json ({a.model} model)",
        "rate_hz": settings["rate_hz"], "window": settings["window"], "stride": settings["stride"],
        "median_window": settings["median_window"],
        "channels": manifest["channel_names"],
        "mean": stats["mean"], "std": stats["std"],
        "output": {"names": out_names, "semantics": semantics.split(":")[0], "description": semantics},
        "training": {"optimizer": "adam", "lr": a.lr, "batch": a.batch, "loss": "rmse", "seed": a.seed,
                     "epochs_run": len(history), "best_epoch": best[1], "best_val_rmse": round(best[0], 5),
                     "patience": a.patience, "threads": a.threads, "seconds": round(time.time() - t0),
                     "torch": torch.__version__, "history": history,
                     "windows": {"train": len(xtr), "val": len(xva)}},
        "split": {"file": "training/split.json", "experiment": manifest["experiment"]},
        "data_version": manifest["data_version"], "data_hash": manifest["data_hash"],
    }
    export.export(model, a.out, info)


if __name__ == "__main__":
    main()
