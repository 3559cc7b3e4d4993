"""Neural-network surrogate: an ensemble of ReLU MLPs from unit-scaled (e, mu_s, mu_r, Bo) to
the AoR.

The AoR rises steeply with mu_s, mu_r and Bo near 0 and flattens above; with `nn_inputs` 'log'
(the default) the nets see those three through log(u + 0.01)
(`demcal.surrogate.features.input_features`), to give the steep end the resolution it needs;
`studies/nn_variants.py` measures 'log' against 'linear' on a finished run (its results are
not kept as data in the repository). A forest does not care: its splits are invariant under
monotone maps.

Each network predicts the standardised AoR, or with `nn_trend` the standardised residual of a
least-squares polynomial trend (`demcal.surrogate.trend`, the forest's), z = (AoR - trend -
mean) / std (mean and std over the training rows), and is trained with Adam on the L1 loss
mean |z - z_hat| (the graded metric is the MAE). The default is no trend;
`studies/nn_variants.py` (`--variant '{"trend": "quadratic"}'`) measures the comparison on a
finished run (its results are not kept as data in the repository).
The architecture search trains one model per (hidden layers, neurons) pair drawn from
layers 2..15 x neurons 5..15 on the training part and ranks them by their MAE on the
validation part; the best `ensemble_size` form the ensemble, except models whose validation
MAE exceeds both MEMBER_MAE_FACTOR x the best one's and the best one's + MEMBER_MAE_SLACK deg (a
deep narrow net that did not train would spoil both the mean and the spread). If fewer than
min(3, ensemble_size) are left, the best architecture is trained again with new init seeds to
fill the ensemble up (same filter), so the spread never rests on a single net. The ensemble's
prediction is the members' mean, its uncertainty their standard deviation (ddof 1): members
agree where the data pin the AoR down and disagree where they extrapolate. They are trained on
the same rows, though, and between and beyond them can agree and be wrong: with `nn_uncertainty`
'residual_gp' (the default) a Gaussian process fitted to the ensemble mean's residuals on the
training rows (`demcal.surrogate.residual_gp`) corrects the mean, m = m_ens + m_GP, and adds its
latent spread, s = sqrt(s_ens^2 + s_GP^2), which is small only where several rows agree (GP
hyperparameters from the validation part). The test part is used only for the reported error.
Every model is seeded (init and batch order), so the same inputs give the same ensemble.
"""

from __future__ import annotations

import io
import time
from dataclasses import dataclass

import joblib
import numpy as np
import torch
from torch import nn

from demcal.errors import ConfigError
from demcal.io import write_bytes_atomic
from demcal.surrogate.dataset import Dataset, regression_metrics
from demcal.surrogate.features import input_features
from demcal.surrogate.residual_gp import ResidualGP
from demcal.surrogate.settings import NNSettings
from demcal.surrogate.trend import fit_trend, trend_value

LAYERS = range(2, 16)
NEURONS = range(5, 16)
FORMAT = "demcal-nn/4"
#: Ensemble members have a validation MAE of at most this factor times the best model's, or at
#: most the best one's + this slack (deg), whichever is larger.
MEMBER_MAE_FACTOR = 2.0
MEMBER_MAE_SLACK = 0.5
#: Fewest members (when ensemble_size allows); missing ones are new seeds of the best net.
MIN_MEMBERS = 3
#: Init seeds of refill models: seed + REFILL_SEED + i (never a search model's seed).
REFILL_SEED = 100_000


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
    """A trained MLP with its output scaling and trend; `predict` takes unit-scaled inputs
    (n, 4)."""

    net: nn.Sequential
    layers: int
    neurons: int
    y_mean: float
    y_std: float
    init_seed: int
    trend: str = "none"
    trend_coef: tuple[float, ...] = (0.0,)
    inputs: str = "linear"

    def predict(self, x_unit: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            z = self.net(torch.as_tensor(input_features(x_unit, self.inputs)))
        residual = z.numpy()[:, 0].astype(np.float64) * self.y_std + self.y_mean
        return residual + trend_value(x_unit, self.trend, np.asarray(self.trend_coef))


@dataclass
class NNEnsemble:
    """Members ranked by validation MAE (member 0 is the best), the inputs they were fitted on
    (`support_unit`, for the support criterion of candidate selection) and the residual GP
    (None with `nn_uncertainty` 'ensemble')."""

    members: list[NNSurrogate]
    validation_mae: list[float]
    support_unit: np.ndarray
    residual_gp: ResidualGP | None = None

    def predict(self, x_unit: np.ndarray) -> np.ndarray:
        """Ensemble mean (deg)."""
        return self.predict_with_std(x_unit)[0]

    def screen(self, x_unit: np.ndarray) -> np.ndarray:
        """The best member alone: the cheap prediction a dense grid is screened with."""
        return self.members[0].predict(x_unit)

    def members_mean_std(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation (ddof 1; 0 for one member) over the members."""
        preds = np.stack([m.predict(x_unit) for m in self.members])
        std = preds.std(axis=0, ddof=1) if len(preds) > 1 else np.zeros(preds.shape[1])
        return preds.mean(axis=0), std

    def predict_with_std(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and uncertainty: the members' with the residual GP's correction and spread."""
        mean, std = self.members_mean_std(x_unit)
        if self.residual_gp is None:
            return mean, std
        correction, gp_std = self.residual_gp.predict(x_unit)
        return mean + correction, np.hypot(std, gp_std)

    def to_bytes(self, extra: dict | None = None) -> bytes:
        """Every member's state_dict, architecture and scaling, plus the support inputs;
        loadable with `torch.load(weights_only=True)`."""
        buffer = io.BytesIO()
        torch.save(
            {
                "format": FORMAT,
                "members": [
                    {
                        "state_dict": m.net.state_dict(),
                        "layers": m.layers,
                        "neurons": m.neurons,
                        "y_mean": m.y_mean,
                        "y_std": m.y_std,
                        "init_seed": m.init_seed,
                        "trend": m.trend,
                        "trend_coef": list(m.trend_coef),
                        "inputs": m.inputs,
                        "validation_mae": mae,
                    }
                    for m, mae in zip(self.members, self.validation_mae, strict=True)
                ],
                "support_unit": torch.as_tensor(np.asarray(self.support_unit, dtype=np.float64)),
                "residual_gp": None if self.residual_gp is None else self.residual_gp.as_dict(),
                **(extra or {}),
            },
            buffer,
        )
        return buffer.getvalue()

    def save(self, path, extra: dict | None = None) -> None:
        write_bytes_atomic(path, self.to_bytes(extra))


def load_nn(path) -> tuple[NNEnsemble, dict]:
    """Load a saved NN ensemble; returns it and the saved dictionary (bounds etc.)."""
    saved = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(saved, dict) or saved.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} model file")
    members = []
    for m in saved["members"]:
        net = build_mlp(4, m["layers"], m["neurons"])
        net.load_state_dict(m["state_dict"])
        net.eval()
        members.append(
            NNSurrogate(
                net,
                m["layers"],
                m["neurons"],
                m["y_mean"],
                m["y_std"],
                m["init_seed"],
                m["trend"],
                tuple(m["trend_coef"]),
                m["inputs"],
            )
        )
    ensemble = NNEnsemble(
        members,
        [m["validation_mae"] for m in saved["members"]],
        saved["support_unit"].numpy(),
        None if saved["residual_gp"] is None else ResidualGP.from_dict(saved["residual_gp"]),
    )
    return ensemble, saved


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
    trend: str = "none",
    inputs: str = "linear",
) -> NNSurrogate:
    """Train one MLP with Adam on the L1 loss of the standardised residual of the `trend`
    (fitted here by least squares on the same rows); seeded init and batches."""
    torch.manual_seed(seed)
    # no trend: a zero intercept, so the nets see the AoR itself, bit for bit
    coef = np.zeros(1) if trend == "none" else fit_trend(x_train, y_train, trend)
    residual = np.asarray(y_train, dtype=np.float64) - trend_value(x_train, trend, coef)
    y_mean = float(np.mean(residual))
    y_std = float(np.std(residual)) or 1.0
    x = torch.as_tensor(input_features(x_train, inputs))
    z = torch.as_tensor(((residual - y_mean) / y_std).astype(np.float32))[:, None]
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
    return NNSurrogate(
        net, layers, neurons, y_mean, y_std, seed, trend, tuple(float(c) for c in coef), inputs
    )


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
    scores = regression_metrics(data.y_val, model.predict(data.x_val))
    row = {
        "layers": layers,
        "neurons": neurons,
        "init_seed": init_seed,
        "validation_mae": scores["mae"],
        "validation_rmse": scores["rmse"],
    }
    return model, row | {"train_time": time.perf_counter() - t0}


def member_limit(best_mae: float) -> float:
    """The largest validation MAE an ensemble member may have."""
    return max(MEMBER_MAE_FACTOR * best_mae, best_mae + MEMBER_MAE_SLACK)


def choose_members(validation_mae: list[float], ensemble_size: int) -> list[int]:
    """Indices of the ensemble: the `ensemble_size` lowest validation MAEs (ties in plan order),
    without those above member_limit(the lowest)."""
    ranking = sorted(range(len(validation_mae)), key=lambda i: validation_mae[i])
    limit = member_limit(validation_mae[ranking[0]])
    return [i for i in ranking[:ensemble_size] if validation_mae[i] <= limit]


def search_nn(
    data: Dataset, settings: NNSettings, *, seed: int = 0, threads: int = 1
) -> tuple[NNEnsemble, dict]:
    """Architecture search and ensemble; returns it and its metrics (test MAE and RMSE of the
    ensemble mean, the search table with each model's validation MAE).

    The models are independent, so `threads` worker processes train them side by side, each
    with one torch thread (tiny nets gain nothing from intra-op threads); the result does not
    depend on `threads`.
    """
    if len(data.y_val) == 0:
        raise ConfigError(
            "<command line>", "--validation-fraction", 0, "a validation part of at least 1 row"
        )
    start = time.perf_counter()
    torch.set_num_threads(1)  # also for the final predictions in this process
    torch.use_deterministic_algorithms(True)
    options = {
        "epochs": settings.epochs,
        "batch_size": settings.batch_size,
        "learning_rate": settings.learning_rate,
        "trend": settings.trend,
        "inputs": settings.inputs,
    }
    plan = search_plan(settings.search_size, seed)
    if threads == 1:
        results = [_fit_and_score(data, a, b, s, options) for a, b, s in plan]
    else:
        fit = joblib.delayed(_fit_and_score)
        results = joblib.Parallel(n_jobs=threads, backend="loky")(
            fit(data, a, b, s, options) for a, b, s in plan
        )
    table = [row for _, row in results]
    # stable sort: ties resolve in plan order, whatever `threads` is
    ranking = sorted(range(len(table)), key=lambda i: table[i]["validation_mae"])
    for rank, i in enumerate(ranking):
        table[i]["rank"] = rank
    chosen = choose_members([row["validation_mae"] for row in table], settings.ensemble_size)
    members = [results[i][0] for i in chosen]
    member_mae = [table[i]["validation_mae"] for i in chosen]
    limit = member_limit(member_mae[0])
    wanted = min(MIN_MEMBERS, settings.ensemble_size)
    refill = []
    if len(members) < wanted:
        best = table[chosen[0]]
        plan = [
            (best["layers"], best["neurons"], seed + REFILL_SEED + i)
            for i in range(wanted - len(members) + 1)
        ]
        for model, row in (_fit_and_score(data, a, b, s, options) for a, b, s in plan):
            refill.append(row)
            if row["validation_mae"] <= limit and len(members) < wanted:
                members.append(model)
                member_mae.append(row["validation_mae"])
    ensemble = NNEnsemble(members, member_mae, np.asarray(data.x_train, dtype=np.float64))
    if settings.uncertainty == "residual_gp":
        ensemble.residual_gp = ResidualGP.fit(
            data.x_train,
            data.y_train - ensemble.members_mean_std(data.x_train)[0],
            data.x_val,
            data.y_val - ensemble.members_mean_std(data.x_val)[0],
            settings.seed_noise,
        )
    mean, std = ensemble.predict_with_std(data.x_test)
    test = regression_metrics(data.y_test, mean)
    validation = regression_metrics(data.y_val, ensemble.predict(data.x_val))
    best = ensemble.members[0]
    metrics = {
        "method": "nn",
        "mae": test["mae"],
        "rmse": test["rmse"],
        "test_mae": test["mae"],
        "test_rmse": test["rmse"],
        "validation_mae": validation["mae"],
        "validation_rmse": validation["rmse"],
        "best_member_test_mae": regression_metrics(data.y_test, best.predict(data.x_test))["mae"],
        "test_mean_std": float(np.mean(std)) if len(std) else None,
        "residual_gp": None if ensemble.residual_gp is None else ensemble.residual_gp.summary(),
        "architecture": {
            "layers": best.layers,
            "neurons": best.neurons,
            "init_seed": best.init_seed,
        },
        "ensemble": [
            {
                "layers": m.layers,
                "neurons": m.neurons,
                "init_seed": m.init_seed,
                "validation_mae": v,
            }
            for m, v in zip(ensemble.members, ensemble.validation_mae, strict=True)
        ],
        "search": table,
        "refill": refill,
        "parity": {"true": data.y_test.tolist(), "predicted": mean.tolist(), "std": std.tolist()},
        "training_time": time.perf_counter() - start,
        "seed": seed,
        **settings.as_dict(),
    }
    return ensemble, metrics
