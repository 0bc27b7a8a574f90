"""Benchmark: dsgen's JAX hybrid ANFIS training against anfis-toolbox 0.2.2 (NumPy).

Same data, same MF layout (genfis1 grid, 3 gbell MFs per input, 27 rules), same number of
epochs, full-batch hybrid learning (LSE consequents + gradient step on the premises) with
checking/validation data every epoch, three one-vs-rest targets (the classifier's three
networks). dsgen trains the three together (one vmapped, scanned JAX program); anfis-toolbox
trains them one after the other (its ``HybridTrainer`` has one output).

Differences that cannot be removed (reported next to the numbers):

* anfis-toolbox's ANFIS is first-order Takagi-Sugeno (each rule's consequent is linear in the
  inputs: 4 x 27 = 108 consequents) whereas dsgen's (the paper's) is zero-order (27): its LSE
  solves a larger system and its model has more capacity, so its training RMSE is not
  expected to be equal;
* its gradient step is ``lr * dMSE/dtheta`` (plain gradient), dsgen's is MATLAB's normalized
  step ``step * g / ||g||`` with the adaptive step-size rule.

Usage::

    .venv/bin/pip install anfis-toolbox==0.2.2
    .venv/bin/python benchmarks/bench_anfis.py            # writes benchmarks/anfis.md
    .venv/bin/python benchmarks/bench_anfis.py --quick    # smaller, prints only
"""

from __future__ import annotations

import os
import sys

# anfis-toolbox solves its 108 x 108 LSE systems with NumPy/OpenBLAS; on this 2-core machine
# multi-threaded OpenBLAS makes each solve ~30x slower through thread contention, so the
# toolbox runs with its best setting, one BLAS thread (must be set before NumPy loads).
# dsgen's hot loop runs in XLA and does not use OpenBLAS.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402

#: Cluster centres / relative sizes / spread of the synthetic feature blobs (3 clusters in
#: [0,1]^3; sizes like the paper's 176 segments: 24 / 108 / 44).
CENTRES = np.array([[0.2, 0.7, 0.6], [0.8, 0.1, 0.1], [0.45, 0.35, 0.3]])
SIZES = np.array([24, 108, 44])
SPREAD = 0.1
TEST_FRACTION = 0.25


def make_data(n_total: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n_total`` points in three Gaussian blobs (clipped to [0,1]), labels 1..3."""
    rng = np.random.default_rng(seed)
    counts = np.floor(SIZES / SIZES.sum() * n_total).astype(int)
    counts[1] += n_total - counts.sum()
    x = np.concatenate([rng.normal(c, SPREAD, (k, 3)) for c, k in zip(CENTRES, counts)])
    return np.clip(x, 0.0, 1.0), np.repeat(np.arange(1, 4), counts)


def machine() -> dict[str, str]:
    """CPU model, cores, load and library versions."""
    import anfis_toolbox
    import jax

    cpu = cpu_model()
    return {
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "jax": jax.__version__,
        "anfis-toolbox": anfis_toolbox.__version__,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", ""),
        "load average (1 min) at start": f"{os.getloadavg()[0]:.2f}",
    }


@dataclass
class Run:
    first_s: float  # first call, wall clock (dsgen: includes JIT compilation)
    steady_s: float  # a second, identical call, wall clock
    steady_cpu_s: float  # process CPU time of that call (robust to other load)
    train_rmse: np.ndarray  # (3,) training RMSE of the last epoch (after its LSE)
    check_rmse: np.ndarray  # (3,) checking RMSE of the last epoch


def run_dsgen(x: np.ndarray, t: np.ndarray, xc: np.ndarray, tc: np.ndarray, epochs: int) -> Run:
    from dsgen.anfis.init import genfis1
    from dsgen.anfis.train import TrainOptions, train_batch

    init = genfis1(x, 3)
    opts = TrainOptions(epochs=epochs)
    times = []
    for _ in range(2):
        t0, c0 = time.perf_counter(), time.process_time()
        fit = train_batch(x, t, xc, tc, init, opts)
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return Run(times[0][0], times[1][0], times[1][1], fit.train_rmse[:, -1], fit.check_rmse[:, -1])


def run_toolbox(x: np.ndarray, t: np.ndarray, xc: np.ndarray, tc: np.ndarray, epochs: int) -> Run:
    from anfis_toolbox import ANFISRegressor
    from anfis_toolbox.membership import BellMF

    from dsgen.anfis.init import genfis1

    init = genfis1(x, 3)
    trn, chk = [], []
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(t.shape[0]):
        cfg = {
            i: {
                "membership_functions": [
                    BellMF(a=float(init.a[i, j]), b=float(init.b[i, j]), c=float(init.e[i, j]))
                    for j in range(init.n_mfs)
                ]
            }
            for i in range(init.n_inputs)
        }
        reg = ANFISRegressor(inputs_config=cfg, optimizer="hybrid", epochs=epochs, learning_rate=0.01)
        reg.fit(x, t[k], validation_data=(xc, tc[k]))
        trn.append(np.sqrt(reg.training_history_["train"][-1]))
        chk.append(np.sqrt(reg.training_history_["val"][-1]))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    # no compilation step: one run serves as both "first" and "steady"
    return Run(wall, wall, cpu, np.array(trn), np.array(chk))


def case(n_train: int, epochs: int, seed: int) -> tuple[Run, Run]:
    from dsgen.anfis.classifier import one_vs_rest_targets, split_indices

    n_total = int(round(n_train / (1 - TEST_FRACTION)))
    x, lab = make_data(n_total, seed)
    tr, te = split_indices(lab, seed, TEST_FRACTION)
    t, tc = one_vs_rest_targets(lab[tr], 3), one_vs_rest_targets(lab[te], 3)
    return (run_dsgen(x[tr], t, x[te], tc, epochs), run_toolbox(x[tr], t, x[te], tc, epochs))


def fmt(v: np.ndarray, digits: int = 4) -> str:
    return " / ".join(f"{x:.{digits}f}" for x in v)


def report(rows: list[tuple[str, int, int, Run, Run]], info: dict[str, str]) -> str:
    lines = [
        "# ANFIS training benchmark: dsgen (JAX) vs anfis-toolbox 0.2.2 (NumPy)",
        "",
        "Generated by `benchmarks/bench_anfis.py`. Three one-vs-rest networks (3 inputs x 3",
        "gbell MFs, genfis1 grid, 27 rules), full-batch hybrid learning, checking data every",
        "epoch, same data and epochs for both. Times are seconds for all three networks;",
        "*first* (wall clock) includes dsgen's JIT compilation, *steady* is a second",
        "identical call (wall clock and process CPU time; the machine is shared, CPU time",
        "is the more stable number). anfis-toolbox compiles nothing, so it runs once.",
        "RMSE per network (1 / 2 / 3) at the last epoch: training RMSE after that epoch's",
        "LSE (both tools), checking RMSE as each tool reports it.",
        "",
        "## Machine",
        "",
    ]
    lines += [f"- {k}: {v}" for k, v in info.items()]
    lines += [
        "",
        "## Results",
        "",
        "| case | epochs | tool | first (s) | steady (s) | steady CPU (s) | "
        "CPU per epoch (ms) | train RMSE | check RMSE |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, n, ep, ours, theirs in rows:
        for tool, r in (("dsgen", ours), ("anfis-toolbox", theirs)):
            lines.append(
                f"| {name} (N={n}) | {ep} | {tool} | {r.first_s:.3f} | {r.steady_s:.3f} | "
                f"{r.steady_cpu_s:.3f} | {1000 * r.steady_cpu_s / ep:.2f} | "
                f"{fmt(r.train_rmse)} | {fmt(r.check_rmse)} |"
            )
    lines += ["", "## Speed-up (anfis-toolbox / dsgen)", ""]
    for name, n, ep, ours, theirs in rows:
        lines.append(
            f"- {name} (N={n}): steady {theirs.steady_s / ours.steady_s:.1f}x wall, "
            f"{theirs.steady_cpu_s / ours.steady_cpu_s:.1f}x CPU; including dsgen's "
            f"compilation {theirs.first_s / ours.first_s:.1f}x wall"
        )
    lines += ["", "## Goal: >= 10x faster at equal or lower RMSE", ""]
    for name, n, ep, ours, theirs in rows:
        speed = theirs.steady_cpu_s / ours.steady_cpu_s
        trn = ours.train_rmse / theirs.train_rmse
        chk = ours.check_rmse / theirs.check_rmse
        lines.append(
            f"- {name} (N={n}): speed {'met' if speed >= 10 else 'MISSED'} "
            f"({speed:.0f}x CPU); dsgen / anfis-toolbox RMSE ratio per network: "
            f"training {fmt(trn, 2)}, checking {fmt(chk, 2)}"
        )
    lines += [
        "",
        "Where dsgen's RMSE is higher, the reason is the model, not the training: anfis-toolbox's",
        "ANFIS is first-order Takagi-Sugeno (108 linear consequents), dsgen's is the paper's",
        "zero-order one (27 constant consequents, what the hardware implements), so with the same",
        "premises the toolbox can fit the training data more closely. With few samples (N=132) that",
        "extra capacity overfits and its checking RMSE is several times dsgen's; with 100k samples it",
        "does not overfit and both its RMSEs are lower. A zero-order ANFIS cannot do better than",
        "dsgen's LSE for given premises (it is the exact least-squares optimum), so an equal-model",
        "comparison is not available: anfis-toolbox 0.2.2 has no zero-order option.",
        "",
        "Time: anfis-toolbox's hybrid step loops in Python over samples and rules in its",
        "consequent backward pass; dsgen runs one XLA program for all three networks.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--small-epochs", type=int, default=None, help="epochs at the default size (default: TrainOptions().epochs)"
    )
    ap.add_argument("--large-n", type=int, default=100_000)
    ap.add_argument("--large-epochs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="large case at 10k; print only")
    ap.add_argument("--out", default=str(Path(__file__).with_name("anfis.md")))
    args = ap.parse_args()

    from dsgen.anfis.train import TrainOptions
    from dsgen.io_util import atomic_write_text

    info = machine()
    small_ep = args.small_epochs or TrainOptions().epochs
    large_n = 10_000 if args.quick else args.large_n
    rows = []
    for name, n, ep in (("default size", 132, small_ep), ("large", large_n, args.large_epochs)):
        ours, theirs = case(n, ep, args.seed)
        rows.append((name, n, ep, ours, theirs))
        print(
            f"{name}: dsgen {ours.first_s:.3f}/{ours.steady_s:.3f} s, anfis-toolbox "
            f"{theirs.first_s:.3f}/{theirs.steady_s:.3f} s",
            flush=True,
        )
    text = report(rows, info)
    print(text)
    if not args.quick:
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
