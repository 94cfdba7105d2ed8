"""Project-wide infrastructure that every package may import: the error types, bounded file
reading, atomic and staged outputs, folder locks, child processes, provenance, BLAS pinning.

It imports no other package of the project.
"""

from . import blas  # noqa: F401 - first: pins the BLAS kernels before NumPy loads (see blas.py)
