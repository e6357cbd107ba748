"""Worst case over an uncertainty set against brute force: one slipmj.simulate call per
member and gain pair, reduced with Python's own max."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import slipmj
from slipmj.core.pareto import pareto_front
from slipmj.core.plant import Plant
from slipmj.errors import InputError
from slipmj.experiments import robust
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.uncertainty import parse

REPO = Path(__file__).resolve().parents[2]

KP = np.array([10.0, 10.0, 20.0, 40.0, 55.0, 100.0, 100.0])  # (N s/m)
KI = np.array([30.0, 500.0, 30.0, 140.0, 10.0, 10.0, 500.0])  # (N/m)


def brute_force(controller, members, duration=10.0):
    """Per gain pair: (max MNF, argmax, max TSD, argmax, all stopped), member by member."""
    out = []
    for kp, ki in zip(KP, KI):
        runs = [slipmj.simulate("1d", controller, kp, ki, m.plant, duration) for m in members]
        mnf = [float(r.mnf[0]) for r in runs]
        tsd = [float(r.tsd[0]) for r in runs]
        out.append(
            (
                max(mnf),
                mnf.index(max(mnf)),
                max(tsd),
                tsd.index(max(tsd)),
                all(bool(r.stopped[0]) for r in runs),
            )
        )
    return out


@pytest.mark.parametrize("controller", ["pi", "mpi"])
def test_worst_case_columns_match_per_member_runs(controller):
    s = parse(
        {
            "plant.mu": [0.5, 0.9],
            "plant.mass": [0.8, 1.2],
            "plant.v0": {"min": 0.5, "max": 2.0, "num": 2},
        }
    )
    w = robust.worst_case(controller, KP, KI, s)
    ref = brute_force(controller, s.members)
    np.testing.assert_allclose(w.mnf_worst, [r[0] for r in ref], rtol=1e-12)
    np.testing.assert_allclose(w.tsd_worst, [r[2] for r in ref], rtol=1e-12)
    assert w.worst_member_mnf.tolist() == [r[1] for r in ref]
    assert w.worst_member_tsd.tolist() == [r[3] for r in ref]
    assert w.stops_all.tolist() == [r[4] for r in ref]
    assert w.front.tolist() == pareto_front(w.points()).tolist()


def test_worst_case_with_lag_in_the_set_uses_the_piecewise_exact_solver():
    # T_act has no closed form: each member runs on the piecewise-exact solver.
    s = parse({"plant.tau": [0.0, 0.05], "plant.mu": [0.6, 0.8]})
    w = robust.worst_case("mpi", KP[:3], KI[:3], s, 3.0)
    ref = []
    for kp, ki in zip(KP[:3], KI[:3]):
        tsd = [float(slipmj.simulate("1d", "mpi", kp, ki, m.plant, 3.0).tsd[0]) for m in s.members]
        ref.append(max(tsd))
    np.testing.assert_allclose(w.tsd_worst, ref, rtol=1e-12)


def test_one_member_set_is_the_nominal_plant():
    # The paper's checked values (FACTS.md): PI 10/30 MNF 17.1926 N, TSD 0.48069 m.
    s = parse({"plant.mu": [0.7]})
    w = robust.worst_case("pi", [10.0], [30.0], s)
    assert w.mnf_worst[0] == pytest.approx(17.1926, abs=1e-4)
    assert w.tsd_worst[0] == pytest.approx(0.48069, abs=1e-5)
    assert bool(w.stops_all[0])


def test_a_diverged_member_makes_the_pair_nan_and_off_the_front():
    s = parse({"plant.mu": [0.5, 0.7, 0.9]})

    def run(controller, kp, ki, member, duration, **kw):
        r = robust.run_member(controller, kp, ki, member, duration, **kw)
        if member.index == 1:  # pretend the middle member blew up for the first pair
            r.mnf[0] = np.nan
        return r

    w = robust.worst_case("pi", KP, KI, s, run=run)
    assert np.isnan(w.mnf_worst[0]) and 0 not in w.front
    assert w.worst_member_mnf[0] == 1
    assert np.all(np.isfinite(w.mnf_worst[1:]))


def test_member_table_holds_each_members_own_run():
    s = parse({"plant.mu": [0.5, 0.9], "plant.v0": [1.0, 2.0]})
    t = robust.member_table("mpi", KP[:2], KI[:2], s)
    assert t.member.tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    for j, m in enumerate(s.members):
        r = slipmj.simulate("1d", "mpi", KP[:2], KI[:2], m.plant)
        np.testing.assert_array_equal(t.mnf[t.member == j], r.mnf)
        np.testing.assert_array_equal(t.tsd[t.member == j], r.tsd)


def test_force_needed_is_the_brute_force_minimum():
    rng = np.random.default_rng(3)
    mnf, tsd = rng.uniform(10, 50, 300), rng.uniform(0.01, 0.5, 300)
    tsd[5] = np.nan
    slips = np.array([0.005, 0.02, 0.1, 0.3, 1.0])
    got = robust.force_needed(mnf, tsd, slips)
    for s, g in zip(slips, got):
        ok = np.isfinite(tsd) & (tsd <= s)
        assert (np.isnan(g) and not ok.any()) or g == mnf[ok].min()


def test_price_of_robustness_is_zero_for_the_one_member_nominal_set():
    kp, ki = np.meshgrid(np.linspace(10, 100, 10), np.linspace(10, 500, 10))
    kp, ki = kp.ravel(), ki.ravel()
    nominal = slipmj.simulate("1d", "mpi", kp, ki, Plant())
    w = robust.worst_case("mpi", kp, ki, parse({"plant.mu": [0.7]}))
    price = robust.price_of_robustness(nominal.mnf, nominal.tsd, w, [0.05, 0.1, 0.2])
    np.testing.assert_array_equal(price.extra, 0.0)
    wider = robust.worst_case("mpi", kp, ki, parse({"plant.mu": [0.5, 0.7]}))
    dearer = robust.price_of_robustness(nominal.mnf, nominal.tsd, wider, [0.05, 0.1, 0.2])
    assert np.all(dearer.extra > 0)  # less friction in the set: more force for each bound


@pytest.fixture(scope="module")
def coarse_worst():
    """MPI on a coarse grid over mu in {0.5, 0.9} x v0 in {1, 2} m/s, with each member's
    own run kept for the brute-force verdicts."""
    from slipmj.core.grids import gain_grid

    kp, ki = gain_grid(np.linspace(10, 100, 10), np.linspace(10, 500, 8))
    s = parse({"plant.mu": [0.5, 0.9], "plant.v0": [1.0, 2.0]})
    runs = [slipmj.simulate("1d", "mpi", kp, ki, m.plant) for m in s.members]
    return robust.worst_case("mpi", kp, ki, s), runs


@pytest.mark.parametrize(
    "max_force, max_slip, feasible",
    [(40.0, 0.1, False), (100.0, 0.5, True), (60.0, 0.3, True), (45.0, 0.15, False)],
)
def test_robust_feasible_gains_against_every_member(coarse_worst, max_force, max_slip, feasible):
    from slipmj.core.feasible import describe

    w, runs = coarse_worst
    # Brute force: a pair is robustly feasible iff every member keeps both bounds.
    every = np.all([(r.mnf <= max_force) & (r.tsd <= max_slip) for r in runs], axis=0)
    f = robust.feasibility(w, max_force=max_force, max_slip=max_slip)
    assert f.feasible is feasible is bool(every.any())
    text = describe(f, "MPI", members=len(w.members))
    if feasible:
        for g in f.gains:  # each listed pair keeps the bounds on every member
            i = np.flatnonzero((w.kp == g["kp"]) & (w.ki == g["ki"]))[0]
            assert every[i]
        assert "robust Pareto-optimal gain pair(s) whose worst case over 4 plants" in text
    else:
        assert "slip suppression is impossible for this set (4 plants)" in text
        # The nearest miss is the front point needing the smallest common growth.
        margin = np.maximum(w.mnf_worst / max_force, w.tsd_worst / max_slip)
        assert f.scale == pytest.approx(margin.min(), rel=1e-12) and f.scale > 1


def test_folds_of_member_slices_join_to_the_whole_fold():
    """A NaN member and ties included: the set folded in slices of 1, 2 and 3 members and
    joined in order equals the fold of the whole set, member numbers included."""
    s = parse({"plant.mu": [0.5, 0.7, 0.9], "plant.mass": [0.8, 1.2]})
    members = s.members
    kp, ki = np.concatenate([KP, KP[:2]]), np.concatenate([KI, KI[:2]])  # ties: repeated pairs

    def run(controller, kp, ki, member, duration, **kw):
        r = robust.run_member(controller, kp, ki, member, duration, **kw)
        if member is members[3]:  # one member diverges on one pair
            r = dataclasses.replace(r, mnf=np.where(np.arange(kp.size) == 2, np.nan, r.mnf))
        if member is members[4]:  # and one ties with the member before it
            r = robust.run_member(controller, kp, ki, members[3], duration, **kw)
        return r

    whole = robust.fold_members("pi", kp, ki, members, run=run)
    for size in (1, 2, 3):
        joined = None
        for start in range(0, len(members), size):
            part = robust.fold_members("pi", kp, ki, members[start : start + size], start, run=run)
            joined = part if joined is None else robust.join(joined, part)
        for k in robust.FOLDED:
            np.testing.assert_array_equal(joined[k], whole[k], err_msg=k)
    assert np.isnan(whole["mnf_worst"][2]) and whole["worst_member_mnf"][2] == 3


def test_an_interrupted_robust_run_resumes_to_identical_tables(tmp_path, monkeypatch):
    """Member chunks of 3 members, PI's and MPI's of the same members computed together: a
    run stopped in the second pair of chunks keeps the first pair in parts/; run again, it
    computes only the rest, and its tables equal those of an uninterrupted run in a fresh
    folder byte for byte."""
    from slipmj.experiments import robust_run, runner, schema

    spec = {
        "name": "robust_resume",
        "controller": ["pi", "mpi"],
        "sweep": {
            "kp": {"start": 10, "stop": 100, "num": 4},
            "ki": {"start": 10, "stop": 500, "num": 5},
        },
        "uncertainty": {"plant.mu": [0.5, 0.7, 0.9], "plant.mass": [0.8, 1.0, 1.2]},
        "figures": [],
    }
    exp = schema.from_mapping(spec, "<test>")
    monkeypatch.setattr(robust_run, "RUNS_PER_CHUNK", 3 * 20)  # 3 members a chunk
    real = robust.run_member
    calls = []

    def counting(controller, kp, ki, member, *args, **kwargs):
        calls.append(member.index)
        if stop_after is not None and len(calls) > stop_after:
            raise KeyboardInterrupt
        return real(controller, kp, ki, member, *args, **kwargs)

    monkeypatch.setattr(robust, "run_member", counting)
    out = tmp_path / "run"
    stop_after = 8  # members 0-2 for both controllers, then one member into the next chunks
    with pytest.raises(KeyboardInterrupt):
        runner.run_experiment(exp, out, figures=False)
    kp, ki = RunPlan.of(exp).gains
    assert len(robust_run.member_chunks(exp, RunPlan.of(exp).controllers[0], kp, ki)) == 3
    assert len(list((out / "parts").glob("*.npz"))) == 2 + 2  # nominal chunks + 2 member chunks
    assert not (out / "results.csv").exists()

    calls.clear()
    stop_after = None
    runner.run_experiment(exp, out, figures=False)
    assert sorted(calls) == sorted(2 * list(range(3, 9)))  # members 3-8, both controllers
    tables = ("results.csv", "robust_pareto.csv", "members.csv")
    resumed = {t: (out / t).read_text() for t in tables}

    calls.clear()
    runner.run_experiment(exp, out, figures=False)
    assert calls == []  # everything reused

    monkeypatch.setattr(robust, "run_member", real)
    runner.run_experiment(exp, tmp_path / "fresh", figures=False)
    for t in tables:
        assert (tmp_path / "fresh" / t).read_text() == resumed[t], t


def test_member_chunks_on_a_pool_that_finishes_them_out_of_order(tmp_path, monkeypatch):
    """A pool yields member chunks as they finish, in any order: the folds are joined in
    member order, so the tables equal those of this process's serial run."""
    from slipmj.experiments import robust_run, runner, schema
    from slipmj.experiments.pool import SerialPool

    class Backwards(SerialPool):
        def run(self, fn, tasks):
            for i in reversed(range(len(tasks))):
                yield i, fn(*tasks[i])

    spec = {
        "name": "robust_pool",
        "controller": ["mpi"],
        "sweep": {
            "kp": {"start": 10, "stop": 100, "num": 4},
            "ki": {"start": 10, "stop": 500, "num": 5},
        },
        "uncertainty": {"plant.mu": [0.5, 0.6, 0.7, 0.8, 0.9], "plant.v0": [0.5, 2.0]},
        "figures": [],
    }
    exp = schema.from_mapping(spec, "<test>")
    monkeypatch.setattr(robust_run, "RUNS_PER_CHUNK", 3 * 20)  # 4 chunks: 3 + 3 + 3 + 1
    runner.run_experiment(exp, tmp_path / "serial", figures=False)
    runner.run_experiment(exp, tmp_path / "pool", figures=False, pool=Backwards())
    for t in ("results.csv", "robust_pareto.csv", "members.csv"):
        assert (tmp_path / "pool" / t).read_text() == (tmp_path / "serial" / t).read_text(), t


def test_pi_and_mpi_folded_together_equal_their_own_folds():
    """On the closed form the two laws are solved in one call per member; the reference is
    each law's own fold through simulate (a wrapper of run_member takes that path)."""
    s = parse({"plant.mu": [0.5, 0.9], "plant.v0": [0.5, 2.0], "plant.mass": [0.8, 1.2]})
    kp, ki = np.repeat(np.linspace(10, 100, 7), 9), np.tile(np.linspace(10, 500, 9), 7)

    def own(*args, **kwargs):
        return robust.run_member(*args, **kwargs)

    together = robust.fold_many(["pi", "mpi"], kp, ki, s.members)
    for law, joint in zip(["pi", "mpi"], together):
        alone = robust.fold_members(law, kp, ki, s.members, run=own)
        for k in robust.FOLDED:
            np.testing.assert_array_equal(joint[k], alone[k], err_msg=f"{law} {k}")


def test_member_table_on_the_closed_form_stacks_members_to_the_same_bits(monkeypatch):
    """Members solved many per call (their plants repeated over the gains), in groups of
    a few: the same numbers as one simulate call per member."""
    s = parse({"plant.mu": [0.5, 0.9], "plant.v0": [0.0, 2.0], "plant.disturbance": [-9.81, 1.0]})
    kp, ki = np.repeat(np.linspace(10, 100, 5), 6), np.tile(np.linspace(10, 500, 6), 5)

    def own(*args, **kwargs):
        return robust.run_member(*args, **kwargs)

    monkeypatch.setattr(robust, "_STACKED_RUNS", 3 * kp.size)  # 3 members a call
    real, used = robust._stacked_member_table, []
    monkeypatch.setattr(robust, "_stacked_member_table", lambda *a: used.append(1) or real(*a))
    for law in ("pi", "mpi"):
        stacked = robust.member_table(law, kp, ki, s)
        looped = robust.member_table(law, kp, ki, s, run=own)
        for k in ("member", "pair", "kp", "ki", "mnf", "tsd", "stop_time"):
            np.testing.assert_array_equal(getattr(stacked, k), getattr(looped, k), err_msg=k)
    assert len(used) == 2  # the stacked path ran, once per law


@pytest.mark.parametrize("tool", ["verify", "study"])
@pytest.mark.parametrize(
    "argv, says",
    [
        (["fig08_mpi_pareto.yaml"], "fig08_mpi_pareto.yaml: uncertainty: missing"),
        (["robust_mpi.yaml", "--set", "bogus=1"], "bogus: unknown key"),
    ],
)
def test_robust_tools_refuse_a_file_in_one_line(tool, argv, says, capsys, tmp_path):
    """Both ``slipmj robust`` tools load their file with robust_run.load_robust: a file
    without a set, or a bad key, is one line on stderr and exit status 2."""
    from slipmj.cli import main
    from slipmj.experiments.robust_run import load_robust

    path = str(REPO / "experiments" / argv[0])
    extra = ["--gains", "10", "20"] if tool == "verify" else ["--out", str(tmp_path / "f.png")]
    assert main(["robust", tool, path, *argv[1:], *extra]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    with pytest.raises(InputError, match=says):
        load_robust(path, argv[2:])


def test_the_bench_s_lag_set_is_experiments_robust_lag_yaml():
    """``slipmj bench --only robust`` times the lag set it builds itself: the same plants,
    gains, controllers, duration and bounds as the shipped file the docs time."""
    from slipmj.analysis.robust_bench import lag_experiment
    from slipmj.experiments.robust_run import load_robust

    shipped, built = load_robust(REPO / "experiments" / "robust_lag.yaml"), lag_experiment()
    assert [m.plant for m in built.uncertainty.members] == [
        m.plant for m in shipped.uncertainty.members
    ]
    for a, b in zip(RunPlan.of(built).gains, RunPlan.of(shipped).gains):
        np.testing.assert_array_equal(a, b)
    assert RunPlan.of(built).controllers == RunPlan.of(shipped).controllers
    plants = [[c.plant for c in RunPlan.of(e).cases] for e in (built, shipped)]
    assert plants[0] == plants[1]
    assert (built.duration, built.bounds, built.method) == (
        shipped.duration,
        shipped.bounds,
        shipped.method,
    )


def test_robust_study_writes_the_figure_and_the_worst_case_of_every_member(tmp_path, capsys):
    """``slipmj robust study`` on a small grid and set: the figure, and a JSON summary
    whose worst case at the chosen pair is the largest MNF and TSD of the set's members
    there, each member solved on its own by the closed form."""
    import json

    from slipmj.cli import main
    from slipmj.onedim import closed_form

    out = tmp_path / "study.png"
    small = [
        "sweep.kp=[10, 20, 40]",
        "sweep.ki=[10, 30, 100]",
        "uncertainty={plant.mu: [0.6, 0.8], plant.mass: [0.9, 1.1]}",
    ]
    sets = [x for s in small for x in ("--set", s)]
    path = str(REPO / "experiments" / "robust_mpi.yaml")
    assert main(["robust", "study", path, *sets, "--chosen", "20", "30", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    (summary,) = json.loads(out.with_suffix(".json").read_text())
    assert json.loads(capsys.readouterr().out)[0]["chosen"] == summary["chosen"]
    chosen = summary["chosen"]
    assert (chosen["kp"], chosen["ki"], summary["members"], summary["pairs"]) == (20, 30, 4, 9)
    runs = [
        closed_form.solve("mpi", 20.0, 30.0, Plant(mu=mu, mass=m), 10.0)
        for mu in (0.6, 0.8)
        for m in (0.9, 1.1)
    ]
    assert chosen["mnf_worst"] == pytest.approx(max(r.mnf[0] for r in runs), rel=1e-12)
    assert chosen["tsd_worst"] == pytest.approx(max(r.tsd[0] for r in runs), rel=1e-12)
