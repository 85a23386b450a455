"""The thesis's step-length / displacement network, exactly as issue 9 states it.

Input ``[batch, 200, 9]`` (accelerometer, gyroscope, magnetometer; median-filtered and z-score
standardised upstream), four 1-D convolutions with kernel 2 and channels 9 -> 9 -> 18 -> 36 -> 72,
ELU after each, length kept at 200, dropout 0.25, one LSTM of 100 units, and a dense layer from
the LSTM's last hidden state.

Padding: kernel 2 keeps the length at 200 only with one padded step. We pad **one zero step on the
left** of every convolution (causal padding): output step ``t`` sees input steps ``t-1`` and ``t``,
so the network can run on a stream without looking ahead. The Rust graph (``src/model/arch.rs``)
does the same.

Parameter count with 2 outputs: 76,503 with the LSTM's two bias vectors folded into one
(``b_ih + b_hh``, as Keras and the thesis count them), 76,903 as PyTorch counts them (its LSTM keeps
``bias_ih`` and ``bias_hh``: 400 more).
"""
from __future__ import annotations

import torch
from torch import nn

WINDOW = 200
CHANNELS = 9
CONV_CHANNELS = (9, 9, 18, 36, 72)
KERNEL = 2
DROPOUT = 0.25
HIDDEN = 100


class CnnLstm(nn.Module):
    """Conv1d x4 (kernel 2, causal left padding, ELU) -> [AvgPool1d(pool)] -> Dropout -> LSTM(72->100)
    -> Linear(100->n_out).

    ``in_channels`` = 9, ``pool`` = 1 is the thesis's network (:class:`ThesisModel`). ``pool`` > 1
    averages ``pool`` consecutive steps after the convolutions, so that the LSTM sees a sequence
    ``pool`` times shorter (the generalising model: 6 channels, pool 4, 50 LSTM steps for a window
    of 200): training and inference cost fall with the LSTM's length.
    """

    def __init__(self, n_out: int = 2, in_channels: int = CHANNELS, pool: int = 1) -> None:
        super().__init__()
        self.n_out = n_out
        self.in_channels = in_channels
        self.pool = pool
        chans = (in_channels,) + CONV_CHANNELS[1:]
        convs = []
        for c_in, c_out in zip(chans[:-1], chans[1:]):
            convs.append(nn.Conv1d(c_in, c_out, KERNEL))
        self.convs = nn.ModuleList(convs)
        self.elu = nn.ELU(alpha=1.0)
        self.avg = nn.AvgPool1d(pool) if pool > 1 else None
        self.dropout = nn.Dropout(DROPOUT)
        self.lstm = nn.LSTM(CONV_CHANNELS[-1], HIDDEN, num_layers=1, batch_first=True)
        self.dense = nn.Linear(HIDDEN, n_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``x``: ``[batch, time, channels]`` -> ``[batch, n_out]``."""
        h = x.transpose(1, 2)  # [batch, channels, time] for Conv1d
        for conv in self.convs:
            h = nn.functional.pad(h, (KERNEL - 1, 0))  # one zero step on the left: causal
            h = self.elu(conv(h))
        if self.avg is not None:
            h = self.avg(h)
        h = self.dropout(h)
        h = h.transpose(1, 2)  # [batch, time, 72] for the batch_first LSTM
        _, (h_n, _) = self.lstm(h)
        return self.dense(h_n[-1])


class ThesisModel(CnnLstm):
    """The thesis's network: 9 channels, no pooling (the LSTM sees all 200 steps)."""

    def __init__(self, n_out: int = 2) -> None:
        super().__init__(n_out, CHANNELS, 1)


def pytorch_parameter_count(model: nn.Module) -> int:
    """Parameters as PyTorch counts them (the LSTM's two bias vectors separately)."""
    return sum(p.numel() for p in model.parameters())


def folded_parameter_count(model: CnnLstm) -> int:
    """Parameters with the LSTM's ``bias_ih`` and ``bias_hh`` folded into one vector (the thesis's count)."""
    return pytorch_parameter_count(model) - model.lstm.bias_hh_l0.numel()


def weight_and_bias_counts(model: CnnLstm) -> tuple[int, int]:
    """(weights, biases) with the LSTM biases folded: 75,966 and 537 for 2 outputs."""
    weights = sum(p.numel() for n, p in model.named_parameters() if "weight" in n)
    biases = folded_parameter_count(model) - weights
    return weights, biases
