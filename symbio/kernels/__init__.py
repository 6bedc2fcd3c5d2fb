"""Kernels at runtime: finding, building, caching and loading the generated packages.

:func:`load_kernels` gives the loaded kernels of a model in one coordinate set, from a
package that ``symbio compile`` wrote or from this user's cache (:mod:`.cache`), compiling
one when none serves (:mod:`.store`); :func:`casadi_functions` gives a package's CasADi
functions (for the NLPs of static optimization).
"""

from symbio.kernels.cache import CacheEntry, CacheError, CacheKey, cache_root, clean, entries
from symbio.kernels.store import (
    CasadiFunctions,
    KernelsError,
    casadi_functions,
    find_package,
    import_package,
    kernel_package,
    load_kernels,
    package_problem,
)

__all__ = [
    "CacheEntry",
    "CacheError",
    "CacheKey",
    "CasadiFunctions",
    "KernelsError",
    "cache_root",
    "casadi_functions",
    "clean",
    "entries",
    "find_package",
    "import_package",
    "kernel_package",
    "load_kernels",
    "package_problem",
]
