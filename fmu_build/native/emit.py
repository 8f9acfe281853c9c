"""The compiled entries as one relocatable ELF object for a baseline x86-64 CPU, with no Python in it.

numba compiles each entry of :mod:`fmu_build.native.entries` (and, linked into it, every kernel it
calls) to an LLVM module; :func:`emit_object` parses each module's IR, drops the host CPU from the
function attributes, links the modules into one with llvmlite and emits an object with a
``TargetMachine`` for :data:`CPU` (position-independent code, for a shared library). The entries keep
numba's native calling convention, ``int32 status = entry(&ret, &excinfo, args...)``;
:func:`entry_symbols` gives the C layer their symbol names.

This relies on numba internals (``Dispatcher.overloads``, ``CompileResult.library`` and ``fndesc``, the
library's module for linking,
the ``carray`` intrinsic, the calling convention): :data:`TESTED_NUMBA` lists the versions it is
tested with and :func:`check_versions` refuses any other.
"""
from __future__ import annotations

import re

TESTED_NUMBA = {"0.68.1": "0.50.0"}
"""numba versions the native build is tested with, and the llvmlite each comes with."""
CPU = "x86-64-v2"
"""Baseline CPU of the object (x86-64 with SSE4.2 and POPCNT: every x86-64 CPU since about 2009)."""
TRIPLE = "x86_64-unknown-linux-gnu"
_HOST_ATTRIBUTES = re.compile(r'\s*"target-(cpu|features)"="[^"]*"')


def check_versions() -> None:
    """RuntimeError unless numba and llvmlite are a pair in :data:`TESTED_NUMBA`."""
    import llvmlite
    import numba

    if TESTED_NUMBA.get(numba.__version__) != llvmlite.__version__:
        wanted = " or ".join(f"numba=={n} llvmlite=={ll}" for n, ll in TESTED_NUMBA.items())
        raise RuntimeError(f"the native FMU build relies on numba internals and is tested with {wanted};"
                           f" this is numba {numba.__version__} with llvmlite {llvmlite.__version__}:"
                           f" pip install {wanted.split(' or ')[0]}")


def _compile_result(entry):
    """The one compile result of an entry compiled with an explicit signature."""
    (result,) = entry.overloads.values()
    return result


def entry_symbols(entries) -> dict[str, str]:
    """{entry name: symbol name in the object} (numba's mangled names)."""
    return {e.__name__: _compile_result(e).fndesc.mangled_name for e in entries}


def linked_module(entries):
    """One llvmlite module holding every entry and everything it calls, host CPU attributes removed.

    Each entry's library gives its module for linking (numba keeps it as bitcode in a cache entry
    too, so entries loaded from numba's cache serve as well); there numba marks every definition
    ``linkonce_odr``; the entries are made external again, so the object defines them.
    """
    import llvmlite.binding as ll

    module = None
    for entry in entries:
        result = _compile_result(entry)
        part = ll.parse_assembly(_HOST_ATTRIBUTES.sub("", str(result.library._get_module_for_linking())))
        part.get_function(result.fndesc.mangled_name).linkage = ll.Linkage.external
        if module is None:
            module = part
        else:
            module.link_in(part)
    module.triple = TRIPLE
    module.verify()
    return module


def emit_object(entries) -> bytes:
    """The ELF object (bytes) of ``entries`` for :data:`CPU`, position-independent."""
    import llvmlite.binding as ll

    check_versions()
    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    module = linked_module(entries)
    machine = ll.Target.from_triple(TRIPLE).create_target_machine(cpu=CPU, features="", opt=3, reloc="pic",
                                                                  codemodel="default")
    module.data_layout = str(machine.target_data)
    return machine.emit_object(module)
