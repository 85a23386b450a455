"""The training-batch augmentations of train.py (issue 32): what each does to a window and its target."""
import unittest

import numpy as np
import torch

from train import augment, extended, parse_augment

T = 200
MEAN = torch.tensor([0.0, 0.0, 9.81, 0.0, 0.0, 0.0])
STD = torch.tensor([1.0, 1.0, 1.0, 0.3, 0.3, 0.3])


def walk(n_windows: int, speed: float = 1.2, cadence_hz: float = 1.8, stride: int = T // 2) -> torch.Tensor:
    """A synthetic walk at 100 Hz cut into windows of T samples every `stride` (as `inav dataset`
    cuts them), standardised with MEAN/STD: vertical bounce at the cadence, a yaw rate wobble."""
    t = torch.arange((n_windows - 1) * stride + T) / 100.0
    acc = torch.stack([0.3 * torch.sin(np.pi * cadence_hz * t), 0.5 * torch.sin(2 * np.pi * cadence_hz * t + 1),
                       9.81 + 1.5 * torch.sin(2 * np.pi * cadence_hz * t)], 1)
    gyro = torch.stack([0.2 * torch.sin(2 * np.pi * cadence_hz * t), 0.1 * torch.cos(np.pi * cadence_hz * t),
                        0.3 * torch.sin(np.pi * cadence_hz * t)], 1)
    sig = (torch.cat([acc, gyro], 1) - MEAN) / STD
    x = torch.stack([sig[i * stride: i * stride + T] for i in range(n_windows)])
    y = torch.tensor([[speed, 0.0, speed]] * n_windows)
    return x, y


class AugmentTest(unittest.TestCase):
    def test_no_change_at_factor_one(self):
        x, y = walk(6)
        g = torch.Generator().manual_seed(1)
        ext = extended(x, [["walk", 6]])
        xa, ya = augment(x, y, parse_augment("speed-warp=1.0,p=1"), MEAN, STD, g, ext)
        self.assertLess(float((xa - x).abs().max()), 1e-4)
        self.assertTrue(torch.equal(ya, y))

    def test_windows_continue_within_a_walk_only(self):
        x, _ = walk(6)
        _, cont = extended(x, [["a", 3], ["b", 3]])
        # The last window of each walk has no next one in its walk.
        self.assertEqual(cont.tolist(), [True, True, False, True, True, False])

    def test_the_continuation_is_the_walk_at_any_stride(self):
        # Training windows every 25 samples (`--train-stride 25`): the appended half is the
        # walk's next T/2 samples, read from the window four ahead.
        x, _ = walk(12, stride=25)
        ext, cont = extended(x, [["walk", 12]])
        self.assertEqual(cont.tolist(), [True] * 8 + [False] * 4)
        self.assertTrue(torch.allclose(ext[0, T:], x[4, T - 100:], atol=1e-6))
        self.assertTrue(torch.allclose(ext[0, T + 25:], x[5, T - 100:T - 25], atol=1e-6))

    def test_speed_warp_scales_the_target_rates_and_the_motion(self):
        x, y = walk(40)
        g = torch.Generator().manual_seed(2)
        ext = extended(x, [["walk", 40]])
        xa, ya = augment(x, y, parse_augment("speed-warp=1.3,p=1"), MEAN, STD, g, ext)
        k = ya[:, 2] / y[:, 2]
        cont = ext[1]
        self.assertTrue(torch.all(k[cont] >= 1 / 1.3 - 1e-6) and torch.all(k[cont] <= 1.3 + 1e-6))
        self.assertTrue(torch.all(k[~cont] <= 1 + 1e-6), "a window with no continuation was sped up")
        self.assertGreater(float(k.max()), 1.1)
        self.assertLess(float(k.min()), 0.9)
        # Velocities scale with the speed; the rotation rates' spread by k; the acceleration
        # about gravity by k² (the same motion, faster); gravity stays.
        self.assertTrue(torch.allclose(ya[:, 0], y[:, 0] * k))
        phys, phys0 = xa * STD + MEAN, x * STD + MEAN
        for i in [int(k.argmax()), int(k.argmin())]:
            ki = float(k[i])
            self.assertAlmostEqual(float(phys[i, :, 5].std() / phys0[i, :, 5].std()), ki, delta=0.1 * ki)
            self.assertAlmostEqual(float(phys[i, :, 2].std() / phys0[i, :, 2].std()), ki * ki, delta=0.12 * ki * ki)
            self.assertAlmostEqual(float(phys[i, :, 2].mean()), 9.81, delta=0.1)

    def test_tilt_rotates_both_signals_and_keeps_their_norms(self):
        x, y = walk(8)
        g = torch.Generator().manual_seed(3)
        xa, ya = augment(x, y, parse_augment("tilt=45,p=1"), MEAN, STD, g)
        p, p0 = xa * STD + MEAN, x * STD + MEAN
        self.assertTrue(torch.allclose(p[:, :, :3].norm(dim=2), p0[:, :, :3].norm(dim=2), atol=1e-4))
        self.assertTrue(torch.allclose(p[:, :, 3:].norm(dim=2), p0[:, :, 3:].norm(dim=2), atol=1e-4))
        self.assertGreater(float((p[:, :, 1] - p0[:, :, 1]).abs().max()), 1.0, "gravity did not move to y")
        self.assertTrue(torch.equal(ya, y))

    def test_unknown_items_are_refused(self):
        with self.assertRaises(SystemExit):
            parse_augment("tilt=45,wobble=2")


if __name__ == "__main__":
    unittest.main()
