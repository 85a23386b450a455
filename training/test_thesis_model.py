"""The thesis configuration's shapes and parameter counts (issue 9)."""
import unittest

import torch

from thesis_model import (CHANNELS, WINDOW, ThesisModel, folded_parameter_count,
                          pytorch_parameter_count, weight_and_bias_counts)


class ThesisModelTest(unittest.TestCase):
    def test_parameter_counts_with_two_outputs(self):
        m = ThesisModel(n_out=2)
        self.assertEqual(pytorch_parameter_count(m), 76_903)
        self.assertEqual(folded_parameter_count(m), 76_503)
        self.assertEqual(weight_and_bias_counts(m), (75_966, 537))

    def test_output_shape_and_length_kept(self):
        torch.manual_seed(0)
        m = ThesisModel(n_out=2).eval()
        x = torch.randn(3, WINDOW, CHANNELS)
        self.assertEqual(tuple(m(x).shape), (3, 2))
        h = x.transpose(1, 2)
        for conv in m.convs:
            h = conv(torch.nn.functional.pad(h, (1, 0)))
            self.assertEqual(h.shape[-1], WINDOW)

    def test_causal_padding(self):
        """Changing the last input step changes no convolution output before it."""
        torch.manual_seed(1)
        m = ThesisModel().eval()
        x = torch.randn(1, WINDOW, CHANNELS)
        y = x.clone()
        y[0, -1] += 1.0

        def convs(v):
            h = v.transpose(1, 2)
            for conv in m.convs:
                h = m.elu(conv(torch.nn.functional.pad(h, (1, 0))))
            return h

        torch.testing.assert_close(convs(x)[..., :-1], convs(y)[..., :-1])


if __name__ == "__main__":
    unittest.main()
