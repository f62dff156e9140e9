"""Where numba keeps the compiled kernels.

numba invalidates a cached function only when its own source file changes,
not when a kernel it calls does. The cache therefore lives in a folder named
by a hash of every source file that holds compiled code, so an edited or upgraded
kernel can never run stale machine code. ``HYDRASIM_CACHE_DIR`` (or
``NUMBA_CACHE_DIR``) chooses the parent folder.
"""
from __future__ import annotations

import hashlib
import os
import pathlib


def configure_cache() -> str:
    import numba

    pkg = pathlib.Path(__file__).resolve().parent
    h = hashlib.sha1()
    kernel_sources = [pkg / "numerics.py", pkg / "fluid.py", pkg / "assembly" / "dispatch.py",
                      pkg / "assembly" / "jacobian.py",
                      pkg / "ida_c.py", pkg / "pointers.py", *sorted((pkg / "mechanics").glob("*.py")),
                      *sorted((pkg / "components").glob("*.py"))]
    for f in kernel_sources:
        h.update(f.relative_to(pkg).as_posix().encode())
        h.update(f.read_bytes())
    base = os.environ.get("HYDRASIM_CACHE_DIR") or os.environ.get("NUMBA_CACHE_DIR")
    if not base:
        base = os.path.join(os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")),
                            "hydrasim")
    path = os.path.join(base, f"numba-{numba.__version__}-{h.hexdigest()[:16]}")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError:  # read-only home: numba falls back to its own locations
        return numba.config.CACHE_DIR
    numba.config.CACHE_DIR = path
    return path


CACHE_DIR = configure_cache()
