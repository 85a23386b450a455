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
* ``velocity-speed-var``: ``velocity-speed``, trained exactly as above, with a fourth output
  fitted afterwards: the natural log of the speed's variance (m²/s²), so that the network
  states its own uncertainty per window (TLIO's idea). Training the variance jointly, by a
  Gaussian negative log-likelihood (NLL) on the same trunk, destabilised it here (validation
  RMSE 0.30-0.62 against 0.22). So the trunk and the three means are frozen at their best
  epoch, and one more row of the last linear layer (101 numbers: ``ln σ² = w·h + c`` on the
  LSTM's last state) is fitted by the NLL ``½(ln σ² + r²/σ²)`` of the speed's residual ``r`` on
  the **validation** windows: the training windows' residuals are smaller than unseen walks'
  (overfit), so a variance fitted on them would be too small. The NLL is convex in the row;
  L-BFGS, weight decay 1e-3. ``fused-dl`` weighs each window's speed by it.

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
    "velocity-speed-var": (6, 4, "velocity-speed", ["v_forward_mps", "v_left_mps", "speed_mps"],
                           "velocity-speed-var-yaw-frame: the velocity-speed-yaw-frame outputs and, fourth "
                           "(ln_speed_var_m2ps2), the natural log of the speed's predicted variance (m^2/s^2), "
                           "a head fitted by Gaussian negative log-likelihood on the validation windows"),
}

# Bounds of the predicted log variance: σ from 2.5 mm/s to 7 m/s (the Rust side clamps the same).
LOGVAR_MIN, LOGVAR_MAX = -12.0, 4.0


def hidden(model: CnnLstm, x: torch.Tensor, batch: int = 512) -> torch.Tensor:
    """The LSTM's last state (what the dense layer reads), eval mode."""
    model.eval()
    saved = model.dense
    model.dense = torch.nn.Identity()
    try:
        with torch.no_grad():
            return torch.cat([model(x[i:i + batch]) for i in range(0, len(x), batch)])
    finally:
        model.dense = saved


def speed_nll(lv: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
    lv = torch.clamp(lv, LOGVAR_MIN, LOGVAR_MAX)
    return 0.5 * torch.mean(lv + r * r * torch.exp(-lv))


def add_variance_head(model: CnnLstm, xva: torch.Tensor, yva: torch.Tensor, xtr: torch.Tensor,
                      ytr: torch.Tensor) -> tuple[CnnLstm, dict]:
    """A copy of ``model`` with one more output, ln σ² of its last (speed) output, fitted on the
    validation windows with everything else frozen; with its calibration on both parts."""
    n = model.n_out
    out = CnnLstm(n_out=n + 1, in_channels=model.in_channels, pool=model.pool)
    sd = {k: v.clone() for k, v in model.state_dict().items()}
    w, b = sd.pop("dense.weight"), sd.pop("dense.bias")
    out.load_state_dict(sd, strict=False)
    hva, htr = hidden(model, xva), hidden(model, xtr)
    with torch.no_grad():
        rva = hva @ w[n - 1] + b[n - 1] - yva[:, n - 1]
        rtr = htr @ w[n - 1] + b[n - 1] - ytr[:, n - 1]
    row = torch.zeros(w.shape[1], requires_grad=True)
    c = torch.tensor(float(torch.log(torch.mean(rva * rva))), requires_grad=True)
    opt = torch.optim.LBFGS([row, c], max_iter=500, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = speed_nll(hva @ row + c, rva) + 1e-3 * torch.sum(row * row)
        loss.backward()
        return loss

    opt.step(closure)
    with torch.no_grad():
        out.dense.weight.copy_(torch.cat([w, row.detach()[None]]))
        out.dense.bias.copy_(torch.cat([b, c.detach()[None]]))

    def calib(h: torch.Tensor, r: torch.Tensor) -> dict:
        with torch.no_grad():
            lv = torch.clamp(h @ row + c, LOGVAR_MIN, LOGVAR_MAX)
            s = torch.exp(0.5 * lv)
            return {"nll": round(float(speed_nll(lv, r)), 4), "inside_1sigma": round(float(torch.mean((r.abs() <= s).float())), 3),
                    "inside_2sigma": round(float(torch.mean((r.abs() <= 2 * s).float())), 3),
                    "sd_p10_mps": round(float(torch.quantile(s, 0.1)), 4), "sd_p50_mps": round(float(torch.median(s)), 4),
                    "sd_p90_mps": round(float(torch.quantile(s, 0.9)), 4), "rmse_mps": round(float(torch.sqrt(torch.mean(r * r))), 4)}

    info = {"fitted_on": "validation windows (trunk and means frozen)", "constant_only_nll":
            round(float(speed_nll(torch.full_like(rva, float(torch.log(torch.mean(rva * rva)))), rva)), 4),
            "val": calib(hva, rva), "train": calib(htr, rtr)}
    return out, info


def parse_augment(spec: str) -> dict:
    """``--augment``: comma-separated ``name[=value]`` items (values in the units named), e.g.
    ``tilt=45,gyro-bias=0.01``. Unknown names are refused."""
    defaults = {"tilt": 45.0, "roll": 5.0, "gyro-bias": 0.01, "accel-bias": 0.1, "accel-noise": 0.05,
                "gyro-noise": 0.005, "warp": 0.8, "amp": 1.25, "speed-warp": 1.3, "p": 0.5}
    out = {}
    for item in filter(None, (t.strip() for t in spec.split(","))):
        name, _, value = item.partition("=")
        if name not in defaults:
            sys.exit(f"--augment: unknown item {name!r} (known: {', '.join(defaults)})")
        out[name] = float(value) if value else defaults[name]
    return out


def rotation_xy(pitch: torch.Tensor, roll: torch.Tensor) -> torch.Tensor:
    """Per-window rotation matrices (B, 3, 3): about the device's x axis by ``pitch`` then its y
    axis by ``roll`` (rad). Neither moves the azimuth of the device's forward (y) axis much, so
    the target, in the frame whose yaw is the device's, stays as it is."""
    cp, sp, cr, sr = torch.cos(pitch), torch.sin(pitch), torch.cos(roll), torch.sin(roll)
    one, zero = torch.ones_like(pitch), torch.zeros_like(pitch)
    rx = torch.stack([one, zero, zero, zero, cp, -sp, zero, sp, cp], -1).view(-1, 3, 3)
    ry = torch.stack([cr, zero, sr, zero, one, zero, -sr, zero, cr], -1).view(-1, 3, 3)
    return ry @ rx


def window_stride(x: torch.Tensor, walk: torch.Tensor) -> int | None:
    """The samples between consecutive windows of one walk (``inav dataset``'s stride; the
    training part's may differ from the manifest's, ``--train-stride``): the shift at which the
    first consecutive pairs overlap, the most common one; None when no pair does."""
    t = x.shape[1]
    found = []
    for i in torch.nonzero(walk[1:] == walk[:-1]).flatten()[:20].tolist():
        found += [s for s in range(1, t) if torch.allclose(x[i, s:], x[i + 1, :t - s], atol=1e-5)][:1]
    return max(set(found), key=found.count) if found else None


def extended(x: torch.Tensor, sources: list) -> tuple[torch.Tensor, torch.Tensor]:
    """Each window (N, T, C) with the next T/2 samples of its walk appended (N, 1.5·T, C), taken
    from the first later window that holds them where the windows between continue this one
    (same walk, overlapping samples equal), else the window's last sample repeated; and whether
    it continued (N,) (``speed-warp`` keeps k ≤ 1 where it did not)."""
    n, t, c = x.shape
    h = t // 2
    ext = torch.empty((n, t + h, c))
    ext[:, :t] = x
    ext[:, t:] = x[:, -1:, :]
    cont = torch.zeros(n, dtype=torch.bool)
    walk = torch.tensor(sum(([i] * int(k) for i, (_, k) in enumerate(sources)), []))
    assert len(walk) == n, f"{len(walk)} windows in the sources, {n} in the part"
    stride = window_stride(x, walk)
    if stride is None:
        return ext, cont
    m = -(-h // stride)  # windows ahead: m·stride ≥ T/2
    off = t - m * stride  # where window i's end falls in window i + m
    if off < 0 or n <= m:
        return ext, cont
    same = (walk[m:] == walk[:-m]) & torch.all(torch.isclose(x[:-m, m * stride:], x[m:, :off], atol=1e-5).flatten(1), dim=1)
    idx = torch.nonzero(same).flatten()
    ext[idx, t:] = x[idx + m, off:off + h]
    cont[idx] = True
    return ext, cont


def resample(x: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
    """``x`` (B, S, C) read at fractional sample positions ``pos`` (B, T), linearly."""
    lo = pos.floor().long().clamp(0, x.shape[1] - 2)
    f = (pos - lo.float())[:, :, None]
    at = lambda idx: torch.gather(x, 1, idx[:, :, None].expand(-1, -1, x.shape[2]))
    return at(lo) * (1 - f) + at(lo + 1) * f


def augment(x: torch.Tensor, y: torch.Tensor, aug: dict, mean: torch.Tensor, std: torch.Tensor,
            g: torch.Generator, ext: tuple[torch.Tensor, torch.Tensor] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """A training batch (B, T, 6 standardised channels: accel m/s², gyro rad/s in the device
    frame; targets v_forward, v_left, speed m/s) augmented in physical units, each item applied
    to a window with probability ``p``:

    * ``tilt`` (deg): the phone held at another pitch, uniform in ±tilt, and roll, normal σ
      ``roll`` (deg), both signals rotated (the buildings' phones are held ~50° and ~0° pitched);
    * ``gyro-bias`` (rad/s), ``accel-bias`` (m/s²): a constant per window and axis, normal σ;
    * ``gyro-noise`` (rad/s), ``accel-noise`` (m/s²): white, normal σ per sample;
    * ``amp`` (a factor r): the motion's amplitude times a factor log-uniform in [1/r, r] (the
      acceleration about its window mean, and the rotation rates), the speed kept: another
      phone's filtering, another walker's gait;
    * ``speed-warp`` (a factor r): the same motion played k times as fast, k log-uniform in
      [1/r, r]: the window drawn from k·T samples of the walk (the next window's samples after
      it where k > 1; ``ext`` holds them), rotation rates times k, the acceleration about gravity
      (the window mean) times k², velocities times k. It widens the training set's speeds (the
      museum's walkers span 0.88-1.02 m/s, p25-p75, the mall's 0.92-1.32 m/s);
    * ``warp`` (the slowest factor k): the walk slowed by k uniform in [warp, 1]: the window's
      middle k·T samples stretched over T, rates and velocities times k.
    """
    b, t, _ = x.shape
    p = aug.get("p", 0.5)
    x = x * std + mean
    y = y.clone()

    def chosen() -> torch.Tensor:
        return (torch.rand(b, generator=g) < p).float()

    if "speed-warp" in aug and ext is not None:
        e = ext[0] * std + mean
        r = np.log(aug["speed-warp"])
        k = torch.exp(chosen() * (torch.rand(b, generator=g) * 2 - 1) * r)
        k = torch.where(ext[1], k, torch.clamp(k, max=1.0))
        xw = resample(e, torch.arange(t).float()[None, :] * k[:, None])
        am = xw[:, :, 0:3].mean(dim=1, keepdim=True)
        kk = k[:, None, None]
        x = torch.cat([am + (xw[:, :, 0:3] - am) * kk * kk, xw[:, :, 3:6] * kk], dim=2)
        y[:, :3] *= k[:, None]
    if "warp" in aug:
        k = 1.0 - chosen() * torch.rand(b, generator=g) * (1.0 - aug["warp"])
        # Sample positions in the original window: centred, spanning k·(T - 1).
        x = resample(x, (t - 1) / 2 + (torch.arange(t).float()[None, :] - (t - 1) / 2) * k[:, None])
        x[:, :, 3:6] *= k[:, None, None]
        y[:, :3] *= k[:, None]
    if "amp" in aug:
        f = torch.exp(chosen() * (torch.rand(b, generator=g) * 2 - 1) * np.log(aug["amp"]))[:, None, None]
        am = x[:, :, 0:3].mean(dim=1, keepdim=True)
        x = torch.cat([am + (x[:, :, 0:3] - am) * f, x[:, :, 3:6] * f], dim=2)
    if "tilt" in aug:
        on = chosen()
        pitch = on * (torch.rand(b, generator=g) * 2 - 1) * np.radians(aug["tilt"])
        roll = on * torch.randn(b, generator=g) * np.radians(aug.get("roll", 5.0))
        r = rotation_xy(pitch, roll).transpose(1, 2)
        x = torch.cat([x[:, :, 0:3] @ r, x[:, :, 3:6] @ r], dim=2)
    for name, lo_ch, per_sample in (("accel-bias", 0, False), ("gyro-bias", 3, False),
                                    ("accel-noise", 0, True), ("gyro-noise", 3, True)):
        if name in aug:
            shape = (b, t, 3) if per_sample else (b, 1, 3)
            x[:, :, lo_ch:lo_ch + 3] += chosen()[:, None, None] * aug[name] * torch.randn(shape, generator=g)
    return (x - mean) / std, y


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
    p.add_argument("--augment", default="", help="training-batch augmentation (velocity models), e.g. "
                   "'tilt=45,gyro-bias=0.01,warp=0.8' (see augment()); default none")
    a = p.parse_args()
    aug = parse_augment(a.augment)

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
    if aug and in_ch != 6:
        sys.exit("--augment: only the 6-channel velocity models (accel, gyro)")
    stats = manifest["standardization"]
    mean_t = torch.tensor(stats["mean"], dtype=torch.float32)
    std_t = torch.tensor(stats["std"], dtype=torch.float32)
    ga = torch.Generator().manual_seed(a.seed + 1000)
    ext = None
    if "speed-warp" in aug:
        ext = extended(xtr, manifest["parts"][0]["sources"])
        print(f"speed-warp: {int(ext[1].sum())} of {len(xtr)} windows continue", flush=True)
    best = (float("inf"), -1, None)
    history = []
    t0 = time.time()
    for epoch in range(a.epochs):
        model.train()
        order = torch.randperm(len(xtr), generator=g)
        bar = tqdm(range(0, len(xtr), a.batch), desc=f"epoch {epoch + 1}/{a.epochs}", leave=False, mininterval=5)
        for i in bar:
            idx = order[i:i + a.batch]
            xb, yb = xtr[idx], ytr[idx]
            if aug:
                xb, yb = augment(xb, yb, aug, mean_t, std_t, ga, None if ext is None else (ext[0][idx], ext[1][idx]))
            loss = torch.sqrt(torch.mean((model(xb) - yb) ** 2))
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
    variance = None
    if a.model == "velocity-speed-var":
        model, variance = add_variance_head(model, xva, yva, xtr, ytr)
        out_names = out_names + ["ln_speed_var_m2ps2"]
        print(f"variance head: {json.dumps(variance)}", flush=True)
    info = {
        "status": f"TRAINED on experiment {manifest['experiment']} of training/split.json ({a.model} model)",
        "rate_hz": settings["rate_hz"], "window": settings["window"], "stride": settings["stride"],
        "median_window": settings["median_window"],
        "channels": manifest["channel_names"],
        "mean": stats["mean"], "std": stats["std"],
        "output": {"names": out_names, "semantics": semantics.split(":")[0], "description": semantics},
        "training": {"optimizer": "adam", "lr": a.lr, "batch": a.batch, "loss": "rmse", "seed": a.seed,
                     "epochs_run": len(history), "best_epoch": best[1], "best_val_rmse": round(best[0], 5),
                     "patience": a.patience, **({"augment": aug} if aug else {}), "threads": a.threads, "seconds": round(time.time() - t0),
                     "torch": torch.__version__, "history": history,
                     "windows": {"train": len(xtr), "val": len(xva)},
                     **({"variance_head": variance} if variance else {})},
        "split": {"file": "training/split.json", "experiment": manifest["experiment"]},
        "data_version": manifest["data_version"], "data_hash": manifest["data_hash"],
    }
    export.export(model, a.out, info)


if __name__ == "__main__":
    main()
