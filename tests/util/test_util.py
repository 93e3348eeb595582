"""The shared helpers: atomic writes leave no temporary files, registries name valid
entries, pool workers die with their parent."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from percept.util.io import write_bytes_atomic, write_file_atomic, write_json_atomic
from percept.util.pool import imap_unordered
from percept.util.registry import Registry


def test_atomic_write_failure_keeps_old_file(tmp_path):
    target = tmp_path / "x.json"
    write_json_atomic(target, {"a": 1})

    def broken(tmp):
        tmp.write_text("half")
        raise RuntimeError("encoder crashed")

    with pytest.raises(RuntimeError):
        write_file_atomic(target, broken)
    assert target.read_text().strip().replace(" ", "").replace("\n", "") == '{"a":1}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]


def test_atomic_write_bytes(tmp_path):
    write_bytes_atomic(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"


def test_registry_rejects_a_second_object_under_a_taken_name():
    reg = Registry("widget")
    reg.add("a", int)
    reg.add("a", int)  # the same object again (a re-imported plug-in): fine
    with pytest.raises(ValueError, match="already registered"):
        reg.add("a", float)
    with pytest.raises(KeyError, match="valid widget names: a"):
        reg.get("b")


def _square(x):
    return x * x


def test_imap_unordered_runs_in_workers_and_inline():
    assert sorted(imap_unordered(_square, [1, 2, 3], workers=2)) == [1, 4, 9]
    assert list(imap_unordered(_square, [1, 2, 3], workers=1)) == [1, 4, 9]


@pytest.mark.slow
def test_workers_die_when_the_parent_is_killed(tmp_path):
    """SIGKILL the parent (no cleanup runs): its pool workers must exit, not keep working."""
    script = tmp_path / "parent.py"
    pids = tmp_path / "pids"
    script.write_text(textwrap.dedent(f"""
        import os, time
        from percept.util.pool import process_pool
        def work(_):
            with open({str(pids)!r}, "a") as f:
                f.write(f"{{os.getpid()}}\\n")
            time.sleep(60)
        if __name__ == "__main__":
            with process_pool(2) as pool:
                for i in range(2):
                    pool.submit(work, i)
                time.sleep(60)
    """))
    parent = subprocess.Popen([sys.executable, str(script)], env={**os.environ, "PYTHONPATH": os.getcwd()})
    deadline = time.time() + 30
    while time.time() < deadline and (not pids.exists() or len(pids.read_text().split()) < 2):
        time.sleep(0.1)
    workers = [int(p) for p in pids.read_text().split()]
    assert len(workers) == 2
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.time() + 10
    alive = workers
    while time.time() < deadline and alive:
        alive = [p for p in alive if _alive(p)]
        time.sleep(0.1)
    assert not alive, f"workers {alive} outlived their parent"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie (exited, not yet reaped by init) counts as dead.
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False
