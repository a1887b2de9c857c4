"""ProxSuite's portable build, not its AVX2 or AVX-512 one: the same answer to the last bit.

The `proxsuite` package ships three builds of its solver and imports the widest one the CPU
runs. The AVX2 build answers one QP differently in its last bits from one solver object to the
next, depending on where its workspace lands on the heap (measured: the same 200 problems gave
the same bits in 2 of 9 objects made on different heaps; the portable build in 9 of 9, in the
same time, 4.7 against 4.5 ms for the 200 hardest), and a lock-step run whose QP falls back
often turns such a bit into a different run. Importing `proxqp` from here makes the package load
its portable build; it must happen before anything else imports `proxsuite`.
"""

from __future__ import annotations

import sys
import types

PORTABLE = "proxsuite.proxsuite_pywrap"


def _portable_proxqp():
    if "proxsuite" not in sys.modules:
        chooser = types.ModuleType("proxsuite.instructionset")
        chooser.has_AVX2 = chooser.has_AVX512F = lambda: False  # type: ignore[attr-defined]
        sys.modules["proxsuite.instructionset"] = chooser
        try:
            import proxsuite
        finally:
            del sys.modules["proxsuite.instructionset"]
    import proxsuite

    loaded = proxsuite._submodule.__name__
    if loaded != PORTABLE:
        raise ImportError(f"proxsuite was imported before controller.proxsuite_build and loaded "
                          f"{loaded}, not {PORTABLE}: import the controller first")  # fmt: skip
    return proxsuite.proxqp


proxqp = _portable_proxqp()
