"""The pythonfmu workarounds refuse what they were not made for: another pythonfmu version (at build
time) and a binary that is not pythonfmu 0.7.0's (the exit/unload patch), instead of passing silently."""
import struct
from pathlib import Path

import pytest

from fmiglue import pythonfmu070
from fmu_build import teardown


def _pythonfmu_binary() -> bytes:
    from pythonfmu import builder
    return (Path(builder.HERE) / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so").read_bytes()


def test_the_installed_pythonfmu_is_the_supported_one():
    pythonfmu070.check_version()


def test_another_pythonfmu_version_is_refused_with_what_to_install():
    with pytest.raises(RuntimeError, match=r"pythonfmu 0\.7\.1 is installed.*pip install pythonfmu==0\.7\.0"):
        pythonfmu070.check_version("0.7.1")


def test_the_build_refuses_another_pythonfmu_before_building_anything(monkeypatch, tmp_path):
    import pythonfmu
    from fmu_build.build import build

    monkeypatch.setattr(pythonfmu, "__version__", "0.8.0")
    with pytest.raises(RuntimeError, match="pythonfmu 0.8.0 is installed"):
        build(tmp_path)
    assert not any(tmp_path.iterdir())


def test_the_patch_applies_all_three_changes_to_pythonfmus_binary():
    patched = teardown.patch_binary(_pythonfmu_binary())
    assert not teardown.state_destructor_registered(patched) and teardown.stays_loaded(patched)
    assert teardown.fix_exit(patched) == (patched, False)  # nothing left to change


def test_a_binary_that_is_not_pythonfmu_070s_is_refused_by_its_hash():
    elf = bytearray(_pythonfmu_binary())
    elf[-1] ^= 0xFF  # one byte of another build
    with pytest.raises(teardown.BinaryLayoutError, match="unknown pythonfmu binary"):
        teardown.patch_binary(bytes(elf))


def test_a_binary_for_another_architecture_is_refused_by_its_header():
    elf = bytearray(_pythonfmu_binary())
    struct.pack_into("<H", elf, 18, 183)  # EM_AARCH64
    with pytest.raises(teardown.BinaryLayoutError, match="not an x86-64 binary"):
        teardown.patch_binary(bytes(elf))


def test_an_already_patched_binary_is_refused_rather_than_patched_again():
    with pytest.raises(teardown.BinaryLayoutError, match="unknown pythonfmu binary"):
        teardown.patch_binary(teardown.patch_binary(_pythonfmu_binary()))
