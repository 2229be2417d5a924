"""Sweeps under faults: a killed client or worker, corrupt parts, a read-only folder, two sweeps at once,
and a local Dask cluster that refuses strangers. Rows are counted every time: none lost, none twice.

The runs are short (dt = 5 ms: the coarse-step warning is expected and filtered) so that what is tested
is the plumbing.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

from mobman_pin import SweepError, SweepWarning
from mobman_pin.sweep import SceneSpec, run_sweep, variant_grid
from mobman_pin.sweep.lock import folder_lock

pd = pytest.importorskip("pandas")
psutil = pytest.importorskip("psutil")

pytestmark = pytest.mark.filterwarnings("ignore:dt=0.005 s is coarser:mobman_pin.SweepWarning")

SHORT = SceneSpec(duration=2.0, dt=5e-3, density=0.3)
VARIANTS = variant_grid({"repulsion": ["whole-body", "paper"]}, {"limits": False, "escape": "none"})
#: a CLI sweep of 80 runs of up to 20 s simulated (about half a second each)
LONG = ("--scenes", "40", "--densities", "0.3", "--duration", "20", "--dt", "0.005", "--workers", "2", "--batch", "1",
        "--vary", "repulsion=whole-body,paper", "--set", "limits=false", "--set", "escape=none", "--quiet")  # fmt: skip


def _rows(out: Path):
    """Every row of the parts in ``out`` (a corrupt part is not read here: the test checks the store's view)."""
    parts = sorted((out / "rows").glob("part-*.parquet"))
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True) if parts else pd.DataFrame()


def _no_duplicates(rows) -> None:
    assert not rows.duplicated(subset=["scene", "variant"]).any()


def _start(out: Path, cwd: Path) -> subprocess.Popen:
    args = [sys.executable, "-m", "mobman_pin.sweep", *LONG, "--out", str(out)]
    return subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _finish(out: Path, cwd: Path) -> subprocess.CompletedProcess:
    args = [sys.executable, "-m", "mobman_pin.sweep", *LONG, "--out", str(out)]
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600)


def _wait_for_parts(out: Path, n: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and len(list((out / "rows").glob("part-*.parquet"))) < n:
        time.sleep(0.05)
    assert len(list((out / "rows").glob("part-*.parquet"))) >= n, "the sweep wrote no part in time"


# ---------------------------------------------------------------- killed processes
def test_sigkill_of_the_client_leaves_no_worker_and_the_rerun_loses_nothing(tmp_path):
    out = tmp_path / "k"
    p = _start(out, tmp_path)
    _wait_for_parts(out, 2)
    children = psutil.Process(p.pid).children(recursive=True)
    assert len(children) >= 2  # the two workers (and the resource tracker)
    p.kill()
    p.wait(timeout=10)
    gone, alive = psutil.wait_procs(children, timeout=10)
    assert alive == [], f"orphans 10 s after the client's SIGKILL: {[c.pid for c in alive]}"
    kept = len(_rows(out))
    assert (out / ".lock").is_file()  # SIGKILL leaves the lock: the rerun takes it over
    done = _finish(out, tmp_path)
    assert done.returncode == 0, done.stderr
    assert f"taking over the lock of a sweep that is gone (pid {p.pid})" in done.stderr
    assert f"ran {80 - kept} runs ({kept} already done)" in done.stdout
    rows = _rows(out)
    assert len(rows) == 80 and len(pd.read_parquet(out / "rows.parquet")) == 80
    _no_duplicates(rows)
    assert not (out / ".lock").exists()


def test_a_killed_worker_costs_no_row(tmp_path):
    out = tmp_path / "w"
    p = _start(out, tmp_path)
    _wait_for_parts(out, 2)
    workers = [c for c in psutil.Process(p.pid).children() if "resource_tracker" not in " ".join(c.cmdline())]
    assert workers
    workers[0].kill()
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    rows = _rows(out)
    assert len(rows) == 80 and (rows["status"] != "error").all()  # the batches in flight ran again
    _no_duplicates(rows)


# ---------------------------------------------------------------- the folder
def test_corrupt_parts_are_set_aside_and_their_rows_run_again(tmp_path):
    out = tmp_path / "c"
    kw = dict(scenes=3, out=out, spec=SHORT, densities=[0.3], variants=VARIANTS, workers=2, batch=1)
    first = run_sweep(**kw)
    assert (first.ran, len(first.rows)) == (6, 6)
    parts = sorted((out / "rows").glob("part-*.parquet"))
    assert len(parts) == 6
    parts[0].write_bytes(b"garbage, not parquet")
    parts[1].write_bytes(b"")
    parts[2].write_bytes(parts[2].read_bytes()[:200])  # truncated
    pd.DataFrame({"x": [1.0]}).to_parquet(parts[3])  # the wrong schema
    broken = sorted(p.name for p in parts[:4])
    with pytest.warns(SweepWarning) as caught:
        again = run_sweep(**kw)
    moved = [str(w.message) for w in caught if "moved to" in str(w.message)]
    assert len(moved) == 4
    assert any(f"{str(parts[3])!r} cannot be read (its columns are not the sweep's: ['x']...); moved to" in m for m in moved)
    assert sorted(p.name for p in (out / "corrupt").iterdir()) == broken
    assert (again.ran, again.skipped, len(again.rows)) == (4, 2, 6)
    _no_duplicates(_rows(out))
    assert len(_rows(out)) == 6 and len(pd.read_parquet(out / "rows.parquet")) == 6
    cols = ["scene", "variant", "status", "t_end", "final_task_error"]
    pd.testing.assert_frame_equal(first.rows[cols], again.rows[cols], check_exact=True)


def _immutable(path: Path) -> bool:
    """Make ``path`` read-only even for root (chattr +i); False where the file system cannot."""
    if os.geteuid() != 0:
        path.chmod(0o555)
        return True
    return shutil.which("chattr") is not None and subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode == 0


def _mutable(path: Path) -> None:
    if os.geteuid() != 0:
        path.chmod(0o755)
    else:
        subprocess.run(["chattr", "-i", str(path)], check=True)


@pytest.mark.parametrize("where", ["out", "rows"])
def test_a_read_only_folder_is_an_error_line_and_keeps_the_rows(tmp_path, where):
    out = tmp_path / "ro"
    kw = dict(out=out, spec=SHORT, densities=[0.3], variants=VARIANTS, workers=1, batch=1)
    run_sweep(scenes=1, **kw)
    target = out if where == "out" else out / "rows"
    if not _immutable(target):
        pytest.skip("this file system cannot make a folder read-only for root (chattr +i)")
    try:
        p = subprocess.run(
            [sys.executable, "-m", "mobman_pin.sweep", "--scenes", "2", "--densities", "0.3", "--duration", "2", "--dt", "0.005",
             "--workers", "1", "--vary", "repulsion=whole-body,paper", "--set", "limits=false", "--set", "escape=none",
             "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600, cwd=tmp_path,
        )  # fmt: skip
    finally:
        _mutable(target)
    assert p.returncode == 2
    last = p.stderr.strip().splitlines()[-1]
    if where == "out":
        assert last == f"error: cannot lock the output folder {str(out)!r}: Operation not permitted" or "Permission denied" in last
    else:
        assert last.startswith(f"error: cannot write '{out}/rows/part-000003-")
        assert last.endswith(": Operation not permitted; the rows written before are kept, and the same command resumes") or (
            "Permission denied" in last
        )
    assert "Traceback" not in p.stderr
    assert len(_rows(out)) == 2 and not (out / ".lock").exists()
    done = run_sweep(scenes=2, **kw)
    assert (done.ran, done.skipped, len(done.rows)) == (2, 2, 4)


def test_a_second_sweep_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "two"
    p = _start(out, tmp_path)
    _wait_for_parts(out, 1)
    second = _finish(out, tmp_path)
    assert second.returncode == 2
    assert second.stderr.strip().splitlines()[-1] == (
        f"error: another sweep (pid {p.pid} on this host) is writing into {str(out)!r}; wait for it to end, or choose another --out"
    )
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    rows = _rows(out)
    assert len(rows) == 80
    _no_duplicates(rows)


def test_the_lock_names_its_owner_and_is_released(tmp_path):
    with folder_lock(tmp_path / "l") as path:
        owner = json.loads(path.read_text())
        assert (owner["pid"], owner["host"]) == (os.getpid(), socket.gethostname())
        with pytest.raises(SweepError, match=r"^another sweep \(pid \d+ on this host\) is writing into "):
            with folder_lock(tmp_path / "l"):
                pass
    assert not path.exists()
    dead = subprocess.Popen(["true"])
    dead.wait()
    path.write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname(), "started": 0.0}))
    with pytest.warns(SweepWarning, match=rf"^taking over the lock of a sweep that is gone \(pid {dead.pid}\)"):
        with folder_lock(tmp_path / "l"):
            assert json.loads(path.read_text())["pid"] == os.getpid()
    path.write_text(json.dumps({"pid": 1, "host": "elsewhere", "started": 0.0}))
    with pytest.raises(SweepError, match=r"^another sweep \(pid 1 on host 'elsewhere'\) holds .*; if it is no longer running, delete that file$"):
        with folder_lock(tmp_path / "l"):
            pass
    path.write_text("")  # created, never written, and no process holds it (a holder would): taken without a word
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with folder_lock(tmp_path / "l"):
            assert json.loads(path.read_text())["pid"] == os.getpid()
    (tmp_path / "l" / ".lock").mkdir()
    with pytest.raises(SweepError, match=r"^'.*\.lock' is a folder, not a lock file; remove it \(a sweep writes its lock there\)$"):
        with folder_lock(tmp_path / "l"):
            pass
    (tmp_path / "l" / ".lock").rmdir()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path.write_text("not json")
        with pytest.raises(SweepWarning, match="is not a lock file; replacing it"):
            with folder_lock(tmp_path / "l"):
                pass


def _contend(folder: Path, start, holders, most, held) -> None:
    """In a forked child: take the lock when ``start`` opens, hold it 20 ms, and count how many hold it at once."""
    warnings.simplefilter("ignore")
    start.wait()
    try:
        with folder_lock(folder):
            with holders.get_lock():
                holders.value += 1
                most.value = max(most.value, holders.value)
            held.value += 1
            time.sleep(0.02)
            with holders.get_lock():
                holders.value -= 1
    except SweepError:
        pass
    os._exit(0)


def test_two_sweeps_never_both_take_over_a_stale_lock(tmp_path):
    """Issue 38: the old check-then-replace let two processes both hold a stale lock in 8 of 60 races."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = json.dumps({"pid": dead.pid, "host": socket.gethostname(), "started": 0.0})
    trials, taken = 100, 0
    most = ctx.Value("i", 0)
    for trial in range(trials):
        folder = tmp_path / f"t{trial}"
        folder.mkdir()
        (folder / ".lock").write_text(stale)  # a sweep that was killed: both of the next two see it stale
        start, holders, held = ctx.Event(), ctx.Value("i", 0), ctx.Value("i", 0)
        procs = [ctx.Process(target=_contend, args=(folder, start, holders, most, held)) for _ in range(2)]
        for p in procs:
            p.start()
        start.set()
        for p in procs:
            p.join(30)
        taken += held.value >= 1
        assert most.value <= 1, f"trial {trial}: two processes held the lock at once"
    assert taken == trials  # every trial took the stale lock over: not a race that nobody entered


# ---------------------------------------------------------------- the local Dask cluster
def _listening_ports(pids: set[int]) -> set[int]:
    return {c.laddr.port for c in psutil.net_connections("tcp") if c.status == psutil.CONN_LISTEN and c.pid in pids}


def test_the_local_cluster_refuses_strangers_and_serves_no_http():
    pytest.importorskip("distributed")
    from distributed import Client
    from distributed.security import Security

    from mobman_pin.sweep.backends import local_cluster

    client, cluster = local_cluster(1)
    try:
        assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
        assert client.submit(sum, [1, 2]).result() == 3  # the credentials' holder is served
        for stranger in (Security.temporary(), None):  # other credentials; none at all
            with pytest.raises(Exception, match="TLS"):
                Client(cluster.scheduler_address, security=stranger, timeout=5)
        plain = cluster.scheduler_address.replace("tls://", "tcp://")
        with pytest.raises(Exception):  # noqa: B017 - whatever the refusal, no connection
            Client(plain, timeout=5)
        pids = {os.getpid(), *(c.pid for c in psutil.Process().children(recursive=True))}
        ports = _listening_ports(pids) | {8787}
        assert len(ports) >= 3  # the scheduler, the nanny and the worker listen (TLS)
        for port in sorted(ports):
            with socket.socket() as s:
                s.settimeout(3)
                try:
                    s.connect(("127.0.0.1", port))
                    s.sendall(b"GET /json/identity.json HTTP/1.0\r\n\r\n")
                    answer = s.recv(4096)
                except OSError:
                    answer = b""
            assert not answer.startswith(b"HTTP"), f"port {port} answers HTTP: {answer[:80]!r}"
    finally:
        client.close()
        cluster.close()


def test_a_dask_sweep_runs_on_the_secured_cluster(tmp_path):
    pytest.importorskip("distributed")
    done = run_sweep(scenes=1, out=tmp_path / "d", spec=SHORT, densities=[0.3], variants=VARIANTS, backend="dask", workers=1)
    assert (done.ran, done.lost, len(done.rows)) == (2, 0, 2) and (done.rows["status"] != "error").all()


def test_a_coarse_step_warns_with_the_measured_agreement(tmp_path):
    (tmp_path / "a_file").write_text("x")
    with pytest.warns(SweepWarning) as caught, pytest.raises(SweepError):  # warned before anything runs
        run_sweep(scenes=1, out=tmp_path / "a_file", spec=SHORT, densities=[0.3], variants=VARIANTS)
    assert [str(w.message) for w in caught] == [
        "dt=0.005 s is coarser than the checked 2 ms: against dt = 1 ms, the outcome agreed in 97.9 % of 240 runs at 2 ms "
        "and in 88 % at 5 ms (docs/planning.md)"
    ]
