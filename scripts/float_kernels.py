"""Other floating-point kernels for the portability pass of ``make test``.

A result that depends on the last bit of a float passes on one machine and
fails on the next: which of two tied actions rounding puts ahead, or whether an
error of 3e-12 is under a tolerance of 1e-12, changes with the SIMD loops NumPy
dispatches to, the OpenBLAS kernel and the instructions numba compiles for.
``make portable`` runs the unit tests and the chapters' checks once more with
all three changed at once:

* NumPy's SIMD loops limited to its baseline (``NPY_DISABLE_CPU_FEATURES``
  lists every dispatch target of this NumPy build: no AVX2, no AVX-512);
* OpenBLAS (NumPy's and SciPy's) on an older kernel (``OPENBLAS_CORETYPE``:
  Nehalem, SSE only, on x86-64; a plain ARMv8 kernel on aarch64);
* numba compiling for a generic CPU (``NUMBA_CPU_NAME=generic``: no FMA
  contraction, no wide vectors).

``python scripts/float_kernels.py`` prints those settings as ``NAME=value``
words for ``env``; ``--check`` (run under them) prints the kernels in use and
fails if NumPy or OpenBLAS did not take them, so the pass cannot silently test
the default kernels twice.
"""

from __future__ import annotations

import argparse
import platform
import sys

CORETYPE = {"x86_64": "Nehalem", "AMD64": "Nehalem", "aarch64": "ARMV8", "arm64": "ARMV8"}


def settings() -> dict[str, str]:
    """The environment of the portability pass on this machine."""
    from numpy._core._multiarray_umath import __cpu_dispatch__

    env = {"NUMBA_CPU_NAME": "generic"}
    if __cpu_dispatch__:
        env["NPY_DISABLE_CPU_FEATURES"] = ",".join(__cpu_dispatch__)
    coretype = CORETYPE.get(platform.machine())
    if coretype:
        env["OPENBLAS_CORETYPE"] = coretype
    return env


def check() -> int:
    """Print the kernels in use; 1 if the pass's settings did not take effect."""
    import numba
    import scipy.linalg  # noqa: F401 (loads SciPy's own OpenBLAS, so it is listed too)
    import threadpoolctl
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    problems = []
    active = [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]
    print(f"NumPy SIMD dispatch targets in use: {active or 'none (baseline only)'}")
    if active:
        problems.append(f"NumPy still dispatches to {active}")
    wanted = settings().get("OPENBLAS_CORETYPE", "")
    for lib in threadpoolctl.threadpool_info():
        if lib.get("internal_api") != "openblas":
            continue
        arch = lib.get("architecture", "?")
        print(f"OpenBLAS {lib.get('filepath', '?').rsplit('/', 1)[-1]}: kernel {arch}")
        if wanted and arch.lower() != wanted.lower():
            problems.append(f"OpenBLAS runs the {arch} kernel, not {wanted}")
    print(f"numba compiles for: {numba.config.CPU_NAME}")
    if numba.config.CPU_NAME != "generic":
        problems.append("numba does not compile for a generic CPU")
    for problem in problems:
        print(f"float_kernels: {problem}", file=sys.stderr)
    return 1 if problems else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="verify the settings took effect")
    args = parser.parse_args()
    if args.check:
        return check()
    print(" ".join(f"{name}={value}" for name, value in settings().items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
