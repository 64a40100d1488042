"""The dual-stream Q-network shared by all agents (a plain ``nn.Module``, no TensorDict).

One CNN reads the agent's field-of-view tensor, one MLP reads its goal/waypoint vector; the two
embeddings are concatenated and a Q-head maps them to one value per action. Every leading
dimension (batch, time, agents) is flattened into one batch, so the same weights serve any number
of agents (parameter sharing, CTDE).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import torch
from torch import nn

from panama.utils.validate import require_in, require_int

_ACTIVATIONS: dict[str, Callable[[], nn.Module]] = {
    "relu": nn.ReLU,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
}


@dataclass
class QNetConfig:
    """Architecture of the dual-stream Q-network (``model`` config group).

    Attributes:
        name: which network to build, a key of ``panama.models.MODELS``.
        conv_channels: output channels of each 3x3 conv layer of the spatial stream (kept small:
            a learning step costs three forward passes and one backward pass, on CPU).
        conv_strides: stride of each conv layer (same length as ``conv_channels``); stride 2
            halves the 15x15 view, which keeps the flattened embedding small.
        vector_hidden: hidden widths of the vector-stream MLP (its last width is the embedding).
        head_hidden: hidden widths of the merged Q-head before the final 5-action layer.
        activation: nonlinearity after every hidden layer (``relu``, ``elu``, ``leaky_relu``).
        vector_signs: also feed sign(vector) to the vector stream. The env scales offsets by
            1/max(H, W), so the next waypoint's direction is a +-1/32 input on a 32x32 map and
            +-1/161 on the warehouse; its sign carries the direction at any map size.
        num_actions: size of the categorical action space (0 stay, 1 up, 2 down, 3 left, 4 right).
    """

    name: str = "dual_stream"
    conv_channels: list[int] = field(default_factory=lambda: [16, 32, 32])
    conv_strides: list[int] = field(default_factory=lambda: [1, 2, 2])
    vector_hidden: list[int] = field(default_factory=lambda: [64, 64])
    head_hidden: list[int] = field(default_factory=lambda: [256])
    activation: str = "relu"
    vector_signs: bool = True
    num_actions: int = 5

    def __post_init__(self) -> None:
        if len(self.conv_channels) != len(self.conv_strides):
            raise ValueError("model.conv_channels and model.conv_strides must have equal lengths")
        if not self.conv_channels or not self.vector_hidden:
            raise ValueError("both streams need at least one layer")
        require_in("model.activation", self.activation, sorted(_ACTIVATIONS))
        require_int("model.num_actions", self.num_actions, 1)


def _conv_out(size: int, stride: int) -> int:
    """Side length after a 3x3 conv with padding 1."""
    return (size + 2 - 3) // stride + 1


class DualStreamQNet(nn.Module):
    """CNN over the spatial view + MLP over the vector, merged into a Q-head.

    Args:
        cfg: the architecture.
        spatial_shape: (C, V, V) of one agent's spatial observation (4, 15, 15 by default).
        vector_dim: length of one agent's vector observation (3 + 2k = 13 by default).

    Shapes:
        spatial (*L, C, V, V) float32, vector (*L, D) float32 -> q-values (*L, num_actions),
        for any leading dims *L (batch, time, agents).
    """

    def __init__(self, cfg: QNetConfig, spatial_shape: tuple[int, int, int], vector_dim: int):
        super().__init__()
        act = _ACTIVATIONS[cfg.activation]
        channels, height, width = spatial_shape
        layers: list[nn.Module] = []
        for out_ch, stride in zip(cfg.conv_channels, cfg.conv_strides, strict=True):
            layers += [nn.Conv2d(channels, out_ch, 3, stride=stride, padding=1), act()]
            channels, height, width = out_ch, _conv_out(height, stride), _conv_out(width, stride)
        self.spatial = nn.Sequential(*layers, nn.Flatten())
        self.vector_signs = cfg.vector_signs
        vector_in = 2 * vector_dim if cfg.vector_signs else vector_dim
        self.vector = _mlp(vector_in, cfg.vector_hidden, act, final_act=True)
        merged = channels * height * width + cfg.vector_hidden[-1]
        self.head = _mlp(merged, cfg.head_hidden, act, final_act=True)
        hidden = cfg.head_hidden[-1] if cfg.head_hidden else merged
        self.q_out = nn.Linear(hidden, cfg.num_actions)
        self.spatial_shape = tuple(spatial_shape)
        self.vector_dim = vector_dim
        self.reset_parameters()
        # NHWC convolutions: oneDNN's bf16 kernels run 1.5-1.7x faster on them than on NCHW
        # (batch 256-1024, benchmarks/bench_train.py); the same layout suits CUDA tensor cores.
        self.spatial.to(memory_format=torch.channels_last)

    def reset_parameters(self) -> None:
        """Kaiming-uniform weights (ReLU gain) and zero biases on every conv/linear layer."""
        for module in self.modules():
            if isinstance(module, nn.Conv2d | nn.Linear):
                nn.init.kaiming_uniform_(module.weight, nonlinearity="relu")
                nn.init.zeros_(module.bias)

    def forward(self, spatial: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
        lead = spatial.shape[: -len(self.spatial_shape)]
        s = spatial.reshape(-1, *self.spatial_shape)  # (L, C, V, V), stored NHWC
        s = s.contiguous(memory_format=torch.channels_last)
        v = vector.reshape(-1, self.vector_dim)  # (L, D)
        if self.vector_signs:
            v = torch.cat([v, torch.sign(v)], dim=-1)  # (L, 2D)
        z = self.head(torch.cat([self.spatial(s), self.vector(v)], dim=-1))  # (L, hidden)
        q = self.q_out(z)  # (L, A)
        return q.reshape(*lead, q.shape[-1])


def _mlp(
    in_dim: int, widths: list[int], act: Callable[[], nn.Module], final_act: bool
) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, width in enumerate(widths):
        layers.append(nn.Linear(in_dim, width))
        if final_act or i < len(widths) - 1:
            layers.append(act())
        in_dim = width
    return nn.Sequential(*layers)
