"""Code generation for the MPC's solvers: CasADi functions written out as C, compiled once per
source into a shared library cached under ``$SIDESTEP_CACHE`` (default
``$XDG_CACHE_HOME/sidestep`` or ``~/.cache/sidestep``), and loaded back.

The library's name is the hash of the generated source, the compiler, its flags and CasADi's
version: a second solver of the same problem shape, in this process or any later one, loads
the library already built (:data:`compiles` counts the compilations of this process). The
``ddp`` solver compiles by default wherever :func:`compiler` finds a C compiler, and is
interpreted by CasADi's virtual machine otherwise (``SIDESTEP_JIT=0`` turns the default off).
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
    """Whether ``ddp`` compiles when ``jit`` is left unset: a compiler is found and
    ``$SIDESTEP_JIT`` is not 0, false, no or off."""
    if os.environ.get("SIDESTEP_JIT", "").strip().lower() in ("0", "false", "no", "off"):
        return False
    return compiler() is not None


def cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(os.environ.get("SIDESTEP_CACHE", Path(root) / "sidestep"))


def compiled(ca: Any, funcs: list) -> list:
    """The functions as C (CasADi's code generator), compiled with -O1 into a shared library
    cached by the hash of its source, and loaded back; the functions unchanged, with a warning,
    where no compiler is found or the compile fails."""
    global compiles
    cc = compiler()
    flags = ["-O1", "-fPIC", "-shared"]
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("ddp.c", {"with_header": False})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        src = Path(tmp, "ddp.c").read_bytes()
    key = hashlib.sha256(src + " ".join([str(cc), *flags, ca.__version__]).encode()).hexdigest()[:24]
    lib = cache_dir() / f"ddp_{key}.so"
    if not lib.exists():
        try:
            if cc is None:
                raise OSError("no C compiler ($CC, cc or gcc) found")
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                c_file, so = Path(tmp, "ddp.c"), Path(tmp, "ddp.so")
                c_file.write_bytes(src)
                subprocess.run([cc, *flags, str(c_file), "-o", str(so), "-lm"], check=True,
                               capture_output=True, text=True)
                os.replace(so, lib)  # atomic: a concurrent process loads a whole library
            compiles += 1
        except (OSError, subprocess.CalledProcessError) as e:
            detail = getattr(e, "stderr", "") or str(e)
            warnings.warn(f"mpc jit: compiling failed ({detail.strip()[:200]}); the solver runs "
                          "interpreted", RuntimeWarning, stacklevel=3)
            return funcs
    return [ca.external(f.name(), str(lib)) for f in funcs]


__all__ = ["cache_dir", "compiled", "compiler", "compiles", "default_on"]
