"""The store under faults: killed builds, a full disk, two builds at once, a read-only root file
system, a damaged file."""

import errno
import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

from service.store import missed as missed_mod
from service.store.build import write_store
from service.store.errors import BuildBusy, StoreUnavailable
from service.store.locking import LOCK_NAME, build_lock, pid_alive
from service.store.read import open_store

REPO = Path(__file__).resolve().parents[2]


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert not pid_alive(p.pid)
    return p.pid


def _with_missed(stratifications_n5, rows):
    s4 = stratifications_n5[4]
    return {3: stratifications_n5[3], 4: replace(s4, extra={**s4.extra, "paper_missed": rows})}


def _fake_missed(stratifications_n5):
    s4 = stratifications_n5[4]
    return [{"a": "++++", "b": "+++-", "triple": [2, 3, 4], "witness": s4.edge_witness[0].tolist()}]


# ------------------------------------------------------------------ killed builds


def test_stale_temporaries_of_dead_builds_are_removed(tmp_path, stratifications_n5):
    dead, alive = _dead_pid(), os.getppid()
    stale = [
        f"clothstrata.sqlite.tmp-{dead}",
        f"clothstrata.sqlite.tmp-{dead}-journal",
        f"paper_missed_n6.jsonl.tmp-{dead}",
    ]
    kept = [f"clothstrata.sqlite.tmp-{alive}", f"other.sqlite.tmp-{dead}", "notes.tmp-x"]
    for name in stale + kept:
        (tmp_path / name).write_bytes(b"x" * 1000)
    said = []
    write_store(tmp_path / "clothstrata.sqlite", {3: stratifications_n5[3]}, notify=said.append)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["clothstrata.sqlite"] + kept)
    assert said == [
        "removed 3 temporary file(s) of killed builds (0.0 MB): " + ", ".join(sorted(stale))
    ]


def test_a_killed_build_leaves_nothing_for_the_next(tmp_path):
    """kill -9 in the middle of writing, then a build: no temporary file is left."""
    target = tmp_path / "clothstrata.sqlite"
    code = textwrap.dedent(
        f"""
        import os, signal
        from service.store import build as b
        orig = b.MissedFiles.prepare
        def die(self):  # the store's temporary file is complete: die before the rename
            os.kill(os.getpid(), signal.SIGKILL)
        b.MissedFiles.prepare = die
        b.build_store({str(target)!r}, n_max=3)
        """
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, timeout=120)
    assert r.returncode == -9
    left = sorted(p.name for p in tmp_path.iterdir())
    assert len(left) == 2 and left[0] == LOCK_NAME and left[1].startswith("clothstrata.sqlite.tmp-")
    write_store(target, _three(), notify=lambda m: None)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clothstrata.sqlite"]


def _three():
    from service.store.build import compute_stratifications

    return compute_stratifications(3)[0]


# ------------------------------------------------------------------ a full disk


def _disk_full(path, rows):
    with open(path, "w") as f:
        f.write('{"a": "+')
    raise OSError(errno.ENOSPC, "No space left on device", str(path))


def test_disk_full_writing_paper_missed_leaves_the_previous_store(
    store_path_n5, stratifications_n5, copy_store, monkeypatch
):
    path = copy_store(store_path_n5)
    (path.parent / "paper_missed_n4.jsonl").write_text("previous\n")
    before = path.read_bytes()
    monkeypatch.setattr(missed_mod, "write_jsonl", _disk_full)
    with pytest.raises(OSError, match="No space left on device"):
        write_store(path, _with_missed(stratifications_n5, _fake_missed(stratifications_n5)))
    assert path.read_bytes() == before
    assert sorted(p.name for p in path.parent.iterdir()) == ["clothstrata.sqlite", "paper_missed_n4.jsonl"]
    assert (path.parent / "paper_missed_n4.jsonl").read_text() == "previous\n"
    with open_store(path) as store:
        assert store.n_values() == [3, 4, 5]


def test_paper_missed_is_in_place_when_the_store_is_renamed(tmp_path, stratifications_n5, monkeypatch):
    """The rename of the store happens after the paper_missed file is complete."""
    from service.store import build as build_mod

    seen = []
    real = build_mod.os.replace

    def replace_(src, dst):
        seen.append((Path(dst).name, sorted(p.name for p in tmp_path.iterdir())))
        real(src, dst)

    monkeypatch.setattr(build_mod.os, "replace", replace_)
    rows = _fake_missed(stratifications_n5)
    write_store(tmp_path / "clothstrata.sqlite", _with_missed(stratifications_n5, rows))
    tmp = f"clothstrata.sqlite.tmp-{os.getpid()}"
    tmp_missed = f"paper_missed_n4.jsonl.tmp-{os.getpid()}"
    assert seen == [  # os.replace is one function: the store's rename, then the file's
        ("clothstrata.sqlite", sorted([LOCK_NAME, tmp, tmp_missed])),
        ("paper_missed_n4.jsonl", sorted([LOCK_NAME, "clothstrata.sqlite", tmp_missed])),
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clothstrata.sqlite", "paper_missed_n4.jsonl"]


def test_the_cli_says_disk_full_and_exits_1(tmp_path, stratifications_n5, monkeypatch, capsys):
    from service import cli
    from service.store import build as build_mod

    monkeypatch.setattr(missed_mod, "write_jsonl", _disk_full)
    monkeypatch.setattr(
        build_mod,
        "compute_stratifications",
        lambda *a, **k: (_with_missed(stratifications_n5, _fake_missed(stratifications_n5)), {}),
    )
    path = tmp_path / "clothstrata.sqlite"
    status = cli.main(["build", "--quiet", "--database-url", str(path)])
    out, err = capsys.readouterr()
    assert (status, out) == (1, "")
    tmpname = tmp_path / f"paper_missed_n4.jsonl.tmp-{os.getpid()}"
    assert err == f"clothstrata: error: No space left on device: {tmpname}\n"
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ two builds at once

_HOLDER = """
import sys
from service.store.locking import build_lock
with build_lock(sys.argv[1]):
    print("locked", flush=True)
    sys.stdin.read()
"""


def _hold_lock(url):
    p = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, url],
        cwd=REPO,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline() == "locked\n"
    return p


def test_a_second_build_is_told_another_is_running(tmp_path, stratifications_n5):
    target = tmp_path / "clothstrata.sqlite"
    holder = _hold_lock(str(target))
    try:
        with pytest.raises(BuildBusy) as e:
            write_store(target, {3: stratifications_n5[3]}, wait=False)
        assert str(e.value) == (
            f"another build of {target} is running (pid {holder.pid}, lock {tmp_path / LOCK_NAME}); "
            "try again when it has finished"
        )
        assert sorted(p.name for p in tmp_path.iterdir()) == [LOCK_NAME]

        said, done = [], []
        t = threading.Thread(
            target=lambda: done.append(write_store(target, {3: stratifications_n5[3]}, notify=said.append))
        )
        t.start()
        deadline = time.monotonic() + 30
        while not said and time.monotonic() < deadline:
            time.sleep(0.02)
        assert said == [
            f"another build of {target} is running (pid {holder.pid}, lock {tmp_path / LOCK_NAME}); "
            "waiting for it to finish"
        ]
        time.sleep(0.2)
        assert t.is_alive() and not target.exists()  # still waiting
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    t.join(timeout=60)
    assert done and done[0]["parameters"]["n_values"] == [3]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clothstrata.sqlite"]


def test_the_cli_no_wait_fails_with_one_line(tmp_path, capsys):
    from service import cli

    target = tmp_path / "clothstrata.sqlite"
    holder = _hold_lock(str(target))
    try:
        status = cli.main(["build", "--n-max", "3", "--no-wait", "--database-url", str(target)])
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    out, err = capsys.readouterr()
    assert (status, out) == (1, "")
    assert err == (
        f"clothstrata: error: another build of {target} is running (pid {holder.pid}, lock "
        f"{tmp_path / LOCK_NAME}); try again when it has finished\n"
    )


def test_two_stores_in_one_directory_share_the_lock(tmp_path):
    """paper_missed_n<n>.jsonl is per directory: a build of another store there waits too."""
    holder = _hold_lock(str(tmp_path / "a.sqlite"))
    try:
        with pytest.raises(BuildBusy, match="another build of .*a.sqlite is running"):
            with build_lock("sqlite:///" + str(tmp_path / "b.sqlite"), wait=False):
                pass
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    with build_lock("sqlite:///" + str(tmp_path / "b.sqlite"), wait=False):
        assert (tmp_path / LOCK_NAME).read_text() == f"{os.getpid()} {tmp_path / 'b.sqlite'}\n"
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ read-only root file system

_READ_ONLY = """
set -e
mount --bind -o ro "$STORE_DIR" "$STORE_DIR"
mount --bind -o ro /tmp /tmp
mount --bind -o ro /var/tmp /var/tmp
cd "$STORE_DIR"  # SQLite falls back to the current directory
exec "$PYTHON" -c '
import sys
from service.ops import Service
svc = Service.from_store(sys.argv[1])
print(svc.n_values, len(svc.neighbors("+" * 20)["neighbors"]))
' "$STORE"
"""


def _can_unshare() -> bool:
    if shutil.which("unshare") is None:
        return False
    r = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", "mount --bind -o ro /tmp /tmp"],
        capture_output=True,
    )
    return r.returncode == 0


@pytest.mark.skipif(not _can_unshare(), reason="needs `unshare -m` and mount (root) for a read-only file system")
def test_serves_from_a_read_only_file_system(store_path_n6, tmp_path):
    """The store's directory, /tmp and /var/tmp read-only and TMPDIR not writable: the whole
    store loads (its sorts would spill to a temporary file without temp_store=MEMORY)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    shutil.copyfile(store_path_n6, ro / "clothstrata.sqlite")
    nowhere = tmp_path / "not-writable"
    nowhere.mkdir()
    env = {
        **os.environ,
        "STORE_DIR": str(ro),
        "STORE": str(ro / "clothstrata.sqlite"),
        "PYTHON": sys.executable,
        "TMPDIR": str(ro),
        "SQLITE_TMPDIR": str(ro),
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    r = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", _READ_ONLY],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert (r.returncode, r.stdout, r.stderr[-2000:]) == (0, "[3, 4, 5, 6] 6\n", "")


def test_the_reader_keeps_temporary_data_in_memory(store_path_n5):
    with open_store(store_path_n5) as store:
        with store.engine.connect() as conn:
            assert conn.exec_driver_sql("PRAGMA temp_store").scalar() == 2  # MEMORY


# ------------------------------------------------------------------ a damaged file


def test_a_zeroed_last_page_fails_readiness(store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    data = bytearray(path.read_bytes())
    page = int.from_bytes(data[16:18], "big")
    assert len(data) % page == 0
    data[-page:] = bytes(page)
    path.write_bytes(bytes(data))
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "corrupt"
    assert str(e.value).startswith(f"sqlite:///{path} is corrupt (SQLite integrity check: ")
    assert str(e.value).endswith("); rebuild it")
