"""Keep pythonfmu 0.7.0's Linux binary in an FMU from touching its interpreter state at exit.

The abort at a host's exit ("corrupted double-linked list", docs/interoperability.md) is a
use-after-free in pythonfmu's export library (``pythonfmu-export/src/pythonfmu/PySlaveInstance.cpp``):

* the library keeps its interpreter state in a namespace-scope ``std::shared_ptr<PyState> pyState``,
  created at the first fmi2Instantiate. Its C++ static destructor is registered with
  ``__cxa_atexit`` and runs in ``exit()``'s handlers: it releases the last reference and frees the
  128-byte block that holds the ``PyState`` and the reference counts;
* the library also has ``__attribute__((destructor)) onLibraryUnload()``, which calls
  ``finalizePythonInterpreter()``, i.e. ``pyState = nullptr``. It is a ``.fini_array`` entry, run
  by the dynamic loader's ``_dl_fini`` *after* the exit handlers, on the already destroyed
  ``shared_ptr``: it releases the freed block once more. The atomic decrement of the use count
  writes 4 bytes at offset 8 of the freed chunk. When glibc has put the chunk in its unsorted or
  small bins, those bytes are the ``bk`` pointer of a free-list node, and the next ``free`` that
  consolidates it (scipy's libgfortran closing its units at exit) aborts; when the chunk is in the
  thread cache they hit the cache key and nothing shows. Whether it aborts thus depends on the
  heap at exit (seen in 1-22 % of fmpy hosts). If the use count read happens to be 1, ``~PyState``
  runs twice.

valgrind's memcheck shows it in every run (``Invalid read of size 4 at finalizePythonInterpreter
... 8 bytes inside a block of size 128 free'd ... by __run_exit_handlers``).

The fix (:func:`fix_exit`) makes pythonfmu's binary leave its interpreter state alone at exit:

* :func:`remove_unload_destructor`: ``DT_FINI_ARRAYSZ`` is shortened so that the loader no longer
  calls ``onLibraryUnload`` (meant for a library unloaded by ``dlclose``, which never happens to this
  one: :func:`keep_loaded`);
* :func:`skip_state_destructor`: the static initialiser registers the ``shared_ptr``'s destructor
  with ``__cxa_atexit`` through one GOT slot; its relocation is pointed at the binary's empty ``_fini``
  instead, so no exit handler destroys the state. In a Python host that changes nothing (pythonfmu's
  thread has long ended there). In a non-Python host it means the interpreter pythonfmu started is
  not finalised at exit (as in a Python host that leaves with ``os._exit``). Finalising it in an exit
  handler, after the destructors of libraries loaded later (numba's LLVM, OpenBLAS, libgfortran) have
  run, is the likely cause of the C host's SIGSEGV after all its output in 1 of about 110 normal exits
  with the first change alone (not traced to a frame: too rare to catch under a debugger).

A third change is not about exit: :func:`keep_loaded` marks the binary ``DF_1_NODELETE``, so that a
host's ``dlclose`` cannot unmap the code of pythonfmu's worker thread while that thread still runs
(a SIGSEGV in in-process hosts that free a refused instance at once).

Only ELF64 little-endian x86-64 shared objects are read (pythonfmu's ``linux64`` binary). The build
calls :func:`patch_binary`, which patches only the binary these changes were made for (pythonfmu
0.7.0's ``libpythonfmu-export.so``, known by its SHA-256) and fails the build when any of the three
changes does not apply, instead of passing silently (defect 4 of :mod:`fmiglue.pythonfmu070`).
"""
from __future__ import annotations

import hashlib
import struct

UNLOAD_SYMBOL = "_ZN12_GLOBAL__N_115onLibraryUnloadEv"
"""``(anonymous namespace)::onLibraryUnload()`` in pythonfmu-export's PySlaveInstance.cpp."""
STATE_DESTRUCTOR = "_ZNSt10shared_ptrIN9pythonfmu7PyStateEED1Ev"
"""``std::shared_ptr<pythonfmu::PyState>::~shared_ptr()``, registered for ``pyState`` at load time."""
EMPTY_FINI = bytes.fromhex("f30f1efa4883ec084883c408c3")
"""The code of an empty ``_fini``: ``endbr64; sub $8, %rsp; add $8, %rsp; ret``."""
_SHT_SYMTAB, _SHT_RELA, _SHT_DYNSYM = 2, 4, 11
_PT_DYNAMIC, _PT_LOAD = 2, 1
_DT_NULL, _DT_FINI, _DT_FINI_ARRAY, _DT_FINI_ARRAYSZ = 0, 13, 26, 28
_DT_FLAGS_1, _DF_1_NODELETE = 0x6FFFFFFB, 0x8
_R_X86_64_GLOB_DAT, _R_X86_64_RELATIVE = 6, 8


PYTHONFMU_LINUX64_SHA256 = "4be156a552c16f30eb4395805c59855d8d4086056d0f165442565f6c5fbac0c9"
"""SHA-256 of ``pythonfmu/resources/binaries/linux64/libpythonfmu-export.so`` of the pythonfmu 0.7.0 wheel."""
_EM_X86_64 = 62


class BinaryLayoutError(ValueError):
    """The binary is not the kind this fix understands; the message says what was found."""


def _sections(elf: bytes) -> list[tuple[int, int, int, int, int, int]]:
    """Section headers as ``(type, addr, offset, size, link, entsize)``."""
    shoff, = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
    out = []
    for i in range(shnum):
        _, sh_type, _, addr, offset, size, link, _, _, entsize = struct.unpack_from("<IIQQQQIIQQ", elf, shoff + i * shentsize)
        out.append((sh_type, addr, offset, size, link, entsize))
    return out


def _symbol_value(elf: bytes, sections, name: str) -> int | None:
    """Value (address) of the ``.symtab`` symbol ``name``, or None when absent (stripped binary)."""
    wanted = name.encode()
    for sh_type, _, offset, size, link, entsize in sections:
        if sh_type != _SHT_SYMTAB:
            continue
        strtab = sections[link][2]
        for pos in range(offset, offset + size, entsize):
            st_name, _, _, _, st_value, _ = struct.unpack_from("<IBBHQQ", elf, pos)
            end = elf.index(b"\0", strtab + st_name)
            if elf[strtab + st_name:end] == wanted:
                return st_value
    return None


def _relative_targets(elf: bytes, sections, start: int, stop: int) -> dict[int, int]:
    """``{address: target}`` of the R_X86_64_RELATIVE relocations that fill ``[start, stop)``."""
    out = {}
    for sh_type, _, offset, size, _, entsize in sections:
        if sh_type != _SHT_RELA:
            continue
        for pos in range(offset, offset + size, entsize):
            r_offset, r_info, r_addend = struct.unpack_from("<QQq", elf, pos)
            if (r_info & 0xFFFFFFFF) == _R_X86_64_RELATIVE and start <= r_offset < stop:
                out[r_offset] = r_addend
    return out


def _program_headers(elf: bytes):
    """``(p_type, p_offset, p_vaddr, p_filesz)`` of each program header."""
    phoff, = struct.unpack_from("<Q", elf, 0x20)
    phentsize, phnum = struct.unpack_from("<HH", elf, 0x36)
    for i in range(phnum):
        p_type, _, p_offset, p_vaddr, _, p_filesz, _, _ = struct.unpack_from("<IIQQQQQQ", elf, phoff + i * phentsize)
        yield p_type, p_offset, p_vaddr, p_filesz


def _dynamic_segment(elf: bytes) -> tuple[int, int]:
    """File offset and size of the ``PT_DYNAMIC`` segment."""
    for p_type, p_offset, _, p_filesz in _program_headers(elf):
        if p_type == _PT_DYNAMIC:
            return p_offset, p_filesz
    raise BinaryLayoutError("the binary has no PT_DYNAMIC segment (not a shared object)")


def _dynamic_entries(elf: bytes) -> dict[int, tuple[int, int]]:
    """``{d_tag: (file offset of the entry, d_val)}`` of the ``PT_DYNAMIC`` segment."""
    start, size = _dynamic_segment(elf)
    out = {}
    for pos in range(start, start + size, 16):
        tag, val = struct.unpack_from("<qQ", elf, pos)
        if tag == _DT_NULL:
            break
        out.setdefault(tag, (pos, val))
    return out


def fini_targets(elf: bytes) -> list[int]:
    """Addresses of the functions the loader calls from ``.fini_array`` at exit, in array order."""
    _check_header(elf)
    dynamic = _dynamic_entries(elf)
    if _DT_FINI_ARRAY not in dynamic:
        return []
    start, size = dynamic[_DT_FINI_ARRAY][1], dynamic.get(_DT_FINI_ARRAYSZ, (0, 0))[1]
    targets = _relative_targets(elf, _sections(elf), start, start + size)
    return [targets.get(address, 0) for address in range(start, start + size, 8)]


def _check_header(elf: bytes) -> None:
    if elf[:4] != b"\x7fELF":
        raise BinaryLayoutError("not an ELF file (no \\x7fELF magic)")
    if elf[4] != 2 or elf[5] != 1:
        raise BinaryLayoutError(f"not a 64-bit little-endian ELF (class {elf[4]}, data {elf[5]})")
    machine = struct.unpack_from("<H", elf, 18)[0]
    if machine != _EM_X86_64:
        raise BinaryLayoutError(f"not an x86-64 binary (e_machine {machine}, x86-64 is {_EM_X86_64})")


def remove_unload_destructor(elf: bytes) -> tuple[bytes, bool]:
    """The binary without ``onLibraryUnload`` among its exit destructors, and whether it changed.

    ``elf`` is returned unchanged (``False``) when it has no such symbol (another pythonfmu, or a
    stripped binary) or when the loader no longer calls it (already fixed). The entry must be the
    first or the last of ``.fini_array`` (it is the last in pythonfmu 0.7.0's binary): then
    ``DT_FINI_ARRAYSZ`` is shortened by 8 bytes (and ``DT_FINI_ARRAY`` moved past it when it is the
    first). Raises :class:`BinaryLayoutError` for anything else.
    """
    _check_header(elf)
    sections = _sections(elf)
    unload = _symbol_value(elf, sections, UNLOAD_SYMBOL)
    targets = fini_targets(elf)
    if unload is None or unload not in targets:
        return elf, False
    dynamic = _dynamic_entries(elf)
    (array_pos, start), (size_pos, size) = dynamic[_DT_FINI_ARRAY], dynamic[_DT_FINI_ARRAYSZ]
    out = bytearray(elf)
    if targets[-1] == unload:
        struct.pack_into("<Q", out, size_pos + 8, size - 8)
    elif targets[0] == unload:
        struct.pack_into("<Q", out, array_pos + 8, start + 8)
        struct.pack_into("<Q", out, size_pos + 8, size - 8)
    else:
        raise BinaryLayoutError(f"{UNLOAD_SYMBOL} is neither the first nor the last of the {len(targets)}"
                                " .fini_array entries: cannot drop it by resizing the array")
    return bytes(out), True


def _file_offset(elf: bytes, address: int) -> int:
    """File offset of a virtual ``address`` (through the ``PT_LOAD`` segment holding it)."""
    for p_type, p_offset, p_vaddr, p_filesz in _program_headers(elf):
        if p_type == _PT_LOAD and p_vaddr <= address < p_vaddr + p_filesz:
            return p_offset + address - p_vaddr
    raise BinaryLayoutError(f"address {address:#x} is in no loaded segment")


def _destructor_slots(elf: bytes, sections) -> list[int]:
    """File offsets of the relocations that fill a GOT slot with :data:`STATE_DESTRUCTOR`."""
    out = []
    for sh_type, _, offset, size, link, entsize in sections:
        if sh_type != _SHT_RELA or sections[link][0] != _SHT_DYNSYM:
            continue
        symtab, strtab = sections[link][2], sections[sections[link][4]][2]
        for pos in range(offset, offset + size, entsize):
            _, r_info, _ = struct.unpack_from("<QQq", elf, pos)
            if (r_info & 0xFFFFFFFF) != _R_X86_64_GLOB_DAT:
                continue
            st_name, = struct.unpack_from("<I", elf, symtab + (r_info >> 32) * 24)
            if elf[strtab + st_name:elf.index(b"\0", strtab + st_name)] == STATE_DESTRUCTOR.encode():
                out.append(pos)
    return out


def state_destructor_registered(elf: bytes) -> bool:
    """Whether an exit handler of the binary destroys pythonfmu's interpreter state."""
    _check_header(elf)
    return bool(_destructor_slots(elf, _sections(elf)))


def skip_state_destructor(elf: bytes) -> tuple[bytes, bool]:
    """The binary with the GOT slot of :data:`STATE_DESTRUCTOR` filled with its empty ``_fini``, and
    whether it changed (module docstring).

    The ``R_X86_64_GLOB_DAT`` relocation of that slot becomes ``R_X86_64_RELATIVE`` to ``DT_FINI``
    (16 bytes of ``.rela.dyn``). Unchanged (``False``) without such a relocation; raises
    :class:`BinaryLayoutError` when there is more than one or ``DT_FINI`` is not an empty function.
    """
    _check_header(elf)
    slots = _destructor_slots(elf, _sections(elf))
    if not slots:
        return elf, False
    if len(slots) > 1:
        raise BinaryLayoutError(f"{len(slots)} GOT slots hold {STATE_DESTRUCTOR}: expected one")
    fini = _dynamic_entries(elf).get(_DT_FINI, (0, 0))[1]
    start = _file_offset(elf, fini) if fini else 0
    if not fini or elf[start:start + len(EMPTY_FINI)] != EMPTY_FINI:
        raise BinaryLayoutError("the binary's DT_FINI is not an empty function: no no-op to register instead")
    out = bytearray(elf)
    struct.pack_into("<Qq", out, slots[0] + 8, _R_X86_64_RELATIVE, fini)
    return bytes(out), True


def stays_loaded(elf: bytes) -> bool:
    """Whether the binary is marked ``DF_1_NODELETE`` (``dlclose`` never unmaps it)."""
    _check_header(elf)
    return bool(_dynamic_entries(elf).get(_DT_FLAGS_1, (0, 0))[1] & _DF_1_NODELETE)


def keep_loaded(elf: bytes) -> tuple[bytes, bool]:
    """The binary marked ``DF_1_NODELETE``, and whether it changed.

    pythonfmu's first fmi2Instantiate in a process starts a ``std::thread`` (``PyState``'s worker);
    in a host that already runs Python it has nothing to do and returns at once, but nothing joins
    it, and its last instructions (the thread state's destructor) are in this library. A host that
    frees the instance and unloads the library straight away (fmpy's ``freeInstance`` calls
    ``dlclose``; an instance refused at its first calls lives a few milliseconds) can unmap that code
    before the thread has run it: a SIGSEGV in a thread started by libstdc++, the core dump shows.
    The ``STB_GNU_UNIQUE`` symbols only keep the first copy of the library loaded; every fresh
    extraction of an FMU is another copy. With the flag ``dlclose`` leaves every copy mapped (the
    loader's ``-z nodelete``). Written into ``DT_FLAGS_1`` when the binary has one, else into the first
    spare ``DT_NULL`` slot of the dynamic section (one 16-byte entry; a ``DT_NULL`` stays after it).
    """
    _check_header(elf)
    dynamic = _dynamic_entries(elf)
    out = bytearray(elf)
    if _DT_FLAGS_1 in dynamic:
        pos, flags = dynamic[_DT_FLAGS_1]
        if flags & _DF_1_NODELETE:
            return elf, False
        struct.pack_into("<qQ", out, pos, _DT_FLAGS_1, flags | _DF_1_NODELETE)
        return bytes(out), True
    start, size = _dynamic_segment(elf)
    for pos in range(start, start + size, 16):
        if struct.unpack_from("<q", elf, pos)[0] == _DT_NULL:
            break
    else:
        raise BinaryLayoutError("the dynamic section has no DT_NULL terminator")
    if pos + 32 > start + size or any(elf[pos:pos + 32]):
        raise BinaryLayoutError("the dynamic section has no spare DT_NULL slot for DT_FLAGS_1")
    struct.pack_into("<qQ", out, pos, _DT_FLAGS_1, _DF_1_NODELETE)
    return bytes(out), True


def fix_exit(elf: bytes) -> tuple[bytes, bool]:
    """:func:`remove_unload_destructor`, :func:`skip_state_destructor` and :func:`keep_loaded`;
    whether anything changed."""
    elf, unload = remove_unload_destructor(elf)
    elf, state = skip_state_destructor(elf)
    elf, kept = keep_loaded(elf)
    return elf, unload or state or kept


def patch_binary(elf: bytes) -> bytes:
    """The three changes of :func:`fix_exit` applied to pythonfmu 0.7.0's Linux binary, every one of them.

    BinaryLayoutError if ``elf`` is not an x86-64 ELF64, is not the binary the changes were made for
    (its SHA-256 is not :data:`PYTHONFMU_LINUX64_SHA256`: another pythonfmu build, a stripped or
    relinked copy) or if one of the changes does not apply to it.
    """
    _check_header(elf)
    digest = hashlib.sha256(elf).hexdigest()
    if digest != PYTHONFMU_LINUX64_SHA256:
        raise BinaryLayoutError(f"unknown pythonfmu binary (SHA-256 {digest}): the exit and unload patches are made"
                                f" for pythonfmu 0.7.0's libpythonfmu-export.so (SHA-256 {PYTHONFMU_LINUX64_SHA256});"
                                " install pythonfmu==0.7.0")
    elf, unload = remove_unload_destructor(elf)
    elf, state = skip_state_destructor(elf)
    elf, kept = keep_loaded(elf)
    missing = [name for name, done in (("remove_unload_destructor", unload), ("skip_state_destructor", state),
                                       ("keep_loaded", kept)) if not done]
    if missing:
        raise BinaryLayoutError(f"the patches {missing} did not apply to pythonfmu 0.7.0's binary")
    return elf
