"""Generation: deterministic, resumable after a kill, shardable, strict about its config."""
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from percept.data.config import ConfigError, generate_config_from_dict
from percept.data.format import DatasetError, load_meta
from percept.data.generate import generate
from percept.data.readers import DatasetReader
from percept.data.testing import tiny_config

REPO = Path(__file__).resolve().parents[2]


def _files(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir()) if p.is_file()}


def test_same_config_and_seed_give_identical_bytes(tmp_path, tiny_pairs):
    again = tiny_config("pose_pairs", tmp_path)
    assert generate(again).complete
    assert _files(tiny_pairs) == _files(Path(again.out))
    other = tiny_config("pose_pairs", tmp_path / "seed1", seed=1)
    generate(other)
    assert load_meta(other.out)["shards"][0]["sha256"] != load_meta(tiny_pairs)["shards"][0]["sha256"]


@pytest.mark.slow  # a process pool (jobs=2) against jobs=1: `pytest -m slow` / `make test-all`
def test_local_processes_and_fan_out_give_the_same_shards(tmp_path, tiny_obb):
    ref = _files(tiny_obb)
    two = tiny_config("obb_keypoints", tmp_path / "jobs2")
    two.jobs = 2
    rep = generate(two)
    assert rep.complete and rep.generated == [0, 1]
    assert _files(Path(two.out)) == ref
    # shard=i/n: each "job" makes its own shards; the last one writes meta.json
    fan = [tiny_config("obb_keypoints", tmp_path / "fan") for _ in range(2)]
    for i, c in enumerate(fan):
        c.shard = f"{i}/2"
    first = generate(fan[0])
    assert first.generated == [0] and not first.complete and not (Path(fan[0].out) / "meta.json").exists()
    with pytest.raises(DatasetError, match="generation was interrupted or is still running"):
        DatasetReader(fan[0].out)
    second = generate(fan[1])
    assert second.generated == [1] and second.complete
    assert _files(Path(fan[1].out)) == ref


KILL_SCRIPT = """
import os, signal
from pathlib import Path
import percept.data.generate as G
from percept.data.testing import tiny_config
cfg = tiny_config("pose_pairs", {root!r}, n=16)
real = G.write_shard
calls = []
def write_then_die(path, arrays, compress=False):
    calls.append(path)
    if len(calls) == 3:  # die half-way through writing the third shard
        Path(str(path) + ".tmp-%d" % os.getpid()).write_bytes(b"PK\\x03\\x04half a shard")
        os.kill(os.getpid(), signal.SIGKILL)
    return real(path, arrays, compress)
G.write_shard = write_then_die
G.generate(cfg)
"""


def test_kill_and_resume_completes_only_missing_shards(tmp_path):
    root = tmp_path / "killed"
    script = tmp_path / "kill.py"
    script.write_text(textwrap.dedent(KILL_SCRIPT.format(root=str(root))))
    proc = subprocess.run([sys.executable, str(script)], cwd=REPO, capture_output=True, timeout=120)
    assert proc.returncode == -9, proc.stderr.decode()[-2000:]
    out = root / "pose_pairs"
    assert not (out / "meta.json").exists()
    assert list(out.glob("shard_00002.npz.tmp-*"))  # the half-written shard, never read
    assert not (out / "shard_00002.npz").exists()
    with pytest.raises(DatasetError, match="interrupted"):
        DatasetReader(out)
    rep = generate(tiny_config("pose_pairs", root, n=16))
    assert rep.skipped == [0, 1] and rep.generated == [2, 3] and rep.complete
    assert not list(out.glob("*.tmp-*"))
    clean = tiny_config("pose_pairs", tmp_path / "clean", n=16)
    generate(clean)
    assert _files(out) == _files(Path(clean.out))
    DatasetReader(out).verify_all()


def test_truncated_or_corrupt_shard_is_named_and_regenerated(tmp_path, tiny_ring):
    root = tmp_path / "ring_seg"
    shutil.copytree(tiny_ring, root)
    shard = root / "shard_00001.npz"
    good = shard.read_bytes()
    shard.write_bytes(good[:-100])
    with pytest.raises(DatasetError, match="shard_00001.npz is truncated"):
        DatasetReader(root)
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0xFF
    shard.write_bytes(bytes(flipped))
    reader = DatasetReader(root)
    reader[0]  # shard 0 is fine
    with pytest.raises(DatasetError, match="shard_00001.npz is corrupt"):
        reader[len(reader) - 1]
    rep = generate(tiny_config("ring_seg", tmp_path))
    assert rep.generated == [1] and rep.skipped == [0] and rep.complete
    assert shard.read_bytes() == good


def test_config_errors(tmp_path, tiny_obb):
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['bogus'\] in dataset"):
        generate_config_from_dict({"dataset": {"kind": "obb_keypoints", "bogus": 1}})
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['fov'\] in dataset.camera"):
        generate_config_from_dict({"dataset": {"kind": "ring_seg", "camera": {"fov": 30}}})
    with pytest.raises(ConfigError, match="dataset.kind must be one of"):
        generate_config_from_dict({"dataset": {"kind": "nope"}})
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['sead'\]"):
        generate_config_from_dict({"dataset": {"kind": "pose_pairs"}, "sead": 1})
    with pytest.raises(ConfigError, match=r"'shard_index'.*shard=i/n"):
        generate_config_from_dict({"dataset": {"kind": "pose_pairs"}, "shard_index": 1, "num_shards": 2})
    with pytest.raises(ConfigError, match=r"shard='2/2'"):
        generate_config_from_dict({"dataset": {"kind": "pose_pairs"}, "shard": "2/2"})
    for key, value in (("n", "abc"), ("shard_size", "ten"), ("seed", 0.5), ("jobs", "2x")):
        with pytest.raises(ConfigError, match=rf"\.{key} must be an integer, got"):
            generate_config_from_dict({"dataset": {"kind": "pose_pairs"}, key: value})
    changed = tiny_config("obb_keypoints", tiny_obb.parent, n=12)
    with pytest.raises(DatasetError, match="config.json: this folder holds a dataset made with a different config"):
        generate(changed)


@pytest.mark.parametrize("name", ["ring_seg", "obb_keypoints", "pose_pairs"])
def test_hydra_configs_compose_into_generate_configs(name):
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=str(REPO / "configs"), version_base="1.3"):
        cfg = compose(config_name="generate", overrides=[f"dataset={name}", "n=10"])
    gcfg = generate_config_from_dict(OmegaConf.to_container(cfg, resolve=True))
    assert gcfg.kind == name and gcfg.n == 10 and gcfg.out == f"datasets/{name}"


@pytest.mark.slow  # subprocess / multi-process; runs in make test-all and CI
def test_entry_point_generates_and_resumes(tmp_path):
    out = tmp_path / "cli"
    cmd = [sys.executable, "generate.py", "dataset=pose_pairs", "n=4", "shard_size=2", f"out={out}",
           "dataset.camera.width=32", "dataset.camera.height=32", "progress=false",
           f"hydra.run.dir={tmp_path / 'hydra'}"]
    first = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr[-2000:]
    assert "2 shard(s) made" in first.stdout and "complete" in first.stdout
    again = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert "0 shard(s) made, 2 already present" in again.stdout
    bad = subprocess.run(cmd + ["dataset.bogus=1"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0


def test_an_unbuildable_camera_writes_nothing_and_the_corrected_rerun_runs(tmp_path):
    out = tmp_path / "pose_pairs"
    with pytest.raises(ConfigError, match="width"):  # the config or the generator build refuses it
        generate(tiny_config("pose_pairs", tmp_path, n=4, camera={"width": 0, "height": 32}))
    assert not out.exists()  # no config.json that would refuse the corrected rerun
    good = tiny_config("pose_pairs", tmp_path, n=4, camera={"width": 32, "height": 32})
    assert Path(good.out) == out and generate(good).complete


def test_entry_point_names_a_bad_value(tmp_path):
    cmd = [sys.executable, "generate.py", "dataset=pose_pairs", "n=abc", f"out={tmp_path / 'x'}",
           f"hydra.run.dir={tmp_path / 'hydra'}"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "n must be an integer, got 'abc'" in proc.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()


KILL_POOL_SCRIPT = """
from percept.data.testing import tiny_config
import percept.data.generate as G
if __name__ == "__main__":  # spawned workers import this file again
    cfg = tiny_config("pose_pairs", {root!r}, n=400, shard_size=2)
    cfg.jobs = 2
    G.generate(cfg)
"""


@pytest.mark.slow
def test_killing_a_jobs_2_generation_kills_its_workers(tmp_path):
    import os
    import signal
    import time

    script = tmp_path / "pool.py"
    script.write_text(textwrap.dedent(KILL_POOL_SCRIPT.format(root=str(tmp_path / "pool"))))
    proc = subprocess.Popen([sys.executable, str(script)], cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)})

    def children() -> list[int]:
        out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(proc.pid)], capture_output=True, text=True).stdout
        return [int(x) for x in out.split()]

    out = tmp_path / "pool" / "pose_pairs"
    deadline = time.time() + 60
    while time.time() < deadline and not list(out.glob("shard_*.json")):
        time.sleep(0.2)  # wait until the workers are writing shards
    workers = [p for p in children()]
    assert len(workers) >= 2, workers
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(3)
    alive = [p for p in workers if os.path.exists(f"/proc/{p}") and "zombie" not in
             open(f"/proc/{p}/status").read().lower()]
    assert not alive, f"workers {alive} outlived their killed parent"
    n = len(list(out.glob("shard_*.json")))
    time.sleep(2)
    assert len(list(out.glob("shard_*.json"))) == n  # nothing writes shards any more


def test_compressed_shards_hold_the_same_samples(tmp_path, tiny_obb):
    import numpy as np

    cfg = tiny_config("obb_keypoints", tmp_path)
    cfg.compress = True
    assert generate(cfg).complete
    a, b = DatasetReader(tiny_obb), DatasetReader(cfg.out)
    assert b.meta["shards"][0]["bytes"] < a.meta["shards"][0]["bytes"]
    for i in range(len(a)):
        sa, sb = a[i], b[i]
        assert all(np.array_equal(sa[k], sb[k]) for k in sa)
