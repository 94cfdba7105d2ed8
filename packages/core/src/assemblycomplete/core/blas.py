"""One BLAS kernel on every machine, so that the same seed gives the same numbers everywhere.

NumPy and SciPy ship OpenBLAS built for many CPUs at once; at load time it picks the kernels
for the CPU it finds (``Haswell`` on AVX2 machines, ``SkylakeX``/``SapphireRapids`` on AVX-512
ones, ``Zen`` on AMD, ...). The kernels sum in different orders, so a matrix product such as
the PCA covariance ``X.T @ X`` differs in its last bits between machines. RANSAC amplifies
such bits into different poses: Table 2's RANSAC-only column moved by up to 20 points between
an AVX2 and an AVX-512 machine with the same seed and the same package versions.

:func:`pin` (run when ``assemblycomplete.geometry`` is first imported, before it imports
NumPy) sets ``OPENBLAS_CORETYPE=Haswell`` when the CPU can run those kernels (x86-64 with
AVX2 and FMA), unless the variable is already set or NumPy is already loaded (then the
process keeps what it has, and its child processes inherit the same). ``ASSEMBLYCOMPLETE_BLAS_CORE``
names another OpenBLAS core, or ``native`` to leave OpenBLAS its own choice.
:func:`blas_core` reports the kernels actually in use; every generated table records it.

This module imports nothing heavy: it must run before NumPy.
"""

from __future__ import annotations

import os
import platform
import sys

DEFAULT_CORE = "Haswell"
"""The OpenBLAS kernels pinned by default: the AVX2 ones, which every x86-64 CPU since 2013-2015 runs."""

_NEEDS = {"Haswell": ("avx2", "fma")}


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def pin() -> str | None:
    """Set ``OPENBLAS_CORETYPE`` for this process and its children; the core set, or None."""
    want = os.environ.get("ASSEMBLYCOMPLETE_BLAS_CORE", DEFAULT_CORE).strip()
    if not want or want.lower() == "native" or "OPENBLAS_CORETYPE" in os.environ:
        return None
    if "numpy" in sys.modules:  # too late for this process: keep children consistent with it
        return None
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return None
    needs = _NEEDS.get(want, ())
    if needs and not set(needs) <= _cpu_flags():
        return None
    os.environ["OPENBLAS_CORETYPE"] = want
    return want


def blas_core() -> str:
    """The OpenBLAS kernels NumPy's BLAS uses (``"Haswell"``, ``"SkylakeX"``, ...), or ``"unknown"``."""
    import ctypes

    import numpy  # noqa: F401 - loads NumPy's OpenBLAS

    try:
        with open("/proc/self/maps", encoding="ascii", errors="replace") as fh:
            paths = {ln.split()[-1] for ln in fh if len(ln.split()) >= 6}
    except OSError:
        return "unknown"
    libs = sorted(p for p in paths if "openblas" in os.path.basename(p).lower() and ".so" in os.path.basename(p))
    libs.sort(key=lambda p: "numpy" not in p)  # NumPy's own first
    for lib in libs:
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
            fn = getattr(handle, symbol, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                return (fn() or b"unknown").decode("ascii", "replace").strip()
    return "unknown"


pin()
