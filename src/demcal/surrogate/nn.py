"""Neural-network surrogate: a ReLU MLP from unit-scaled (e, mu_s, mu_r, Bo) to the AoR.

The network predicts the standardised AoR, z = (AoR - mean) / std (mean and std of the training
rows), and is trained with Adam on the L1 loss mean |z - z_hat| (the graded metric is the MAE).
The architecture search trains one model per (hidden layers, neurons) pair drawn from
layers 2..15 x neurons 5..15 and keeps the one with the lowest held-out MAE in degrees.
Every model is seeded (init and batch order), so the same inputs give the same model.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass

import joblib
import numpy as np
import torch
from torch import nn

from demcal.io import write_bytes_atomic
from demcal.surrogate.dataset import Dataset, regression_metrics

LAYERS = range(2, 16)
NEURONS = range(5, 16)
FORMAT = "demcal-nn/1"


def build_mlp(n_inputs: int, layers: int, neurons: int) -> nn.Sequential:
    """`layers` hidden Linear+ReLU blocks of width `neurons`, then a linear output."""
    blocks: list[nn.Module] = []
    width = n_inputs
    for _ in range(layers):
        blocks += [nn.Linear(width, neurons), nn.ReLU()]
        width = neurons
    blocks.append(nn.Linear(width, 1))
    return nn.Sequential(*blocks)


@dataclass
class NNSurrogate:
    """A trained MLP with its output scaling; `predict` takes unit-scaled inputs (n, 4)."""

    net: nn.Sequential
    layers: int
    neurons: int
    y_mean: float
    y_std: float
    init_seed: int

    def predict(self, x_unit: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            z = self.net(torch.as_tensor(np.asarray(x_unit, dtype=np.float32)))
        return z.numpy()[:, 0].astype(np.float64) * self.y_std + self.y_mean

    def to_bytes(self, extra: dict | None = None) -> bytes:
        """state_dict + architecture + scaling, loadable with `torch.load(weights_only=True)`."""
        buffer = io.BytesIO()
        torch.save(
            {
                "format": FORMAT,
                "state_dict": self.net.state_dict(),
                "layers": self.layers,
                "neurons": self.neurons,
                "y_mean": self.y_mean,
                "y_std": self.y_std,
                "init_seed": self.init_seed,
                **(extra or {}),
            },
            buffer,
        )
        return buffer.getvalue()

    def save(self, path, extra: dict | None = None) -> None:
        write_bytes_atomic(path, self.to_bytes(extra))


def load_nn(path) -> tuple[NNSurrogate, dict]:
    """Load a saved NN surrogate; returns the model and the saved dictionary (bounds etc.)."""
    saved = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(saved, dict) or saved.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} model file")
    net = build_mlp(4, saved["layers"], saved["neurons"])
    net.load_state_dict(saved["state_dict"])
    net.eval()
    model = NNSurrogate(
        net, saved["layers"], saved["neurons"], saved["y_mean"], saved["y_std"], saved["init_seed"]
    )
    return model, saved


def train_mlp(
    x_train: np.ndarray,
    y_train: np.ndarray,
    layers: int,
    neurons: int,
    *,
    epochs: int = 50,
    batch_size: int = 32,
    seed: int = 0,
    learning_rate: float = 1e-3,
) -> NNSurrogate:
    """Train one MLP with Adam on the L1 loss of the standardised AoR; seeded init and batches."""
    torch.manual_seed(seed)
    y_mean = float(np.mean(y_train))
    y_std = float(np.std(y_train)) or 1.0
    x = torch.as_tensor(np.asarray(x_train, dtype=np.float32))
    z = torch.as_tensor(((np.asarray(y_train) - y_mean) / y_std).astype(np.float32))[:, None]
    net = build_mlp(x.shape[1], layers, neurons)
    # fused: one update kernel for all tensors; ~3x faster than the per-tensor loop on these
    # tiny CPU nets, where the step is pure overhead
    optimiser = torch.optim.Adam(net.parameters(), lr=learning_rate, fused=True)
    loss_fn = nn.L1Loss()
    generator = torch.Generator().manual_seed(seed)
    net.train()
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=generator)
        for start in range(0, len(x), batch_size):
            batch = order[start : start + batch_size]
            optimiser.zero_grad()
            loss = loss_fn(net(x[batch]), z[batch])
            loss.backward()
            optimiser.step()
    net.eval()
    return NNSurrogate(net, layers, neurons, y_mean, y_std, seed)


def search_plan(search_size: int, seed: int) -> list[tuple[int, int, int]]:
    """(layers, neurons, init seed) per model: a seeded subset of the 14 x 11 grid, or all of it
    followed by seeded repeats with fresh init seeds when `search_size` exceeds 154."""
    grid = [(a, b) for a in LAYERS for b in NEURONS]
    rng = np.random.default_rng(seed)
    picks: list[tuple[int, int]] = []
    while len(picks) < search_size:
        order = rng.permutation(len(grid))
        picks += [grid[i] for i in order[: search_size - len(picks)]]
    return [(a, b, seed + i) for i, (a, b) in enumerate(picks)]


def _fit_and_score(data: Dataset, layers: int, neurons: int, init_seed: int, options: dict):
    """One search entry (runs in a worker process when threads > 1)."""
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    t0 = time.perf_counter()
    model = train_mlp(data.x_train, data.y_train, layers, neurons, seed=init_seed, **options)
    scores = regression_metrics(data.y_test, model.predict(data.x_test))
    row = {"layers": layers, "neurons": neurons, "init_seed": init_seed, **scores}
    return model, row | {"train_time": time.perf_counter() - t0}


def search_nn(
    data: Dataset,
    search_size: int,
    *,
    epochs: int = 50,
    batch_size: int = 32,
    seed: int = 0,
    threads: int = 1,
    learning_rate: float = 1e-3,
) -> tuple[NNSurrogate, dict]:
    """Architecture search; returns the best model and its metrics (held-out MAE, RMSE, table).

    The models are independent, so `threads` worker processes train them side by side, each
    with one torch thread (tiny nets gain nothing from intra-op threads); the result does not
    depend on `threads`.
    """
    start = time.perf_counter()
    torch.set_num_threads(1)  # also for the final predictions in this process
    torch.use_deterministic_algorithms(True)
    options = {"epochs": epochs, "batch_size": batch_size, "learning_rate": learning_rate}
    plan = search_plan(search_size, seed)
    if threads == 1:
        results = [_fit_and_score(data, a, b, s, options) for a, b, s in plan]
    else:
        fit = joblib.delayed(_fit_and_score)
        results = joblib.Parallel(n_jobs=threads, backend="loky")(
            fit(data, a, b, s, options) for a, b, s in plan
        )
    table = [row for _, row in results]
    # first minimum in plan order, so ties resolve the same way whatever `threads` is
    best = results[int(np.argmin([row["mae"] for row in table]))][0]
    pred = best.predict(data.x_test)
    metrics = {
        "method": "nn",
        **regression_metrics(data.y_test, pred),
        "architecture": {
            "layers": best.layers,
            "neurons": best.neurons,
            "init_seed": best.init_seed,
        },
        "search": table,
        "parity": {"true": data.y_test.tolist(), "predicted": pred.tolist()},
        "training_time": time.perf_counter() - start,
        "epochs": epochs,
        "batch_size": batch_size,
        "learning_rate": learning_rate,
        "seed": seed,
        "search_size": search_size,
    }
    return best, metrics
