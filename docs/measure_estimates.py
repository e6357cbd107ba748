"""How close the run estimate comes to the run: every ladder rung, estimated, then run.

    python3 docs/measure_estimates.py                      # every rung, a 3 x 3 sub-grid, 10 s
    python3 docs/measure_estimates.py --rungs L0,L2 --duration 10 --kp 10,55,100 --ki 10,80,500
    python3 docs/measure_estimates.py --estimate-only --full   # the ladder's own grid, 10 s

For each rung the ladder file (experiments/ladder/ladder.yaml) is narrowed to the rung and
the sub-grid, estimated as `slipmj run` estimates it (slipmj.experiments.chunks.
estimate_run with the step costs and the runs' ends measured now: the estimate's own
seconds are printed beside it), then its chunks are computed one after the other in this
process and timed (``--repeat N``: N times, the quickest kept). Printed per rung: the
step, the estimated and the measured seconds, their ratio and whether it lies inside
[0.7, 1.3], and when the runs end: the 1-D model's prediction, the estimate's (where the
load turns the object, the prediction scaled by the probe of a few gains on the model,
slipmj.gripper.end_probe) and the loop's own ``ended_at`` (the sum over runs and the
latest, s), which do not depend on the machine's load. The load average is printed
before and after: on a shared machine the timings are only as steady as the load.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from slipmj.experiments import chunks, schema
from slipmj.experiments.plan import RunPlan
from slipmj.gripper import end_probe, run_cost
from slipmj.gripper.stepping import default_nthread
from slipmj.simulation import mujoco_timestep

LADDER = Path(__file__).resolve().parents[1] / "experiments" / "ladder" / "ladder.yaml"
#: The band the estimate must hit: measured / estimated (-).
LOW, HIGH = 0.7, 1.3
RUNGS = "L0,L1,L2,L3-block,L3-block-com10mm,L3-block-com15mm,L3-finger,L3-jaws"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rungs", default=RUNGS)
    p.add_argument("--kp", default="10,55,100", help="K_P values, N s/m")
    p.add_argument("--ki", default="10,80,500", help="K_I values, N/m")
    # the paper's 10 s, as the runs have it: 2 s runs take a few seconds per rung, which
    # this machine times no better than +-30 % (the same work 2.4-3.6 s within an hour)
    p.add_argument("--duration", type=float, default=10.0, help="s")
    p.add_argument("--full", action="store_true", help="the ladder file's own grid and duration")
    p.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="run each rung this many times and keep the quickest (as the estimate's "
        "calibration keeps its quickest timing): steadier on a shared machine",
    )
    p.add_argument(
        "--estimate-only",
        action="store_true",
        help="print each rung's estimate and the estimate's own seconds; run nothing",
    )
    args = p.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    if args.estimate_only:
        _estimates_only(args)
        print(f"load average after: {os.getloadavg()[0]:.2f}")
        return
    print(
        "| rung | step (s) | estimated (s) | measured (s) | measured / estimated | inside "
        f"[{LOW}, {HIGH}] | the estimate's own (s) | runs' ends, sum 1-D / estimated / "
        "ended_at (s) | latest 1-D / estimated / ended_at (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    inside_all = True
    for rung in args.rungs.split(","):
        exp = schema.load(LADDER, _sets(args, rung))
        work = RunPlan.of(exp)
        t0 = time.perf_counter()
        estimate = chunks.estimate_run(work, calibrate=True)
        own = time.perf_counter() - t0
        kp, ki = work.gains
        one_d, probed, ended = [], [], []
        times = []
        for _ in range(args.repeat):  # the same work each time: the quickest is kept
            ended = []
            t0 = time.perf_counter()
            for chunk in chunks.plan(work):
                part = chunks.compute(work, chunk)
                ended.append(np.asarray(part["extra_ended_at"], float))
            times.append(time.perf_counter() - t0)
        seconds = min(times)
        case = work.cases[0]
        step = mujoco_timestep(exp.dt, work.gripper_for(case))
        settings = work.gripper_for(case).with_timestep(step)
        rules = run_cost.end_rules(settings)
        for chunk in chunks.plan(work):
            gains = kp[chunk.start : chunk.stop], ki[chunk.start : chunk.stop]
            args_ = (chunk.controller, *gains, case.plant, exp.duration)
            one_d.append(run_cost.expected_ends(*args_, rules))
            if rules.turns:  # the estimate's own probe (made above, reused from its cache)
                probed.append(end_probe.probed_ends(*args_, settings, rules, default_nthread())[0])
            else:
                probed.append(one_d[-1])
        pred, est, real = (np.concatenate(x) for x in (one_d, probed, ended))
        ratio = seconds / estimate.seconds
        inside = LOW <= ratio <= HIGH
        inside_all &= inside
        print(
            f"| {rung} | {step:g} | {estimate.seconds:.1f} | {seconds:.1f} | {ratio:.2f} | "
            f"{'yes' if inside else 'NO'} | {own:.1f} | {pred.sum():.2f} / {est.sum():.2f} / "
            f"{real.sum():.2f} | {pred.max():.3f} / {est.max():.3f} / {real.max():.3f} |",
            flush=True,
        )
    print(f"every rung inside [{LOW}, {HIGH}]: {'yes' if inside_all else 'NO'}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def _sets(args, rung: str) -> list[str]:
    """The ladder file narrowed to ``rung`` (and the sub-grid, unless ``--full``)."""
    sets = [f"vary.rung=[{rung}]", f"ladder.reference={rung}", "figures=[]"]
    if not args.full:
        sets += [f"sweep.kp=[{args.kp}]", f"sweep.ki=[{args.ki}]", f"duration={args.duration}"]
    return sets


def _estimates_only(args) -> None:
    """Each rung's estimate, and what making it cost (the step-cost calibration and,
    where the load turns the object, the probe of when runs end), s."""
    print("| rung | estimated (s) | the estimate's own (s) | own / estimated | ends probed |")
    print("|---|---|---|---|---|")
    for rung in args.rungs.split(","):
        work = RunPlan.of(schema.load(LADDER, _sets(args, rung)))
        t0 = time.perf_counter()
        estimate = chunks.estimate_run(work, calibrate=True)
        own = time.perf_counter() - t0
        probed = "yes" if "ends probed" in estimate.what else "no"
        print(
            f"| {rung} | {estimate.seconds:.1f} | {own:.1f} | {own / estimate.seconds:.1%} | "
            f"{probed} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
