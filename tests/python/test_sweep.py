"""Parameter studies (issue 10): ``mrsfd sweep`` and ``mrsfd.sweep`` on the local engine and a
real Dask LocalCluster with worker processes, the resumable Parquet dataset (atomic parts,
SIGKILL, a different study refused), failed points as rows, landscapes."""

from __future__ import annotations

import doctest
import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import mrsfd
import numpy as np
import pandas as pd
import pytest
from mrsfd.cli import main
from mrsfd.sweep import StudyMismatchError
from mrsfd.sweep.design import Design
from mrsfd.sweep.engines import chunks_of, local_cluster
from mrsfd.sweep.store import read_sweep

#: A small study: 2 x 2 x 2 points that differ before the start (ψ) and after it (T, ΔT).
SMALL = {"psi": "0,240", "T": "10.5,10.7", "dT": "0.2,0.6"}
#: 150 points in chunks of 5: long enough to stop part-way.
RESUMED = ["--param", "T=10.3:11.1:15", "--param", "dT=0.1:1.0:10", "--chunk-size", "5"]
#: The one column that is not a pure function of the point.
TIMING = ["run_wall_time_s"]


def _pure(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.drop(columns=TIMING).reset_index(drop=True)


@pytest.fixture(scope="module")
def dask_client():
    """A LocalCluster of two worker processes (one thread each), as ``--dask-local 2``."""
    pytest.importorskip("distributed")
    with local_cluster(2) as client:
        client.wait_for_workers(2, timeout=60)
        yield client


def test_the_parameter_and_design_examples_run():
    import mrsfd.sweep.design
    import mrsfd.sweep.params

    for module in (mrsfd.sweep.params, mrsfd.sweep.design):
        failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert tried > 0 and failures == 0, module.__name__


def test_dask_and_local_engines_give_the_same_rows_bitwise(dask_client, tmp_path):
    events = []
    local = mrsfd.sweep(SMALL, chunk_size=3, on_progress=events.append)
    assert list(local.columns[:4]) == ["point", "psi", "T", "dT"]
    assert local["point"].tolist() == list(range(8))
    assert (local["status"] == 0).all() and local["error"].eq("").all()
    done = [e.done for e in events]
    assert done[0] == 0 and sorted(np.diff(done)) == [2, 3, 3]  # chunks of 3, 3, 2 points
    assert events[-1].computed == 8 and events[-1].points == 8
    assert set(local.attrs["computed_by"].values()) == {("local", os.getpid())}
    # Another chunk size, two worker processes with one core thread each, through Parquet.
    remote = mrsfd.sweep(
        SMALL, engine="dask", client=dask_client, chunk_size=2, out=tmp_path / "d.parquet"
    )
    # Every chunk ran in a worker process of the cluster (not here: no silent fallback).
    workers = dask_client.run(os.getpid)
    assert sorted(remote.attrs["computed_by"]) == [0, 1, 2, 3]
    for worker, pid in remote.attrs["computed_by"].values():
        assert workers.get(worker) == pid != os.getpid()
    one_chunk = mrsfd.sweep(SMALL, chunk_size=8)
    for other in (remote, one_chunk):
        pd.testing.assert_frame_equal(_pure(other), _pure(local), check_exact=True)
        for column in ("R_um", "R_run_um", "min_film_thickness_um"):
            assert np.array_equal(other[column].to_numpy(), local[column].to_numpy())
    # Grid order: the first parameter varies slowest.
    assert local["psi"].tolist() == [0.0] * 4 + [240.0] * 4
    assert local["dT"].tolist()[:2] == [0.2, 0.6]


def test_the_command_runs_on_a_scheduler_and_on_a_local_cluster(dask_client, tmp_path, capsys):
    config = _short_base(tmp_path)
    argv = ["--param", "T=10.5,10.7", "--param", "dT=0.2,0.6", "--config", str(config)]
    reference = mrsfd.sweep({"T": "10.5,10.7", "dT": "0.2,0.6"}, config=mrsfd.load_config(config))
    address = dask_client.scheduler.address
    cluster = dask_client.run(os.getpid)  # worker address -> process id
    remote = _sweep_json(
        [*argv, "--scheduler", address, "--chunk-size", "1", "--out", str(tmp_path / "s")], capsys
    )
    assert remote["engine"] == "dask" and remote["computed"] == 4
    assert sum(w["chunks"] for w in remote["workers"]) == 4
    assert all(cluster.get(w["worker"]) == w["pid"] != os.getpid() for w in remote["workers"])
    local = _sweep_json(
        [*argv, "--dask-local", "1", "--chunk-size", "2", "--out", str(tmp_path / "l")], capsys
    )
    assert local["engine"] == "dask" and sum(w["chunks"] for w in local["workers"]) == 2
    for w in local["workers"]:  # worker processes of their own, started and stopped here
        assert w["worker"].startswith("tcp://") and w["worker"] not in cluster
        assert w["pid"] != os.getpid() and w["pid"] not in cluster.values()
    for out in ("s", "l"):
        rows = read_sweep(tmp_path / out)
        pd.testing.assert_frame_equal(_pure(rows), _pure(reference), check_exact=True)


def test_a_worker_killed_mid_study_loses_and_repeats_nothing(dask_client, tmp_path):
    params = {"psi": "0,240", "T": "10.4:10.8:3", "dT": "0.2,0.6"}
    config = mrsfd.load_config(_short_base(tmp_path))
    reference = mrsfd.sweep(params, config=config)
    pids = dask_client.run(os.getpid)
    killed: dict = {}

    def kill(progress):  # as the first chunk comes back, SIGKILL a worker with chunks to do
        if progress.done == 0 or killed:
            return
        deadline = time.monotonic() + 10
        while not (busy := {w: k for w, k in dask_client.processing().items() if k}):
            assert time.monotonic() < deadline, "no chunk left in flight to lose"
            time.sleep(0.005)
        worker = sorted(busy)[0]
        killed.update(worker=worker, pid=pids[worker], keys=list(busy[worker]))
        os.kill(pids[worker], signal.SIGKILL)

    try:
        rows = mrsfd.sweep(
            params,
            config=config,
            engine="dask",
            client=dask_client,
            chunk_size=1,
            out=tmp_path / "k.parquet",
            on_progress=kill,
        )
    finally:
        dask_client.wait_for_workers(2, timeout=60)  # the nanny starts it again
    assert killed and killed["pid"] not in dask_client.run(os.getpid).values()
    # Every point once, as if nothing had happened; the lost chunks were computed elsewhere.
    pd.testing.assert_frame_equal(_pure(rows), _pure(reference), check_exact=True)
    computed_by = rows.attrs["computed_by"]
    assert sorted(computed_by) == list(range(12)) and rows.attrs["computed"] == 12
    lost = [int(str(key).rsplit("-", 1)[1]) for key in killed["keys"]]
    assert lost and all(computed_by[i][1] != killed["pid"] for i in lost)


def test_a_long_factor_is_checked_at_once(monkeypatch):
    """A factor of 10⁶ values (the limit) is checked on the base configuration at its two
    ends, not once per value (about 1 ms each: 17 minutes); a short one value by value."""
    import mrsfd.sweep.design as design_module

    calls = []
    apply = design_module.apply

    def counted(*args):
        calls.append(args[2])
        return apply(*args)

    monkeypatch.setattr(design_module, "apply", counted)
    design = Design.build({"T": "10.3:11.1:1000000"})
    assert design.size == design_module.MAX_POINTS == 1_000_000
    assert calls == [[10.3], [11.1]] and design.values[-1] == (11.1,)
    assert design.values[1] == (float(np.linspace(10.3, 11.1, 1_000_000)[1]),)
    calls.clear()
    with pytest.raises(mrsfd.InvalidInputError, match=r"dT \(current.duration_s\): -1 "):
        Design.build({"dT": "0.5,-1,0.6"})  # the value in the middle is checked too
    assert len(calls) == 2
    arc = np.full(200, 40.0)
    arc[150] = 40.5  # a vector is checked at once, and its bad value named
    with pytest.raises(mrsfd.InvalidInputError, match="arc_points: 40.5 .allowed: a whole"):
        Design.build({"simulation.arc_points": arc})
    assert Design.build({"simulation.arc_points": np.arange(20, 220)}).values[-1] == (219,)


def test_an_array_factor_is_one_dimensional_and_a_whole_number_never_wraps():
    """A 2-D array is refused by name (it was flattened without a word), and a whole-number
    parameter beyond int64 keeps its value (np.int64 wrapped 1e19 to a negative count)."""
    with pytest.raises(mrsfd.InvalidInputError, match=r"shape \(2, 2\).*one-dimensional"):
        Design.build({"T": np.array([[10.4, 10.5], [10.6, 10.7]])})
    big = Design.build({"simulation.max_steps": np.array([1e19, 2e6])})
    assert big.values[0] == (10**19,) and big.values[1] == (2_000_000,)


def test_the_bar_shows_from_the_start(tmp_path):
    """On a terminal the bar is up while a design of 10⁶ points is checked and prepared
    (seconds), before its first chunk."""
    import pty
    import select

    master, slave = pty.openpty()
    out = tmp_path / "big.parquet"
    argv = ["sweep", "--param", "T=10.3:11.1:1000000", "--out", str(out)]
    process = subprocess.Popen(
        [sys.executable, "-m", "mrsfd", *argv], stdout=slave, stderr=subprocess.PIPE
    )
    os.close(slave)
    text, order = "", []
    try:
        deadline = time.monotonic() + 120
        while "0/1000000" not in order and time.monotonic() < deadline:
            if select.select([master], [], [], 0.2)[0]:
                try:
                    text += os.read(master, 65536).decode("utf-8", "replace")
                except OSError:  # the child has gone
                    break
            for mark in ("checking the design", "preparing 1000000 points", "0/1000000"):
                if mark in text and mark not in order:
                    order.append(mark)
    finally:
        process.kill()
        process.wait()
        os.close(master)
    assert order == ["checking the design", "preparing 1000000 points", "0/1000000"], (
        order,
        process.stderr.read(),
    )


def test_configs_and_chunks_pickle():
    design = Design.build(SMALL)
    chunk = chunks_of(design, 3)[1]
    for value in (design.base, design.parameters, chunk):
        assert pickle.loads(pickle.dumps(value)) == value


def test_chunks_cover_every_point_once_and_keep_settled_orbits_together():
    design = Design.build({"T": "10.4:10.8:5", "psi": "0,120,240"})
    chunks = chunks_of(design, 5)
    points = sorted(p for c in chunks for p in c.points)
    assert points == list(range(design.size))
    for c in chunks:  # T changes after the start: one ψ per chunk of five
        assert len({v[1] for v in c.values}) == 1


def test_latin_hypercube_and_random_designs_are_seeded():
    params = {"T": "10.3:11.1", "dT": "0.1:1.0", "psi": "0,240"}
    lhs = Design.build(params, design="lhs", samples=8, seed=3)
    assert lhs.size == 16  # every sample at both phases
    t = np.array([v[0] for v in lhs.values[::2]])
    strata = np.floor((t - 10.3) / 0.8 * 8).astype(int)
    assert sorted(strata) == list(range(8))  # one sample in each eighth of the range
    assert Design.build(params, design="lhs", samples=8, seed=3).values == lhs.values
    assert Design.build(params, design="lhs", samples=8, seed=4).values != lhs.values
    rnd = Design.build(params, design="random", samples=5)
    assert all(10.3 <= v[0] < 11.1 and 0.1 <= v[1] < 1.0 for v in rnd.values)


def test_a_late_peak_does_not_hide():
    """The drop starts after the window [10.2, 11.2] s: R (the window's) stays the 1 A value,
    the peak after the window shows in R_run_um."""
    rows = mrsfd.sweep({"T": 11.5, "dT": 0.0})
    assert rows["status"].tolist() == [0]
    assert rows["R_run_um"][0] > rows["R_um"][0] + 1.0
    assert rows["time_of_max_run_s"][0] > 11.2


def test_failing_points_are_rows_and_the_rest_completes():
    rows = mrsfd.sweep(
        {
            "damper.film_model": "none",  # springs alone: the journal reaches the ring
            "rotor.unbalance_eccentricity_m": [5e-5, 5e-4],
            "simulation.t_end_s": [10.0, 11.5],  # 10 s is before the start (10.2 s)
        }
    )
    assert rows["status"].tolist() == [1, 0, 1, 2]
    assert rows["status_name"].tolist() == ["invalid input", "ok", "invalid input", "contact"]
    assert "t_end_s" in rows["error"][0] and "contact" not in rows["error"][0]
    assert "touches the damper ring" in rows["error"][3]
    assert np.isfinite(rows["R_um"][1]) and rows["error"][1] == ""
    assert rows["R_um"][[0, 2, 3]].isna().all()


def test_a_point_invalid_only_in_combination_is_a_row_naming_the_parameter():
    # Each value is fine on the article's damper; together the clearance exceeds half the gap.
    rows = mrsfd.sweep({"damper.gap_diameter_m": [0.08], "damper.clearance_m": [0.05]})
    assert rows["status"].tolist() == [1]
    assert rows["error"][0].startswith("invalid parameter damper.clearance_m: 0.05")
    assert "allowed" in rows["error"][0]


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--param", "rotor.foo=1"], "unknown parameter rotor.foo (allowed: rotor.disc_mass_kg"),
        (["--param", "Tee=1"], "unknown parameter Tee"),
        (["--param", "dT=-1,0.5"], "invalid parameter dT (current.duration_s): -1 (allowed: 0"),
        (["--param", "damper.clearance_m=0.5"], "invalid parameter damper.clearance_m: 0.5"),
        (["--param", "T=a:2:3"], "invalid parameter T (current.start_s)=a:2:3: 'a' is not"),
        (["--param", "T=10.3:11.1:0"], "N of START:STOP:N must be a positive integer"),
        (["--param", "psi=0:360"], "a range LO:HI is for --design random|lhs"),
        (["--param", "simulation.arc_points=1.5"], "simulation.arc_points: 1.5 (allowed: a"),
        (["--param", "damper.film_model=0:1:2"], "a name takes V or V1,V2"),
        (["--design", "lhs", "--param", "T=10:11"], "needs samples (--samples N)"),
        (["--design", "lhs", "--samples", "4", "--param", "T=1"], "at least one parameter as"),
        (["--param", "T=1", "--param", "current.start_s=2"], "current.start_s given twice"),
        (["--param", "speed.speed_rad_s=100"], 'for the speed of kind "cosine_ramp"'),
        ([], "nothing to sweep"),
        # Sizes nobody could mean: refused by name, with the limit, before anything is built.
        (["--param", "T=10.3:11.1:1000000000"], "=10.3:11.1:1000000000: N = 1000000000 values"),
        (["--param", "T=10.3:11.1:1000001"], "more than a sweep takes (at most 1000000 points)"),
        (
            ["--param", "T=10.3:11.1:1001", "--param", "dT=0.1:1.0:1000"],
            "a grid of 1001 x 1000 = 1001000 points: more than a sweep takes (at most 1000000",
        ),
        (
            ["--design", "lhs", "--samples", "500001", "--param", "T=10:11", "--param", "psi=0,1"],
            "a lhs design (500001 samples) of 500001 x 2 = 1000002 points",
        ),
        (
            ["--design", "random", "--samples", "2000000", "--param", "T=10:11"],
            "invalid samples: 2000000 (allowed: 1 to 1000000",
        ),
        (["--param", "dT=-1:1:100000"], "invalid parameter dT (current.duration_s): -1 (allowed"),
    ],
)
def test_bad_parameters_are_one_line_errors(argv, needle, tmp_path, capsys):
    out = tmp_path / "s.parquet"
    assert main(["sweep", *argv, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: error: "), captured.err
    assert needle in lines[0]
    assert not out.exists()  # nothing written for a study that cannot run


def _sweep_json(argv: list[str], capsys) -> dict:
    assert main(["sweep", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_study_file_is_the_same_study_and_a_different_one_is_refused(tmp_path, capsys):
    out = str(tmp_path / "study.parquet")
    study = tmp_path / "study.toml"
    study.write_text('[study]\nparams = { T = "10.5,10.7", dT = 0.4 }\n', encoding="utf-8")
    first = _sweep_json([str(study), "--out", out], capsys)
    assert (first["points"], first["computed"], first["failures"]) == (2, 2, {})
    assert first["best"]["params"].keys() == {"T", "dT"}
    # The same study from the command line: nothing to compute.
    again = _sweep_json(["--param", "T=10.5,10.7", "--param", "dT=0.4", "--out", out], capsys)
    assert (again["computed"], again["from_earlier_runs"]) == (0, 2)
    assert again["fingerprint"] == first["fingerprint"]
    parts = sorted(Path(out).glob("part-*.parquet"))
    before = {p: p.stat().st_mtime_ns for p in parts}
    assert main(["sweep", "--param", "T=10.5,10.8", "--param", "dT=0.4", "--out", out]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "holds a different study (differs in params" in err[0], err
    assert {p: p.stat().st_mtime_ns for p in sorted(Path(out).glob("part-*"))} == before
    with pytest.raises(StudyMismatchError, match="different study"):
        mrsfd.sweep({"T": [10.5, 10.7], "dT": 0.4, "psi": 0}, out=out)
    rows = read_sweep(out)
    meta = rows.attrs["study"]
    assert meta["params"][0] == {"name": "T", "field": "current.start_s", "values": [10.5, 10.7]}
    assert "[current]" in meta["base_config_toml"] and meta["mrsfd_version"]


def test_every_part_carries_the_study_in_its_schema(tmp_path):
    import pyarrow.parquet as pq

    out = tmp_path / "m.parquet"
    rows = mrsfd.sweep({"T": [10.5, 10.7]}, out=out, chunk_size=1)
    parts = sorted(out.glob("part-*.parquet"))
    assert [p.name for p in parts] == ["part-00000.parquet", "part-00001.parquet"]
    manifest = json.loads((out / "_study.json").read_text(encoding="utf-8"))
    for part in parts:
        meta = json.loads(pq.read_schema(part).metadata[b"mrsfd.study"])
        assert meta["fingerprint"] == manifest["fingerprint"] == rows.attrs["fingerprint"]
        assert meta["base_config_toml"] == manifest["study"]["base_config_toml"]
    assert pd.read_parquet(out).shape[0] == 2  # a plain Parquet dataset for other tools


def _short_base(tmp_path: Path) -> Path:
    """A base configuration whose runs end at 10.8 s (0.6 s after the settled start): the
    sweeps that test storage cost a fraction of the article's full run-up."""
    config = tmp_path / "short.toml"
    config.write_text("[simulation]\nt_end_s = 10.8\n", encoding="utf-8")
    return config


#: 60 short points in 20 chunks of 3 (with ``--config`` of :func:`_short_base`).
KILLED = ["--param", "T=10.3:11.1:10", "--param", "dT=0.1:1.0:6", "--chunk-size", "3"]


def test_a_part_names_a_long_factor_by_its_count(tmp_path):
    """A design of 10⁶ values would put 20 MB of definition into every part's schema: a
    factor of more than PART_VALUES values is there by its count, in _study.json whole."""
    import pyarrow.parquet as pq
    from mrsfd.sweep.store import PART_VALUES, SweepStore

    values = [10.3 + 1e-4 * i for i in range(PART_VALUES + 1)]
    definition = {
        "params": [
            {"name": "T", "field": "current.start_s", "values": values},
            {"name": "dT", "field": "current.duration_s", "values": [0.2, 0.6]},
        ],
        "points": 2 * len(values),
    }
    store = SweepStore(
        tmp_path / "long", definition, "f" * 64, chunk_size=None, default_chunk_size=8
    )
    part = store.write(0, pd.DataFrame({"point": np.arange(8), "R_um": np.ones(8)}))
    raw = pq.read_schema(part).metadata[b"mrsfd.study"]
    meta = json.loads(raw)
    assert len(raw) < 2000 and meta["fingerprint"] == "f" * 64
    assert meta["params"][0] == {
        "name": "T",
        "field": "current.start_s",
        "values_count": PART_VALUES + 1,
        "values_in": "_study.json",
    }
    assert meta["params"][1] == definition["params"][1]  # a short one as it is
    manifest = json.loads((tmp_path / "long" / "_study.json").read_text(encoding="utf-8"))
    assert manifest["study"]["params"][0]["values"] == values
    assert len(read_sweep(tmp_path / "long")) == 8


def test_resume_after_sigkill_computes_only_the_missing_chunks(tmp_path, capsys):
    out = tmp_path / "killed.parquet"
    argv = [*KILLED, "--config", str(_short_base(tmp_path))]
    env = {**os.environ, "MRSFD_TRACEBACK": "1"}
    process = subprocess.Popen(
        [sys.executable, "-m", "mrsfd", "sweep", *argv, "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )
    try:
        deadline = time.monotonic() + 60
        while len(list(out.glob("part-*.parquet"))) < 3:
            assert process.poll() is None, process.stderr.read() if process.stderr else ""
            assert time.monotonic() < deadline
            time.sleep(0.005)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == -signal.SIGKILL
    finished = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("part-*")}
    assert 3 <= len(finished) < 20, "the kill came too late to test a resume"
    # A write cut short by a kill leaves a temporary part: resuming removes it.
    stale = out / f".part-00019.parquet.{process.pid}.tmp"
    stale.write_bytes(b"PAR1 half a part")

    resumed = _sweep_json([*argv, "--out", str(out)], capsys)
    assert resumed["computed"] == 60 - 3 * len(finished)
    assert resumed["from_earlier_runs"] == 3 * len(finished)
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("part-*")}
    assert {name: after[name] for name in finished} == finished  # not written again
    assert len(after) == 20 and not stale.exists() and not list(out.glob(".*tmp"))
    rows = read_sweep(out)
    assert rows["point"].tolist() == list(range(60)) and rows.attrs["complete"]
    assert (rows["status"] == 0).all()
    # The killed and resumed dataset is the uninterrupted sweep, to the bit.
    whole = mrsfd.sweep(
        {"T": "10.3:11.1:10", "dT": "0.1:1.0:6"},
        config=mrsfd.load_config(_short_base(tmp_path)),
        chunk_size=3,
    )
    pd.testing.assert_frame_equal(_pure(rows), _pure(whole), check_exact=True)


#: Four short points in four chunks (with ``--config`` of :func:`_short_base`).
FOUR = ["--param", "T=10.5,10.7", "--param", "dT=0.2,0.6", "--chunk-size", "1"]


def test_a_damaged_part_is_named_and_computed_again(tmp_path, capsys):
    out = tmp_path / "damaged.parquet"
    argv = [*FOUR, "--config", str(_short_base(tmp_path)), "--out", str(out)]
    assert main(["sweep", *argv]) == 0
    capsys.readouterr()
    whole = read_sweep(out)
    parts = sorted(out.glob("part-*.parquet"))
    assert len(parts) == 4
    # A part cut short (its footer lost), and a part holding another chunk's rows.
    parts[1].write_bytes(parts[1].read_bytes()[:300])
    parts[2].write_bytes(parts[0].read_bytes())
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (parts[0], parts[3])}
    picture = tmp_path / "l.png"
    assert main(["landscape", str(out), "--plot", str(picture)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"{parts[1]} is damaged (ArrowInvalid: " in err[0], err
    assert "run the same sweep again" in err[0] and not picture.exists()

    assert main(["sweep", *argv, "--json"]) == 0
    captured = capsys.readouterr()
    again, err = json.loads(captured.out), captured.err.splitlines()
    assert len(err) == 2, err
    assert err[0].startswith(f"mrsfd: {parts[1]} does not read back (ArrowInvalid: ")
    assert err[1] == (
        f"mrsfd: {parts[2]} does not read back (it does not hold the points of chunk 2 of "
        "this study): computing its chunk again"
    )
    assert (again["computed"], again["from_earlier_runs"]) == (2, 2)
    assert {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (parts[0], parts[3])} == kept
    pd.testing.assert_frame_equal(_pure(read_sweep(out)), _pure(whole), check_exact=True)
    assert main(["landscape", str(out), "--plot", str(picture)]) == 0
    assert picture.exists() and capsys.readouterr().err == ""


def test_links_planted_in_the_output_are_never_written_through(tmp_path):
    config = mrsfd.load_config(_short_base(tmp_path))
    params = {"T": "10.5,10.7"}
    out = tmp_path / "linked.parquet"
    out.mkdir()
    outside = {name: tmp_path / f"outside-{name}" for name in ("study", "part")}
    for victim in outside.values():
        victim.write_bytes(b"not yours")

    def plant() -> list[Path]:  # the names of temporary files, as links to files outside
        links = []
        for pid in (os.getpid(), os.getpid() + 1):
            for name, target in (
                (f"._study.json.{pid}.tmp", "study"),
                (f".part-00000.parquet.{pid}.tmp", "part"),
            ):
                (out / name).symlink_to(outside[target])
                links.append(out / name)
        return links

    links = plant()
    first = mrsfd.sweep(params, config=config, out=out, chunk_size=1)
    assert len(first) == 2 and (first["status"] == 0).all()
    for victim in outside.values():
        assert victim.read_bytes() == b"not yours"
    (out / "part-00000.parquet").unlink()
    for link in links:  # planted again for the resume (a new sweep leaves them alone)
        link.unlink()
    plant()
    again = mrsfd.sweep(params, config=config, out=out, chunk_size=1)  # a resume
    assert again.attrs["computed"] == 1
    for victim in outside.values():
        assert victim.read_bytes() == b"not yours"
    for entry in out.iterdir():
        assert not entry.is_symlink(), entry  # resuming removed the links, wrote none
    pd.testing.assert_frame_equal(_pure(again), _pure(first), check_exact=True)


def test_two_sweeps_into_one_folder_from_two_threads(tmp_path):
    import threading

    config = mrsfd.load_config(_short_base(tmp_path))
    params = {"T": "10.5,10.7", "dT": "0.2,0.6"}
    reference = mrsfd.sweep(params, config=config)
    out = tmp_path / "shared.parquet"
    start = threading.Barrier(2)
    results: dict[int, object] = {}

    def run(k: int) -> None:
        start.wait()
        try:
            results[k] = mrsfd.sweep(params, config=config, out=out, chunk_size=1)
        except BaseException as exc:  # noqa: BLE001 - reported below
            results[k] = exc

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    for k in range(2):
        rows = results[k]
        assert isinstance(rows, pd.DataFrame), repr(rows)
        pd.testing.assert_frame_equal(_pure(rows), _pure(reference), check_exact=True)
    assert sorted(p.name for p in out.iterdir()) == [
        "_study.json",
        *(f"part-{i:05d}.parquet" for i in range(4)),
    ]


def _one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: "), captured.err
    return lines[0]


def test_the_landscape_of_a_study_without_rows_says_so(tmp_path, capsys):
    out = tmp_path / "empty.parquet"

    def stop(progress):  # Ctrl-C before the first chunk comes back
        raise KeyboardInterrupt

    with pytest.raises(mrsfd.Interrupted, match="0 of 8 points finished, kept in"):
        mrsfd.sweep(SMALL, out=out, on_progress=stop)
    assert len(read_sweep(out)) == 0
    assert main(["landscape", str(out), "--plot", str(tmp_path / "l.png")]) == 2
    line = _one_error_line(capsys)
    assert "the study holds no rows yet (0 of 8 points computed)" in line, line
    assert "no parameter" not in line


@pytest.mark.parametrize(
    "address", ["not an address!", "tcp://127.0.0.1", "tcp://127.0.0.1:99999", "http://h:8786"]
)
def test_a_malformed_scheduler_address_is_named(address, tmp_path, capsys):
    argv = ["sweep", *FOUR, "--scheduler", address, "--out", str(tmp_path / "s")]
    assert main(argv) == 2
    line = _one_error_line(capsys)
    assert line == (
        f"mrsfd: error: invalid --scheduler {address!r} (expected tcp://HOST:PORT, e.g. "
        "tcp://127.0.0.1:8786)"
    )
    assert not (tmp_path / "s").exists()


def test_a_listener_that_is_not_a_scheduler_is_named_in_bounded_time(tmp_path, capsys, monkeypatch):
    import http.server
    import socket
    import threading

    import mrsfd.sweep.engines

    pytest.importorskip("distributed")
    monkeypatch.setattr(mrsfd.sweep.engines, "CONNECT_TIMEOUT_S", 1.0)

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):  # not on the test's stderr
            pass

    http_server = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
    threading.Thread(target=http_server.serve_forever, daemon=True).start()
    silent = socket.create_server(("127.0.0.1", 0))  # accepts (the kernel does), never speaks
    closed = socket.create_server(("127.0.0.1", 0))
    closed_port = closed.getsockname()[1]
    closed.close()  # nothing listens there any more
    try:
        for port, what in (
            (http_server.server_port, "an HTTP server listens there (a dashboard?) (Dask's"),
            (silent.getsockname()[1], "something accepts connections there but does not"),
            (closed_port, "nothing listens there (connection refused; is the scheduler running?)"),
        ):
            address = f"tcp://127.0.0.1:{port}"
            started = time.monotonic()
            argv = ["sweep", *FOUR, "--scheduler", address, "--out", str(tmp_path / "s")]
            assert main(argv) == 1
            assert time.monotonic() - started < 8  # 1 s for Dask's handshake, 2 s for HTTP
            line = _one_error_line(capsys)
            assert line.startswith(f"mrsfd: error: --scheduler: no Dask scheduler at {address}")
            assert what in line, line
            assert ("handshake got no answer within 1 s" in line) == (port != closed_port)
    finally:
        http_server.shutdown()
        http_server.server_close()
        silent.close()
    assert not (tmp_path / "s").exists()


def test_an_empty_out_is_refused_by_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *FOUR, "--out", ""]) == 2
    line = _one_error_line(capsys)
    assert (
        line == "mrsfd: error: --out is empty: give the dataset's folder, e.g. --out study.parquet"
    )
    with pytest.raises(mrsfd.InvalidInputError, match="invalid out: ''"):
        mrsfd.sweep(SMALL, out="")
    assert list(tmp_path.iterdir()) == []


def test_the_landscape_command_writes_pictures(tmp_path, capsys):
    out = str(tmp_path / "land.parquet")
    argv = ["--param", "T=10.5:10.7:3", "--param", "dT=0.3,0.6", "--param", "psi=0,240"]
    assert main(["sweep", *argv, "--out", out]) == 0
    assert "best: R = " in capsys.readouterr().out
    assert main(["optimize", "--psi", "240", "--max-evaluations", "12", "--json"]) == 0
    path = tmp_path / "optimize.json"
    path.write_text(capsys.readouterr().out, encoding="utf-8")
    panels, worst = tmp_path / "panels.png", tmp_path / "worst.png"
    assert main(["landscape", out, "--plot", str(panels), "--path", str(path)]) == 0
    assert "one panel per psi" in capsys.readouterr().out
    assert main(["landscape", out, "--plot", str(worst), "--worst-case", "psi"]) == 0
    line = capsys.readouterr().out
    assert "worst case over psi" in line and "lowest R = " in line
    for picture in (panels, worst):
        image = matplotlib.image.imread(picture)
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 300
    # The worst case is the largest R over the phases.
    from mrsfd.sweep.landscape import landscape_table

    rows = read_sweep(out)
    table, *_ = landscape_table(rows, worst_case="psi")
    expected = rows.groupby(["T", "dT"])["R_um"].max().to_numpy()
    assert np.array_equal(table["R_um"].to_numpy(), expected)
    assert main(["landscape", out, "--plot", str(worst), "--x", "rotor.disc_mass_kg"]) == 2
    assert "no parameter rotor.disc_mass_kg" in capsys.readouterr().err


def test_ctrl_c_keeps_the_finished_chunks_and_the_rerun_completes(tmp_path):
    out = tmp_path / "cut.parquet"

    def stop(progress):  # Ctrl-C as the third chunk is written
        if progress.done >= 6:
            raise KeyboardInterrupt

    with pytest.raises(mrsfd.Interrupted, match="6 of 8 points finished, kept in") as info:
        mrsfd.sweep(SMALL, out=out, chunk_size=2, on_progress=stop)
    assert sorted(info.value.partial["point"]) == sorted(read_sweep(out)["point"])
    assert len(info.value.partial) == 6 and (info.value.partial["status"] == 0).all()
    rows = mrsfd.sweep(SMALL, out=out)  # the chunk size is the output's own
    assert rows.attrs["computed"] == 2 and rows["point"].tolist() == list(range(8))


def test_sigint_ends_the_command_with_one_line(tmp_path, sigint_child):
    out = tmp_path / "int.parquet"
    process = sigint_child(
        [sys.executable, "-m", "mrsfd", "sweep", *RESUMED, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while len(list(out.glob("part-*.parquet"))) < 2:
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=30)
    assert process.returncode == 130 and stdout == ""
    assert len(stderr.splitlines()) == 1, stderr
    assert stderr.startswith("mrsfd: interrupted: ") and f"kept in {out}" in stderr
    done = int(stderr.split(": ")[2].split(" of ")[0])
    assert done == len(read_sweep(out)) >= 10


def test_the_landscape_example_runs(tmp_path):
    picture = tmp_path / "landscape.png"
    example = Path(__file__).resolve().parents[2] / "examples" / "landscape.py"
    done = subprocess.run(
        [sys.executable, str(example), "--quick", "--plot", str(picture)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "grid minimum: R = " in done.stdout and "evolution search: R = " in done.stdout
    assert matplotlib.image.imread(picture).shape[0] > 300
