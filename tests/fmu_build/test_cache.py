"""The user cache of SBGMesh.fmu: one FMU per source version, built once, atomically, reused."""
import subprocess
import sys
import zipfile

from fmu_build import cache


def test_cached_fmu_is_built_once_into_the_xdg_cache_and_then_reused(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    messages = []
    first = cache.cached_fmu(log=messages.append)
    assert first.parent == tmp_path / "sbg-fmu" and first.name == f"SBGMesh-{cache.source_key()}.fmu"
    assert zipfile.is_zipfile(first) and len(messages) == 1
    stamp = first.stat().st_mtime_ns
    assert cache.cached_fmu(log=messages.append) == first and len(messages) == 1  # reused, not rebuilt
    assert first.stat().st_mtime_ns == stamp
    assert sorted(p.name for p in first.parent.iterdir()) == [first.name, "kernels"]  # no temporary build left
    kernels = [p.name for p in (first.parent / "kernels").iterdir() if not p.name.endswith(".lock")]
    assert len(kernels) == 1 and not kernels[0].startswith(".")  # one compiled key, no temporary folder


def test_the_cache_key_changes_with_the_content_of_any_bundled_source_and_not_otherwise(tmp_path):
    sources = cache.bundled_sources()
    names = {p.name for p in sources}
    assert {"model.py", "slave.py", "forward.csv", "build.py"} <= names  # physics, glue, data, build flow
    copies = []
    for i, path in enumerate(sources[:3]):
        copy = tmp_path / str(i) / path.name
        copy.parent.mkdir()
        copy.write_bytes(path.read_bytes())
        copies.append(copy)
    key = cache.source_key(copies)
    assert cache.source_key(copies) == key
    copies[1].write_bytes(copies[1].read_bytes() + b"\n")
    assert cache.source_key(copies) != key


def test_home_cache_is_the_default_without_xdg_cache_home(tmp_path, monkeypatch):
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / ".cache" / "sbg-fmu"


def test_two_processes_asking_at_once_both_get_one_complete_fmu(tmp_path):
    code = "from fmu_build.cache import cached_fmu; print(cached_fmu(log=lambda m: None))"
    env = {**__import__("os").environ, "XDG_CACHE_HOME": str(tmp_path)}
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env) for _ in range(2)]
    outputs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [err[-2000:] for _, err in outputs]
    paths = {out.strip() for out, _ in outputs}
    assert len(paths) == 1
    (path,) = paths
    with zipfile.ZipFile(path) as z:
        assert z.testzip() is None and "modelDescription.xml" in z.namelist()
    assert sorted(p.name for p in (tmp_path / "sbg-fmu").iterdir()) == [cache.Path(path).name, "kernels"]
