"""The wake classifier of §4.3 and Fig. 4.4: a CNN per input with a dense softmax head, in torch.

Each input branch (one per angular-velocity channel) is four rounds of a 1-D convolution of 5
kernels of size 7 (stride 1; followed by a ReLU, or by nothing, NetSpec.conv_activation) and max
pooling of 2; the branches' feature vectors are concatenated into a dense ReLU network of 200,
100, 100, 50 units, followed by softmax heads:
three of 3 labels for (T, A, u_inf), or, in the separate St network, one over the St labels.
The loss is the summed cross-entropy of eq. 4.4. Training follows §4.3: each iteration draws new
random windows from the training part of every run, every few iterations the validation loss is
measured and the best weights kept, and training stops when the validation loss exceeds 1.2 times
its minimum; the best of K runs on a large validation draw is kept.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from torch import nn

from fish_sensing.wake.dataset import LABEL_NAMES, CaseData, WindowSet

PARAM_TASK = "params"  # heads T, A, u_inf
ST_TASK = "st"  # one head over the St labels
TASKS = (PARAM_TASK, ST_TASK)
CONV_ACTIVATIONS = ("relu", "none")  # NetSpec.conv_activation


def task_heads(task: str) -> tuple[str, ...]:
    """Names of the output heads of a task, each one of LABEL_NAMES."""
    if task == PARAM_TASK:
        return ("T", "A", "u_inf")
    if task == ST_TASK:
        return ("St",)
    raise ValueError(f"task must be one of {TASKS}, got {task!r}")


@dataclass(frozen=True)
class NetSpec:
    """What a network is: its inputs, its heads and their labels, the input scale [rad/s]."""

    data_case: str
    task: str
    channels: tuple[str, ...]
    heads: tuple[str, ...]
    labels: tuple[tuple[float, ...], ...]  # label values of each head (s, deg, m/s, -)
    scale: tuple[float, ...]  # per-input normalisation: windows are divided by it
    window: int = 150
    sample_rate: float = 30.0
    kernels: int = 5
    kernel_size: int = 7
    n_conv: int = 4
    dense: tuple[int, ...] = (200, 100, 100, 50)
    # What follows each convolution before its pooling: "relu", or "none", where the max pooling is the
    # convolutions' only nonlinearity (as §4.3 reads: pooling "introduce[s] nonlinearity during each
    # iteration"; only the dense network is called ReLU-activated). Without a ReLU no kernel can die.
    conv_activation: str = "relu"

    def __post_init__(self):
        if self.conv_activation not in CONV_ACTIVATIONS:
            raise ValueError(f"conv_activation must be one of {CONV_ACTIVATIONS}, got {self.conv_activation!r}")

    @classmethod
    def from_json(cls, text: str) -> NetSpec:
        d = json.loads(text)
        for k in ("channels", "heads", "scale", "dense"):
            d[k] = tuple(d[k])
        d["labels"] = tuple(tuple(v) for v in d["labels"])
        return cls(**d)


class _Branch(nn.Module):
    """Four convolution + max-pool rounds on one input channel (Fig. 4.4)."""

    def __init__(self, spec: NetSpec):
        super().__init__()
        layers, ch, n = [], 1, spec.window
        for _ in range(spec.n_conv):
            layers.append(nn.Conv1d(ch, spec.kernels, spec.kernel_size))
            if spec.conv_activation == "relu":
                layers.append(nn.ReLU())
            layers.append(nn.MaxPool1d(2))
            ch, n = spec.kernels, (n - spec.kernel_size + 1) // 2
        if n < 1:
            raise ValueError(f"window {spec.window} is too short for {spec.n_conv} convolutions of {spec.kernel_size}")
        self.net = nn.Sequential(*layers, nn.Flatten())
        self.features = ch * n

    def forward(self, x):
        return self.net(x)


class WakeNet(nn.Module):
    """The classifier of Fig. 4.4: returns the logits of each head (softmax is in the loss / predict)."""

    def __init__(self, spec: NetSpec):
        super().__init__()
        self.spec = spec
        self.register_buffer("scale", torch.tensor(spec.scale, dtype=torch.float32).view(1, -1, 1))
        self.branches = nn.ModuleList(_Branch(spec) for _ in spec.channels)
        layers, width = [], sum(b.features for b in self.branches)
        for units in spec.dense:
            layers += [nn.Linear(width, units), nn.ReLU()]
            width = units
        self.dense = nn.Sequential(*layers)
        self.heads = nn.ModuleList(nn.Linear(width, len(lab)) for lab in spec.labels)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        x = x / self.scale
        feats = torch.cat([b(x[:, i : i + 1]) for i, b in enumerate(self.branches)], dim=1)
        z = self.dense(feats)
        return [h(z) for h in self.heads]


def loss_fn(logits: list[torch.Tensor], targets: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of eq. 4.4 summed over the heads, averaged over the windows."""
    return sum(nn.functional.cross_entropy(lg, targets[:, i]) for i, lg in enumerate(logits))


def _targets(spec: NetSpec, labels: np.ndarray) -> torch.Tensor:
    cols = [LABEL_NAMES.index(h) for h in spec.heads]
    return torch.from_numpy(np.ascontiguousarray(labels[:, cols]))


def _checked_windows(spec: NetSpec, x: np.ndarray) -> np.ndarray:
    """x as float32 windows (m, n_inputs, window) for spec's network; ValueError naming what is wrong."""
    x = np.asarray(x, dtype=np.float32)
    if x.ndim != 3 or x.shape[1:] != (len(spec.channels), spec.window):
        raise ValueError(f"windows must have shape (m, {len(spec.channels)}, {spec.window}), got {tuple(x.shape)}")
    if not np.all(np.isfinite(x)):
        raise ValueError("windows contain non-finite values")
    return x


def probabilities(net: WakeNet, x: np.ndarray, batch: int = 4096) -> list[np.ndarray]:
    """Softmax probabilities of each head for windows x (m, n_inputs, window) [rad/s]."""
    x = _checked_windows(net.spec, x)
    # The network has no dropout or batch normalisation, so train/eval mode does not matter here.
    outs = [[] for _ in net.spec.heads]
    with torch.inference_mode():
        for i in range(0, len(x), batch):
            for k, lg in enumerate(net(torch.from_numpy(x[i : i + batch]))):
                outs[k].append(torch.softmax(lg, dim=1).numpy())
    return [np.concatenate(o) if o else np.zeros((0, len(lab))) for o, lab in zip(outs, net.spec.labels)]


class NumpyForward:
    """WakeNet's forward pass in numpy for one window at a time: the fast path of WakeClassifier.predict.

    A batch of one through torch costs a dispatch per operation (on a slow CPU about 1 ms per network);
    the same arithmetic in numpy float32 is several times faster. WakeNet.forward is the reference;
    test_the_numpy_forward_pass_agrees_with_torch checks they agree.
    """

    def __init__(self, net: WakeNet):
        def arr(t):
            return t.detach().cpu().numpy().astype(np.float32)

        self.spec = net.spec
        self.scale = arr(net.scale)[0]  # (n_inputs, 1)
        self.branches = []
        for branch in net.branches:
            layers, n = [], net.spec.window
            for m in branch.net:
                if isinstance(m, nn.Conv1d):
                    w, ks = arr(m.weight), m.kernel_size[0]
                    # gather indices of the conv's input windows: cols[c, t, j] = z[c, t + j]
                    idx = np.arange(n - ks + 1)[:, None] + np.arange(ks)[None, :]
                    layers.append((w.reshape(len(w), -1), arr(m.bias)[:, None], idx))
                    n = (n - ks + 1) // 2
            self.branches.append(layers)
        self.dense = [(arr(m.weight), arr(m.bias)) for m in net.dense if isinstance(m, nn.Linear)]
        self.heads = [(arr(h.weight), arr(h.bias)) for h in net.heads]
        self.relu_conv = net.spec.conv_activation == "relu"

    def probabilities(self, window: np.ndarray) -> list[np.ndarray]:
        """Softmax probabilities of each head for one window (n_inputs, window) [rad/s]."""
        x = _checked_windows(self.spec, np.asarray(window)[None])[0] / self.scale
        feats = []
        for i, convs in enumerate(self.branches):
            z = x[i : i + 1]
            for w, b, idx in convs:
                cols = z[:, idx]  # (ch, L, ks)
                z = w @ cols.transpose(0, 2, 1).reshape(-1, idx.shape[0]) + b  # cross-correlation, as torch
                if self.relu_conv:
                    z = np.maximum(z, 0.0)
                n = z.shape[1] // 2
                z = z[:, : 2 * n].reshape(len(z), n, 2).max(axis=2)  # MaxPool1d(2)
            feats.append(z.ravel())
        h = np.concatenate(feats)
        for w, b in self.dense:
            h = np.maximum(w @ h + b, 0.0)
        out = []
        for w, b in self.heads:
            lg = w @ h + b
            e = np.exp(lg - lg.max())
            out.append(e / e.sum())
        return out


@torch.no_grad()
def evaluate(net: WakeNet, windows: WindowSet) -> dict[str, float]:
    """Loss (eq. 4.4) and, per head, accuracy: the fraction of windows whose most probable label is right."""
    net.eval()
    x = torch.from_numpy(np.asarray(windows.x, dtype=np.float32))
    logits = net(x)
    out = {"loss": float(loss_fn(logits, _targets(net.spec, windows.labels)))}
    for head, lg in zip(net.spec.heads, logits):
        out[head] = float((lg.argmax(1).numpy() == windows.labels[:, LABEL_NAMES.index(head)]).mean())
    return out


def confusion(net: WakeNet, windows: WindowSet, head: str) -> np.ndarray:
    """Row-normalised confusion matrix C[i, j]: fraction of label-i windows classified as j (§4.4)."""
    k = net.spec.heads.index(head)
    pred = probabilities(net, windows.x)[k].argmax(1)
    true = windows.labels[:, LABEL_NAMES.index(head)]
    n = len(net.spec.labels[k])
    c = np.zeros((n, n))
    np.add.at(c, (true, pred), 1.0)
    return c / np.maximum(c.sum(1, keepdims=True), 1.0)


KEEP = ("loss", "accuracy")  # TrainConfig.keep


@dataclass(frozen=True)
class TrainConfig:
    """Training of §4.3. Window counts are per run (experiment)."""

    train_per_run: int = 75  # new training windows drawn per run each iteration
    val_per_run: int = 150  # validation windows per run for early stopping
    val_every: int = 5  # iterations between validation checks
    stop_factor: float = 1.2  # stop when the validation loss exceeds stop_factor x its minimum
    # The rule may only stop training from this iteration on (0: from the start, as §4.3). Ours, like
    # the 200-epoch floor of §5.4.5: on the simulated wakes the validation loss jitters by more than
    # 20 % while accuracy still rises, and the plain rule stopped training at about 200 iterations.
    min_iterations: int = 0
    max_iterations: int = 400
    # Which checkpoint a training keeps: "loss", the lowest validation loss (§4.3), or "accuracy", the
    # highest mean validation accuracy over the heads (ties: lower loss). On the simulated wakes the
    # cross-entropy rises from overconfidence while accuracy still climbs, so "loss" keeps an early network.
    keep: str = "loss"
    batch_size: int = 64
    learning_rate: float = 1e-3
    lr_decay: float = 1.0  # learning rate multiplied by this after every iteration (1: constant, as shipped)
    # Weights validated and kept are an exponential moving average of the trained ones, updated after
    # every batch with this decay (0: the trained weights themselves): it smooths Adam's batch-to-batch
    # jitter out of the checkpoint kept.
    ema_decay: float = 0.0
    # Regularisation (0: off, as every network shipped before 2026-12-17): decoupled weight decay per
    # Adam step (AdamW), and Gaussian noise added to each training window, its std a fraction of each
    # input's scale (NetSpec.scale), from a generator seeded by the restart's seed.
    weight_decay: float = 0.0
    input_noise: float = 0.0
    conv_activation: str = "relu"  # NetSpec.conv_activation of the networks trained
    restarts: int = 5  # K: networks trained from random weights; the best is kept
    # Index of the first restart: restarts first_restart .. first_restart + K - 1 have the seeds they
    # would have in one longer run, so K networks can be trained in several processes and joined by
    # ship([dir, dir, ...]) into the best of all of them.
    first_restart: int = 0
    select_windows: int = 60000  # total validation windows ranking the K networks
    seed: int = 0

    def __post_init__(self):
        if self.restarts < 1 or self.max_iterations < 1 or self.val_every < 1:
            raise ValueError("restarts, max_iterations and val_every must be at least 1")
        if self.first_restart < 0:
            raise ValueError(f"first_restart must be >= 0, got {self.first_restart}")
        if not 0 <= self.min_iterations <= self.max_iterations:
            raise ValueError(f"min_iterations must be in [0, max_iterations], got {self.min_iterations}")
        if self.stop_factor <= 1.0:
            raise ValueError(f"stop_factor must exceed 1, got {self.stop_factor}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0.0):
            raise ValueError(f"learning_rate must be positive and finite, got {self.learning_rate}")
        if not 0.0 < self.lr_decay <= 1.0:
            raise ValueError(f"lr_decay must be in (0, 1], got {self.lr_decay}")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ValueError(f"ema_decay must be in [0, 1), got {self.ema_decay}")
        for name in ("weight_decay", "input_noise"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if self.conv_activation not in CONV_ACTIVATIONS:
            raise ValueError(f"conv_activation must be one of {CONV_ACTIVATIONS}, got {self.conv_activation!r}")
        if self.keep not in KEEP:
            raise ValueError(f"keep must be one of {KEEP}, got {self.keep!r}")


@dataclass
class TrainResult:
    """The kept network and what training saw: per restart its validation history and selection score."""

    net: WakeNet
    best_restart: int
    restarts: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def make_spec(data: CaseData, task: str, window: int | None = None, conv_activation: str = "relu") -> NetSpec:
    heads = task_heads(task)
    return NetSpec(
        data_case=data.case.name,
        task=task,
        channels=data.case.channels,
        heads=heads,
        labels=tuple(tuple(float(v) for v in data.label_values[h]) for h in heads),
        scale=tuple(float(s) for s in data.scale()),
        window=window or data.length,
        conv_activation=conv_activation,
    )


def train_once(data: CaseData, spec: NetSpec, cfg: TrainConfig, seed: int) -> tuple[WakeNet, dict]:
    """One training from random weights with the early stopping of §4.3; returns the best weights."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = WakeNet(spec)
    if cfg.weight_decay > 0.0:
        opt = torch.optim.AdamW(net.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    else:
        opt = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate)
    noise_sd = (cfg.input_noise * np.asarray(spec.scale, dtype=np.float32))[None, :, None]
    # its own generator, so that with or without noise the same windows train in the same order
    noise_rng = np.random.default_rng([seed, 7])
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=cfg.lr_decay)
    ema = None
    if cfg.ema_decay > 0.0:
        ema = torch.optim.swa_utils.AveragedModel(
            net, multi_avg_fn=torch.optim.swa_utils.get_ema_multi_avg_fn(cfg.ema_decay)
        )
    kept = net if ema is None else ema.module  # the weights validated and returned
    best_loss, best_state, history = math.inf, None, []
    best_key, best_it = None, 0
    for it in range(1, cfg.max_iterations + 1):
        net.train()
        w = data.draw("train", cfg.train_per_run, rng)
        wx = w.x
        if cfg.input_noise > 0.0:
            wx = wx + (noise_sd * noise_rng.standard_normal(wx.shape)).astype(np.float32)
        x, y = torch.from_numpy(wx), _targets(spec, w.labels)
        perm = torch.from_numpy(rng.permutation(len(x)))
        for i in range(0, len(x), cfg.batch_size):
            idx = perm[i : i + cfg.batch_size]
            opt.zero_grad()
            loss_fn(net(x[idx]), y[idx]).backward()
            opt.step()
            if ema is not None:
                ema.update_parameters(net)
        sched.step()
        if it % cfg.val_every == 0:
            scores = evaluate(kept, data.draw("validation", cfg.val_per_run, rng))
            val = scores["loss"]
            history.append((it, val))
            key = (-val,) if cfg.keep == "loss" else selection_key(scores, spec.heads)
            if best_key is None or key > best_key:
                best_key, best_it, best_state = key, it, {k: v.clone() for k, v in kept.state_dict().items()}
            best_loss = min(best_loss, val)
            # the stopping rule of §4.3 watches the loss whichever checkpoint is kept
            if it >= cfg.min_iterations and val > cfg.stop_factor * best_loss:
                break
    net.load_state_dict(best_state if best_state is not None else kept.state_dict())
    return net, {
        "seed": seed,
        "iterations": it,
        "kept_iteration": best_it,
        "best_val_loss": best_loss,
        "history": history,
    }


def selection_score(scores: dict[str, float], heads: tuple[str, ...]) -> float:
    """Mean accuracy over the heads: the measure of §4.4.2 that picks the 'best' network."""
    return float(np.mean([scores[h] for h in heads]))


def selection_key(scores: dict[str, float], heads: tuple[str, ...]) -> tuple[float, float]:
    """How networks are ranked: by selection_score, ties broken by the lower loss."""
    return selection_score(scores, heads), -scores["loss"]


def train_best_of_k(
    data: CaseData, task: str, cfg: TrainConfig = TrainConfig(), log=None, test: WindowSet | None = None
) -> TrainResult:
    """K networks from random weights (seeds derived from cfg.seed), the best on a large validation draw.

    With test windows, each restart's test scores are recorded too (the spread of Fig. 4.11); they
    play no part in the choice.
    """
    t0 = time.perf_counter()
    spec = make_spec(data, task, conv_activation=cfg.conv_activation)
    per_run = max(1, cfg.select_windows // len(data.series))
    select = data.draw("validation", per_run, np.random.default_rng([cfg.seed, 1]))
    best, best_key, records = None, None, []
    for k in range(cfg.first_restart, cfg.first_restart + cfg.restarts):
        seed = int(np.random.SeedSequence([cfg.seed, 2, k]).generate_state(1)[0])
        net, rec = train_once(data, spec, cfg, seed)
        rec["restart"] = k
        rec["selection"] = evaluate(net, select)
        if test is not None:
            rec["test"] = evaluate(net, test)
        key = selection_key(rec["selection"], spec.heads)
        records.append(rec)
        if log is not None:
            log(f"{spec.data_case}/{task} restart {k}: {rec['iterations']} iterations, selection {rec['selection']}")
        if best_key is None or key > best_key:
            best, best_key, best_k = net, key, len(records) - 1  # an index into records
    return TrainResult(best, best_k, records, time.perf_counter() - t0)


def report_windows(data: CaseData, per_run: int = 200, seed: int = 0) -> WindowSet:
    """The seeded draw of test windows on which results are reported (training and bench share it)."""
    return data.draw("test", per_run, np.random.default_rng([seed, 3]))


# --- files --------------------------------------------------------------------------------


def model_filename(data_case: str, task: str) -> str:
    return f"wake_{data_case}_{task}.pt"


def save(net: WakeNet, path: Path) -> None:
    """Weights and the NetSpec (as JSON text) in one torch file, loadable with weights_only=True."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"spec": json.dumps(asdict(net.spec)), "state": net.state_dict()}, path)


def load(path: Path) -> WakeNet:
    """A network saved by save(), in eval mode."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no wake classifier model at {path}")
    blob = torch.load(path, map_location="cpu", weights_only=True)
    net = WakeNet(NetSpec.from_json(blob["spec"]))
    net.load_state_dict(blob["state"])
    net.eval()
    return net


def shipped_model_dir() -> Path:
    """The models folder of the package (fish_sensing/models)."""
    return Path(__file__).resolve().parents[1] / "models"


@dataclass(frozen=True)
class WakePrediction:
    """Probabilities over each parameter's labels for one window, and the labels themselves."""

    labels: dict[str, tuple[float, ...]]
    probabilities: dict[str, np.ndarray]

    def most_probable(self, name: str) -> float:
        return float(self.labels[name][int(np.argmax(self.probabilities[name]))])


class WakeClassifier:
    """The (T, A, u_inf) network and the St network of one data case, used together."""

    def __init__(self, params_net: WakeNet, st_net: WakeNet):
        a, b = params_net.spec, st_net.spec
        if a.task != PARAM_TASK or b.task != ST_TASK:
            raise ValueError(f"need a {PARAM_TASK!r} and a {ST_TASK!r} network, got {a.task!r} and {b.task!r}")
        if (a.data_case, a.channels, a.window) != (b.data_case, b.channels, b.window):
            raise ValueError(f"the two networks disagree on data case, channels or window: {a} vs {b}")
        self.params_net, self.st_net = params_net, st_net
        self._fast = (NumpyForward(params_net), NumpyForward(st_net))
        self.data_case, self.channels, self.window = a.data_case, a.channels, a.window
        self.sample_rate = a.sample_rate
        self.labels = dict(zip(a.heads + b.heads, a.labels + b.labels))

    @classmethod
    def load(cls, data_case: str, model_dir: Path | None = None) -> WakeClassifier:
        d = Path(model_dir) if model_dir else shipped_model_dir()
        return cls(load(d / model_filename(data_case, PARAM_TASK)), load(d / model_filename(data_case, ST_TASK)))

    def predict_batch(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Probabilities (m, labels) of T, A, u_inf and St for windows x (m, n_inputs, window) [rad/s]."""
        out = {}
        for net in (self.params_net, self.st_net):
            out.update(zip(net.spec.heads, probabilities(net, x)))
        return out

    def predict(self, window: np.ndarray) -> WakePrediction:
        """One window (n_inputs, window) [rad/s], through the numpy fast path (NumpyForward)."""
        probs = {}
        for fast in self._fast:
            probs.update(zip(fast.spec.heads, fast.probabilities(window)))
        return WakePrediction(self.labels, probs)


# --- command line: train and ship ---------------------------------------------------------


def read_manifest(path: Path) -> dict:
    """The wake manifest at ``path``; empty if absent or in the older one-dataset layout (whose models
    are then retrained or dropped)."""
    manifest = json.loads(path.read_text()) if path.is_file() else {"models": {}}
    return {"models": {}} if "dataset" in manifest else manifest


def _best_key(entry: dict) -> tuple[float, float]:
    """selection_key of an entry's kept network, as train_best_of_k ranked it."""
    sel = entry["restarts"][entry["best_restart"]]["selection"]
    return selection_key(sel, tuple(k for k in sel if k != "loss"))


def _restart_indices(entry: dict) -> list[int]:
    first = entry["train_config"].get("first_restart", 0)
    return [r.get("restart", first + i) for i, r in enumerate(entry["restarts"])]


def _join(key: str, entries: list[dict]) -> dict:
    """One best-of-K entry from entries of one data case and task trained in separate folders.

    They must share data and training but for their restart indices, which must not overlap (the same
    index is the same seed). The entry keeps the best network by its validation selection, as if all
    restarts had run in one process; the test scores of the others play no part.
    """
    ref = entries[0]

    def same(e):
        cfg = {k: v for k, v in e["train_config"].items() if k not in ("restarts", "first_restart")}
        return (e["dataset_digest"], e["dataset"], cfg, e["test_per_run"])

    for e in entries[1:]:
        if same(e) != same(ref):
            raise ValueError(f"{key}: entries differ in dataset or training configuration, cannot join them")
    indices = [i for e in entries for i in _restart_indices(e)]
    if len(set(indices)) != len(indices):
        raise ValueError(f"{key}: restart indices {sorted(indices)} overlap (the same seeds trained twice)")
    win = max(range(len(entries)), key=lambda i: _best_key(entries[i]))
    restarts, history, best = [], [], 0
    for i, e in enumerate(entries):
        if i == win:
            best = len(restarts) + e["best_restart"]
        for r, idx in zip(e["restarts"], _restart_indices(e)):
            restarts.append({**r, "restart": idx})
        history += e["validation_history"]
    joined = dict(entries[win])
    joined.update(
        best_restart=best,
        restarts=restarts,
        validation_history=history,
        train_seconds=round(sum(e["train_seconds"] for e in entries), 1),
        train_config={**ref["train_config"], "restarts": len(restarts), "first_restart": min(indices)},
        joined_from=[{"command": e["command"], "date": e["date"], "restarts": _restart_indices(e)} for e in entries],
    )
    return joined


def ship(source, target: Path | None = None) -> list[str]:
    """Copy the models of ``source``'s manifest into ``target`` (default: the shipped folder) and merge
    their manifest entries; each file is checked against its recorded sha256. Returns the entries shipped.

    Data cases trained in separate folders (in parallel, or from different datasets) join one manifest.
    ``source`` may be several folders: a data case and task found in more than one is the best of all
    their restarts (see _join), as if one run had trained them all.
    """
    import hashlib
    import shutil

    sources = [Path(source)] if isinstance(source, (str, Path)) else [Path(x) for x in source]
    target = Path(target or shipped_model_dir())
    found: dict[str, list[tuple[Path, dict]]] = {}
    extra = {}
    for folder in sources:
        src = json.loads((folder / "wake_manifest.json").read_text())
        for key, entry in src["models"].items():
            data = (folder / entry["file"]).read_bytes()
            if hashlib.sha256(data).hexdigest() != entry["sha256"]:
                raise ValueError(f"{folder / entry['file']} does not match the sha256 of its manifest entry {key}")
            found.setdefault(key, []).append((folder, entry))
        extra.update({k: v for k, v in src.items() if k != "models"})
    path = target / "wake_manifest.json"
    dst = read_manifest(path)
    target.mkdir(parents=True, exist_ok=True)
    for key, items in found.items():
        entry = items[0][1] if len(items) == 1 else _join(key, [e for _, e in items])
        folder = next(f for f, e in items if e["sha256"] == entry["sha256"])
        shutil.copyfile(folder / entry["file"], target / entry["file"])
        dst["models"][key] = entry
    dst.update(extra)
    path.write_text(json.dumps(dst, indent=1, default=str) + "\n")
    return sorted(found)


def _train_command(argv=None) -> int:
    """Generate (or load) the dataset, train every data case's two networks, write models + manifest."""
    import argparse
    import datetime
    import hashlib
    import platform
    import sys

    from fish_sensing.wake import cases as wake_cases
    from fish_sensing.wake.dataset import DatasetConfig, small_config
    from fish_sensing.wake.dataset import dataset as load_dataset

    ap = argparse.ArgumentParser(prog="python -m fish_sensing.wake.classifier", description=_train_command.__doc__)
    ap.add_argument("--cases", nargs="+", default=list(wake_cases.CASE_NAMES), choices=wake_cases.CASE_NAMES)
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=TASKS)
    ap.add_argument("--restarts", type=int, default=TrainConfig.restarts, help="K, networks per data case and task")
    ap.add_argument(
        "--first-restart", type=int, default=TrainConfig.first_restart, help="index (seed) of the first restart"
    )
    ap.add_argument("--max-iterations", type=int, default=TrainConfig.max_iterations)
    ap.add_argument(
        "--min-iterations", type=int, default=TrainConfig.min_iterations, help="early stopping only from here on"
    )
    ap.add_argument(
        "--keep",
        choices=KEEP,
        default=TrainConfig.keep,
        help="checkpoint kept: lowest validation loss or best accuracy",
    )
    ap.add_argument(
        "--conv-activation",
        choices=CONV_ACTIVATIONS,
        default=TrainConfig.conv_activation,
        help="after each convolution: ReLU, or none (max pooling the only nonlinearity)",
    )
    ap.add_argument("--batch-size", type=int, default=TrainConfig.batch_size)
    ap.add_argument("--learning-rate", type=float, default=TrainConfig.learning_rate, help="Adam's step size")
    ap.add_argument("--lr-decay", type=float, default=TrainConfig.lr_decay, help="learning-rate factor per iteration")
    ap.add_argument(
        "--ema-decay", type=float, default=TrainConfig.ema_decay, help="keep a moving average of the weights (0: off)"
    )
    ap.add_argument(
        "--weight-decay", type=float, default=TrainConfig.weight_decay, help="AdamW's decoupled weight decay (0: Adam)"
    )
    ap.add_argument(
        "--input-noise",
        type=float,
        default=TrainConfig.input_noise,
        help="Gaussian noise on training windows, std as a fraction of each input's scale",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of the dataset and of the training")
    ap.add_argument("--distances", type=float, nargs="+", default=None, help="subset of D [m]")
    ap.add_argument("--duration", type=float, default=DatasetConfig.duration, help="recorded seconds per run")
    ap.add_argument("--transient", type=float, default=DatasetConfig.transient)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--scenario", default="wake_tunnel", help="scenario of the fish_sim registry")
    ap.add_argument("--small", action="store_true", help="the small test grid of wake_dataset.small_config")
    ap.add_argument("--train-per-run", type=int, default=TrainConfig.train_per_run)
    ap.add_argument("--select-windows", type=int, default=TrainConfig.select_windows, help="ranking the K networks")
    ap.add_argument("--cache", type=Path, default=None, help="dataset cache folder (default out/wake_dataset)")
    ap.add_argument(
        "--regenerate",
        action="store_true",
        help="train on the per-run cache (simulating what it lacks), not on the shipped data of the configuration",
    )
    ap.add_argument("--test-per-run", type=int, default=200)
    ap.add_argument("--out", type=Path, default=shipped_model_dir())
    ap.add_argument(
        "--ship-from",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="only copy DIR's models and manifest entries to --out; with several DIRs, the best of their restarts",
    )
    args = ap.parse_args(argv)
    if args.ship_from:
        print("shipped " + ", ".join(ship(args.ship_from, args.out)) + f" to {args.out}")
        return 0
    torch.set_num_threads(1)

    body_cases = tuple(dict.fromkeys(wake_cases.get(c).body_case for c in args.cases))
    ds_kwargs = dict(
        scenario=args.scenario, body_cases=body_cases, duration=args.duration, transient=args.transient, seed=args.seed
    )
    if args.distances:
        ds_kwargs["distances"] = tuple(args.distances)
    ds_config = small_config(**ds_kwargs) if args.small else DatasetConfig(**ds_kwargs)
    manifest_path = args.out / "wake_manifest.json"
    manifest = read_manifest(manifest_path)
    command = "python -m fish_sensing.wake.classifier " + " ".join(argv if argv is not None else sys.argv[1:])
    t0 = time.perf_counter()
    # the shipped runs when the configuration is shipped (the same on every machine), else the cache
    dataset = load_dataset(ds_config, args.cache, regenerate=args.regenerate, processes=args.processes)
    gen_s = time.perf_counter() - t0
    cfg = TrainConfig(
        restarts=args.restarts,
        first_restart=args.first_restart,
        max_iterations=args.max_iterations,
        min_iterations=args.min_iterations,
        keep=args.keep,
        batch_size=args.batch_size,
        learning_rate=args.learning_rate,
        lr_decay=args.lr_decay,
        ema_decay=args.ema_decay,
        weight_decay=args.weight_decay,
        input_noise=args.input_noise,
        conv_activation=args.conv_activation,
        train_per_run=args.train_per_run,
        select_windows=args.select_windows,
        seed=args.seed,
    )
    for case in args.cases:
        data = CaseData(dataset, wake_cases.get(case))
        test = report_windows(data, args.test_per_run, args.seed)
        for task in args.tasks:
            res = train_best_of_k(data, task, cfg, log=lambda m: print(m, flush=True), test=test)
            path = args.out / model_filename(case, task)
            save(res.net, path)
            # Each entry names its own data and command: data cases may come from different datasets.
            entry = {
                "file": path.name,
                "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                "command": command,
                "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                "dataset": asdict(replace(ds_config, body_cases=(wake_cases.get(case).body_case,))),
                "dataset_digest": ds_config.digest(),
                "cache": str(args.cache) if args.cache else None,
                "data_source": dataset.source,
                "dataset_generation_seconds": round(gen_s, 1),
                "train_config": asdict(cfg),
                "test_per_run": args.test_per_run,
                "best_restart": res.best_restart,
                "test": evaluate(res.net, test),
                "train_seconds": round(res.seconds, 1),
                "restarts": [{k: v for k, v in r.items() if k != "history"} for r in res.restarts],
                "validation_history": [r["history"] for r in res.restarts],
            }
            manifest["models"][f"{case}/{task}"] = entry
            print(f"{case}/{task}: test {entry['test']} ({res.seconds:.0f} s)", flush=True)
    manifest.update(
        {
            "seed": args.seed,
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "torch": torch.__version__,
            "python": platform.python_version(),
        }
    )
    args.out.mkdir(parents=True, exist_ok=True)
    manifest_path.write_text(json.dumps(manifest, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(_train_command())
