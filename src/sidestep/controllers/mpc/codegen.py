"""Code generation for the MPC's solvers: CasADi functions written out as C, compiled once per
source into a shared library cached under ``$SIDESTEP_CACHE`` (default
``$XDG_CACHE_HOME/sidestep`` or ``~/.cache/sidestep``), and loaded back.

The library's name is the hash of the generated source, the compiler, its flags and CasADi's
version: a second solver of the same problem shape, in this process or any later one, loads
the library already built (:data:`compiles` counts the compilations of this process). The
``ddp`` solver compiles by default wherever :func:`compiler` finds a C compiler, and is
interpreted by CasADi's virtual machine otherwise. ``SIDESTEP_KERNELS=numpy``, the switch of
every compiled kernel (:mod:`sidestep.core.kernels`), turns the default off; so does
``SIDESTEP_JIT=0``, which leaves the numba kernels as they are and only this C uncompiled (the
test suite sets it).

The generated passes are compiled with ``FLAGS`` (−O1: long straight-line code, which higher
levels compile several times longer for no faster code); hand-written C they call
(:mod:`.ddp_kernels`) is compiled with ``KERNEL_FLAGS`` (−O3, vectorised), first alone into a
small library that defines the CasADi functions the passes are built with, then linked into the
passes' library. ``-fno-math-errno`` and ``-fno-trapping-math`` change no value: they let the
compiler inline ``sqrt`` and vectorise the branch-free loops.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path
from typing import Any

compiles = 0  # shared libraries this process compiled (the others were loaded from the cache)


def compiler() -> str | None:
    """The C compiler: ``$CC`` (when it names an executable), else ``cc`` or ``gcc`` on the
    PATH; None when there is none."""
    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc)
    return shutil.which("cc") or shutil.which("gcc")


def default_on() -> bool:
    """Whether ``ddp`` compiles when ``jit`` is left unset: a compiler is found,
    ``$SIDESTEP_KERNELS`` is not ``numpy`` and ``$SIDESTEP_JIT`` is not 0, false, no or off."""
    from ...core.kernels import env_backend

    if env_backend() == "numpy" or os.environ.get("SIDESTEP_JIT", "").strip().lower() in (
        "0",
        "false",
        "no",
        "off",
    ):
        return False
    return compiler() is not None


def cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(os.environ.get("SIDESTEP_CACHE", Path(root) / "sidestep"))


FLAGS = ("-O1", "-fno-math-errno", "-fPIC")  # the generated passes: long straight-line code
KERNEL_FLAGS = ("-O3", "-fno-math-errno", "-fno-trapping-math", "-fPIC")  # hand-written loops,
# vectorised (:mod:`.ddp_kernels`); neither option changes a value


def _library(
    prefix: str, sources: list[tuple[str, tuple[str, ...]]], ca_version: str
) -> Path | None:
    """The shared library of the C ``sources`` (text, flags), each compiled with its own flags
    and linked, cached as ``prefix_<hash>.so`` by the hash of the sources, the compiler, the
    flags and CasADi's version; None, with a warning, where no compiler is found or the
    compile fails."""
    global compiles
    cc = compiler()
    h = hashlib.sha256()
    for text, flags in sources:
        h.update(text.encode() + b"\0" + " ".join(flags).encode() + b"\0")
    h.update(f"{cc} {ca_version}".encode())
    lib = cache_dir() / f"{prefix}_{h.hexdigest()[:24]}.so"
    if lib.exists():
        return lib
    try:
        if cc is None:
            raise OSError("no C compiler ($CC, cc or gcc) found")
        lib.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
            objs = []
            for i, (text, flags) in enumerate(sources):
                c_file, obj = Path(tmp, f"{prefix}{i}.c"), Path(tmp, f"{prefix}{i}.o")
                c_file.write_text(text)
                subprocess.run(
                    [cc, *flags, "-c", str(c_file), "-o", str(obj)],
                    check=True,
                    capture_output=True,
                    text=True,
                )
                objs.append(str(obj))
            so = Path(tmp, f"{prefix}.so")
            subprocess.run(
                [cc, "-shared", *objs, "-o", str(so), "-lm"],
                check=True,
                capture_output=True,
                text=True,
            )
            os.replace(so, lib)  # atomic: a concurrent process loads a whole library
        compiles += 1
    except (OSError, subprocess.CalledProcessError) as e:
        detail = getattr(e, "stderr", "") or str(e)
        warnings.warn(
            f"mpc jit: compiling failed ({detail.strip()[:200]}); the solver runs interpreted",
            RuntimeWarning,
            stacklevel=4,
        )
        return None
    return lib


def kernels(ca: Any, text: str, names: tuple[str, ...]) -> list | None:
    """Hand-written C functions in CasADi's external convention, compiled (``KERNEL_FLAGS``,
    cached) and loaded as CasADi functions that generated code can call by name; None where
    they cannot be compiled."""
    lib = _library("kernels", [(text, KERNEL_FLAGS)], ca.__version__)
    return None if lib is None else [ca.external(n, str(lib)) for n in names]


def compiled(ca: Any, funcs: list, extra: str | None = None) -> list:
    """The functions as C (CasADi's code generator), compiled (``FLAGS``) with the hand-written
    C ``extra`` that they call (``KERNEL_FLAGS``) into a shared library cached by the hash of
    its sources, and loaded back; the functions unchanged, with a warning, where no compiler
    is found or the compile fails."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("ddp.c", {"with_header": False})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        src = Path(tmp, "ddp.c").read_text()
    sources: list[tuple[str, tuple[str, ...]]] = [(src, FLAGS)] + (
        [(extra, KERNEL_FLAGS)] if extra else []
    )
    lib = _library("ddp", sources, ca.__version__)
    if lib is None:
        return funcs
    return [ca.external(f.name(), str(lib)) for f in funcs]


__all__ = [
    "FLAGS",
    "KERNEL_FLAGS",
    "cache_dir",
    "compiled",
    "compiler",
    "compiles",
    "default_on",
    "kernels",
]
