"""CPU time of robust member chunks, two source trees side by side (docs/robust-speed.md).

    python3 docs/measure_member_chunks.py BEFORE_TREE AFTER_TREE [--reps 3] [--chunks 0,8,16]

Each measurement is a fresh process (``nice -n 10``, PYTHONPATH the tree, its own numba
cache directory) that warms the compiled kernels and the solver, then times
``robust_run.compute_member_chunks`` of one member chunk of
``experiments/robust_lag.yaml`` for both controllers with ``time.process_time``; the
trees alternate (ABBA). Then one more run per tree and chunk keeps every member's MNF,
TSD and stop time, and the largest relative differences between the trees are printed.
Run it from the repository root.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ONE = r"""
import sys, time
import numpy as np
from slipmj.experiments import robust, robust_run
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema.overrides import load
from slipmj.onedim import compiled_walk, piecewise_exact
k, out = int(sys.argv[1]), sys.argv[2]
compiled_walk.warm()
exp = load("experiments/robust_lag.yaml")
work = RunPlan.of(exp)
kp, ki = work.gains
chunks = [robust_run.member_chunks(exp, c, kp, ki)[k] for c in dict.fromkeys(work.controllers)]
piecewise_exact.solve("pi", kp[:50], ki[:50], exp.uncertainty.members[chunks[0].start].plant)
kept = {}
if out:
    real = robust.run_member
    def run_member(c, kp_, ki_, member, *args, **kwargs):
        r = real(c, kp_, ki_, member, *args, **kwargs)
        kept[f"{getattr(c, 'name', c)}_{len(kept)}"] = np.stack([r.mnf, r.tsd, r.stop_time])
        return r
    robust.run_member = run_member
t = time.process_time()
robust_run.compute_member_chunks(exp, kp, ki, chunks)
print(piecewise_exact.__file__, time.process_time() - t)
if out:
    np.savez(out, **kept)
"""


def _run(tree: str, chunk: int, cache: Path, out: str = "") -> float:
    env = dict(os.environ, PYTHONPATH=tree, NUMBA_CACHE_DIR=str(cache))
    # -P: the tree comes from PYTHONPATH, not from the current directory (which -c puts first)
    cmd = ["nice", "-n", "10", sys.executable, "-P", "-c", ONE, str(chunk), out]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    where, seconds = done.stdout.split()[-2:]
    assert Path(where).resolve().is_relative_to(Path(tree).resolve()), (where, tree)
    return float(seconds)


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--chunks", default="0,8,16")
    args = ap.parse_args()
    chunks = [int(c) for c in args.chunks.split(",")]
    trees = {"before": args.before, "after": args.after}
    with tempfile.TemporaryDirectory() as tmp:
        caches = {name: Path(tmp, name) for name in trees}
        for name, tree in trees.items():  # fill each tree's numba cache
            _run(tree, chunks[0], caches[name])
        print("load at start:", _uptime())
        cpu: dict[str, dict[int, list[float]]] = {n: {k: [] for k in chunks} for n in trees}
        for rep in range(args.reps):
            for k in chunks:
                for name in list(trees)[:: 1 if rep % 2 == 0 else -1]:
                    cpu[name][k].append(_run(trees[name], k, caches[name]))
        print("load at end:", _uptime())
        for k in chunks:
            b, a = cpu["before"][k], cpu["after"][k]
            print(f"chunk {k}: before {np.round(b, 2)} after {np.round(a, 2)} CPU-s, "
                  f"after / before {sum(a) / sum(b):.3f}")  # fmt: skip
        total_b = sum(map(sum, cpu["before"].values()))
        total_a = sum(map(sum, cpu["after"].values()))
        print(f"all: before {total_b:.2f} after {total_a:.2f} CPU-s, "
              f"after / before {total_a / total_b:.3f}")  # fmt: skip
        for k in chunks:
            kept = {n: Path(tmp, f"{n}_{k}.npz") for n in trees}
            for name, tree in trees.items():
                _run(tree, k, caches[name], str(kept[name]))
            before, after = np.load(kept["before"]), np.load(kept["after"])
            worst = np.zeros(3)
            for key in before.files:
                x, y = before[key], after[key]
                assert np.array_equal(np.isnan(x), np.isnan(y)), key
                ok = ~np.isnan(x)
                rel = np.where(ok, np.abs(x - y) / np.maximum(np.abs(x), 1e-300), 0.0)
                worst = np.maximum(worst, rel.max(axis=1))
            print(f"chunk {k}: largest relative difference MNF {worst[0]:.2g}, "
                  f"TSD {worst[1]:.2g}, stop time {worst[2]:.2g}")  # fmt: skip


if __name__ == "__main__":
    main()
