"""Writers never replace what is not a regular file, write through links, and a killed run's or a
damaged cache's leftovers are cleaned up or recomputed, never used."""

import os
import signal
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs import reproduce as rp
from wheelflat_rs._files import atomic_open

needs_root = pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() != 0, reason="device nodes need root"
)


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


# -- links ----------------------------------------------------------------------------------


def test_a_link_is_written_through(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to("real.csv")
    with atomic_open(link) as fh:
        fh.write("new\n")
    assert link.is_symlink() and os.readlink(link) == "real.csv"
    assert real.read_text() == "new\n"
    assert _listing(tmp_path) == ["link.csv", "real.csv"]


def test_a_chain_of_links_into_another_folder_is_written_there(tmp_path):
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    (there / "data.bin").write_bytes(b"old")
    (here / "one").symlink_to(there / "data.bin")
    (here / "two").symlink_to("one")
    with atomic_open(here / "two", "wb") as fh:
        fh.write(b"new")
        # the temporary file is beside the real target (same file system for the rename)
        assert any(n.startswith(".partial-") for n in _listing(there))
    assert (there / "data.bin").read_bytes() == b"new"
    assert (here / "one").is_symlink() and (here / "two").is_symlink()
    assert _listing(here) == ["one", "two"] and _listing(there) == ["data.bin"]


def test_a_dangling_link_creates_its_target(tmp_path):
    link = tmp_path / "link"
    link.symlink_to("made.txt")
    with atomic_open(link) as fh:
        fh.write("x")
    assert link.is_symlink() and (tmp_path / "made.txt").read_text() == "x"


def test_a_table_is_saved_through_a_link(tmp_path):
    table = wf.contact_table(wf.FreshFlat(length=0.05), [0.0, 0.06], [50e3, 100e3])
    store = tmp_path / "store"
    store.mkdir()
    (store / "t.npz").write_bytes(b"old")
    link = tmp_path / "t.npz"
    link.symlink_to(store / "t.npz")
    table.save(link)
    assert link.is_symlink()
    np.testing.assert_array_equal(wf.ContactTable.load(store / "t.npz").approach, table.approach)
    assert _listing(store) == ["t.npz"]


# -- what is not a regular file is refused, never replaced ------------------------------------


def _refused(path, what):
    before = os.lstat(path)
    with pytest.raises(OSError, match=what) as info, atomic_open(path) as fh:
        fh.write("data")
    assert str(path) in str(info.value)
    after = os.lstat(path)
    assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode)
    assert after.st_ino == before.st_ino and after.st_rdev == before.st_rdev
    assert not [n for n in os.listdir(os.path.dirname(path)) if n.startswith(".partial-")]


def test_a_fifo_is_refused_and_stays_a_fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    _refused(fifo, "FIFO")


def test_a_fifo_behind_a_link_is_refused(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    (tmp_path / "out.csv").symlink_to(fifo)
    _refused(fifo, "FIFO")
    with pytest.raises(OSError, match="FIFO"), atomic_open(tmp_path / "out.csv"):
        pass
    assert (tmp_path / "out.csv").is_symlink() and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_socket_is_refused(tmp_path):
    path = tmp_path / "sock"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        _refused(path, "socket")


def test_a_directory_is_refused(tmp_path):
    (tmp_path / "d").mkdir()
    _refused(tmp_path / "d", "directory")


def test_a_table_is_not_saved_over_a_fifo(tmp_path):
    table = wf.contact_table(wf.FreshFlat(length=0.05), [0.06], [50e3])
    fifo = tmp_path / "t.npz"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="FIFO"):
        table.save(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@needs_root
@pytest.mark.parametrize(("minor", "name"), [(7, "full"), (3, "null")])
def test_a_device_is_never_replaced(tmp_path, minor, name):
    # Our own device node in a temporary folder (never the machine's /dev): the same kind of
    # file as /dev/full or /dev/null (character device 1, minor), and only this one at risk.
    dev = tmp_path / name
    try:
        os.mknod(dev, stat.S_IFCHR | 0o600, os.makedev(1, minor))
    except PermissionError:
        pytest.skip("this container cannot make device nodes")
    _refused(dev, "character device")
    link = tmp_path / "out.csv"
    link.symlink_to(dev)
    with pytest.raises(OSError, match="character device"), atomic_open(link):
        pass
    assert stat.S_ISCHR(os.lstat(dev).st_mode)


def test_the_cli_refuses_to_write_a_table_over_a_fifo(tmp_path, capsys):
    from wheelflat_rs.cli import main

    fifo = tmp_path / "t.npz"
    os.mkfifo(fifo)
    argv = ["table", "--positions", "60", "--forces", "50,100", "--out", str(fifo)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "FIFO" in err and str(fifo) in err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


# -- stale temporaries ----------------------------------------------------------------------


def _age(path, seconds):
    t = time.time() - seconds
    os.utime(path, (t, t))


_HOLDER = """
import sys, time
from pathlib import Path
from wheelflat_rs import reproduce as rp
from wheelflat_rs._files import lock_dir
tmp = rp._make_tmp(Path(sys.argv[1]))
fd = lock_dir(tmp)
(tmp / "figures").mkdir()
print(tmp, flush=True)
time.sleep(60)
"""


def _run_holder(out):
    """A process that starts a run's temporary directory (as reproduce does) and keeps it."""
    p = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(out)], stdout=subprocess.PIPE, text=True
    )
    line = p.stdout.readline().strip()
    if not line:
        p.kill()
        p.wait(10)
        p.stdout.close()
        raise AssertionError("the holder did not start")
    return p, Path(line)


def test_a_killed_runs_directory_is_removed_a_live_ones_kept(tmp_path):
    out = tmp_path / "out"
    killed, killed_dir = _run_holder(out)
    live, live_dir = _run_holder(out)
    try:
        killed.send_signal(signal.SIGKILL)
        killed.wait(10)
        for d in (killed_dir, live_dir):
            _age(d, 3600)
        # a just-made directory (its run may not have locked it yet) and another output's
        fresh = tmp_path / ".out.partial-abcd1234"
        fresh.mkdir()
        other = tmp_path / ".other.partial-abcd1234"
        other.mkdir()
        _age(other, 3600)
        logged = []
        rp._remove_stale_runs(out, logged.append)
        assert not killed_dir.exists()
        assert live_dir.is_dir() and (live_dir / "figures").is_dir()
        assert fresh.is_dir() and other.is_dir()
        assert len(logged) == 1 and str(killed_dir) in logged[0]
    finally:
        for p in (killed, live):
            p.kill()
            p.wait(10)
            p.stdout.close()


def test_reproduce_cleans_up_before_it_starts(tmp_path, monkeypatch):
    out = tmp_path / "out"
    stale = tmp_path / ".out.partial-zz99zz99"
    (stale / "tables").mkdir(parents=True)
    (stale / "tables" / "half.npz").write_bytes(b"PK")
    _age(stale, 3600)

    def stop(*args):
        raise RuntimeError("stop after the clean-up")

    monkeypatch.setattr(rp, "_run_pipeline", stop)
    with pytest.raises(RuntimeError, match="stop after"):
        rp.reproduce(rp.ReproduceConfig(out=out, verbose=False, progress=False))
    assert _listing(tmp_path) == []


def test_stale_temporary_files_of_killed_writers(tmp_path):
    from wheelflat_rs._files import remove_stale

    dead = tmp_path / ".partial-123-0123456789ab"
    dead.write_bytes(b"half")
    _age(dead, 3600)
    young = tmp_path / ".partial-124-0123456789ab"
    young.write_bytes(b"half")
    foreign = tmp_path / ".partial-notours"
    foreign.write_bytes(b"x")
    _age(foreign, 3600)
    link = tmp_path / ".partial-125-0123456789ab"
    link.symlink_to(foreign)
    with atomic_open(tmp_path / "live.txt") as fh:
        (writing,) = [
            p
            for p in tmp_path.iterdir()
            if p.name.startswith(".partial-") and p not in (dead, young, foreign, link)
        ]
        _age(writing, 3600)
        assert remove_stale(tmp_path) == [dead]
        fh.write("done")
    assert _listing(tmp_path) == sorted([young.name, foreign.name, link.name, "live.txt"])


# -- the table cache ------------------------------------------------------------------------

POS, FORCES = [-0.04, 0.0, 0.04], [50e3, 100e3]


def _damage(path, how):
    if how == "truncated":
        raw = path.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    else:  # an array cut short inside an intact archive
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["approach"] = -arrays["approach"]
        np.savez(path, **arrays)


@pytest.mark.parametrize("how", ["truncated", "empty", "negative approach"])
def test_a_damaged_cache_entry_is_recomputed_said_and_replaced(tmp_path, how):
    flat = wf.FreshFlat(length=0.05)
    cache = tmp_path / "cache"
    t1, name, reused = rp.get_table(
        flat, POS, FORCES, (50, 50), cache_dirs=[cache], store_dir=cache
    )
    assert not reused
    _damage(cache / name, how)
    with pytest.warns(UserWarning, match="recomputing") as said:
        t2, _, reused = rp.get_table(
            flat, POS, FORCES, (50, 50), cache_dirs=[cache], store_dir=cache
        )
    assert not reused and np.array_equal(t2.approach, t1.approach)
    assert len(said) == 1 and name in str(said[0].message)
    # the entry is whole again: the next run reuses it
    t3, _, reused = rp.get_table(flat, POS, FORCES, (50, 50), cache_dirs=[cache], store_dir=None)
    assert reused and np.array_equal(t3.approach, t1.approach)
    assert _listing(cache) == [name]


def test_a_damaged_entry_is_said_on_the_log_when_there_is_one(tmp_path):
    flat = wf.FreshFlat(length=0.05)
    cache = tmp_path / "cache"
    _, name, _ = rp.get_table(flat, POS, FORCES, (50, 50), cache_dirs=[cache], store_dir=cache)
    (cache / name).write_bytes(b"")
    said = []
    rp.get_table(flat, POS, FORCES, (50, 50), cache_dirs=[cache], store_dir=None, log=said.append)
    assert len(said) == 1 and "empty" in said[0] and "recomputing" in said[0]


def test_reproduce_replaces_a_damaged_shared_cache_entry(tmp_path, monkeypatch, capsys):
    """The shared cache_dir is refilled (atomically, by table.save) where its entry is bad."""
    from wheelflat_rs import plotting

    cache = tmp_path / "cache"
    flats = rp.make_flats()
    names = {}
    for kind, flat in flats.items():
        _, names[kind], _ = rp.get_table(
            flat, POS, FORCES, (50, 50), cache_dirs=[], store_dir=cache
        )
    (cache / names["fresh"]).write_bytes(b"")  # a killed copy of old
    raw = (cache / names["rounded"]).read_bytes()
    (cache / names["rounded"]).write_bytes(raw[:100])

    def stop(*args, **kwargs):
        raise RuntimeError("stop after the tables")

    monkeypatch.setattr(plotting, "approach_position_figure", stop)
    cfg = rp.ReproduceConfig(
        out=tmp_path / "out", cache_dir=cache, positions=POS, forces=FORCES, progress=False
    )
    with pytest.raises(RuntimeError, match="stop after"):
        rp.reproduce(cfg)
    err = capsys.readouterr().err
    for kind in ("fresh", "rounded"):
        assert f"{names[kind]}' is unusable" in err
        wf.ContactTable.load(cache / names[kind], flat=flats[kind])  # whole again
    assert err.count("is unusable") == 2  # the intermediate table was reused as it was
    assert _listing(cache) == sorted(names.values())
