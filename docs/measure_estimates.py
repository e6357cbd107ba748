"""How close the run estimate comes to the run: every ladder rung, estimated, then run.

    python3 docs/measure_estimates.py                      # every rung, a 3 x 3 sub-grid, 2 s
    python3 docs/measure_estimates.py --rungs L0,L2 --duration 10 --kp 10,55,100 --ki 10,80,500

For each rung the ladder file (experiments/ladder/ladder.yaml) is narrowed to the rung and
the sub-grid, estimated as `slipmj run` estimates it (slipmj.experiments.chunks.
estimate_run with the step costs measured now), then its chunks are computed one after
the other in this process and timed. Printed per rung: the step, the estimated and the
measured seconds and their ratio, and when the runs end: the 1-D model's prediction
against the loop's own ``ended_at`` (the sum over runs and the latest, s), which does
not depend on the machine's load (the prediction counts the measured share of stopped
runs that come to rest, which the estimate's calibration probes). The load average is
printed before and after: on a shared machine the timings are only as steady as the load.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from slipmj.experiments import chunks, schema
from slipmj.experiments.plan import RunPlan
from slipmj.gripper import run_cost
from slipmj.simulation import mujoco_timestep

LADDER = Path(__file__).resolve().parents[1] / "experiments" / "ladder" / "ladder.yaml"
RUNGS = "L0,L1,L2,L3-block,L3-block-com10mm,L3-block-com15mm,L3-finger,L3-jaws"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rungs", default=RUNGS)
    p.add_argument("--kp", default="10,55,100", help="K_P values, N s/m")
    p.add_argument("--ki", default="10,80,500", help="K_I values, N/m")
    p.add_argument("--duration", type=float, default=2.0, help="s")
    args = p.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print(
        "| rung | step (s) | estimated (s) | measured (s) | measured / estimated "
        "| runs' ends, sum predicted / ended_at (s) | latest predicted / ended_at (s) "
        "| stopped runs that settle (probe) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for rung in args.rungs.split(","):
        sets = [
            f"vary.rung=[{rung}]",
            f"ladder.reference={rung}",
            f"sweep.kp=[{args.kp}]",
            f"sweep.ki=[{args.ki}]",
            f"duration={args.duration}",
            "figures=[]",
        ]
        exp = schema.load(LADDER, sets)
        work = RunPlan.of(exp)
        estimate = chunks.estimate_run(work, calibrate=True)
        kp, ki = work.gains
        predicted, ended = [], []
        t0 = time.perf_counter()
        for chunk in chunks.plan(work):
            part = chunks.compute(work, chunk)
            ended.append(np.asarray(part["extra_ended_at"], float))
        seconds = time.perf_counter() - t0
        case = work.cases[0]
        settings = work.gripper_for(case)
        step = mujoco_timestep(exp.dt, settings)
        settled, tail = run_cost.early_ends(settings, step)
        for chunk in chunks.plan(work):
            ends = run_cost.expected_ends(
                chunk.controller,
                kp[chunk.start : chunk.stop],
                ki[chunk.start : chunk.stop],
                case.plant,
                exp.duration,
                settled=settled,
                tail=tail,
            )
            predicted.append(ends)
        pred, real = np.concatenate(predicted), np.concatenate(ended)
        share = run_cost.step_cost(settings, 2).settled_share  # measured by the estimate above
        stopped = pred < exp.duration
        pred = np.where(stopped, share * pred + (1 - share) * exp.duration, pred)
        print(
            f"| {rung} | {step:g} | {estimate.seconds:.1f} | {seconds:.1f} | "
            f"{seconds / estimate.seconds:.2f} | {pred.sum():.2f} / {real.sum():.2f} | "
            f"{pred.max():.3f} / {real.max():.3f} | {share:.2f} |",
            flush=True,
        )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
