"""What the ROS 2 client needs before it starts, prepared by ``sidestep ros2`` itself.

rclpy installed from the package registry's wheels (``pip install "sidestep[ros]"``) keeps its
shared libraries in ``<prefix>/lib`` and ``site-packages/ros_*.libs``; the dynamic loader reads
``LD_LIBRARY_PATH`` once, when the process starts, so when those folders are missing from it the
command runs itself again (``os.execve``) with them added. The middleware defaults to Fast DDS
(``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``, the one the ``ros`` extra installs) and discovery to
this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``); a value the user set wins. An rclpy
of a ROS distribution (``source /opt/ros/<distro>/setup.bash``) comes with its environment set
and is left as it is.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

from ..core.errors import DependencyError

INSTALL = 'pip install "sidestep[ros]"'
GUARD = "SIDESTEP_ROS_ENV"  # set in the re-run process: never run again
DEFAULTS = {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


def rclpy_location() -> Path | None:
    """The folder rclpy is installed in, without importing it; None when it is absent."""
    try:
        spec = importlib.util.find_spec("rclpy")
    except (ImportError, ValueError):  # ValueError: sys.modules["rclpy"] is None
        return None
    if spec is None or not spec.origin:
        return None
    return Path(spec.origin).resolve().parent


def wheel_library_dirs(rclpy_dir: Path) -> list[str]:
    """The library folders of rclpy's wheels beside ``rclpy_dir`` (none for a distro's rclpy,
    whose folders its setup script put on the path)."""
    site = rclpy_dir.parent
    prefix_lib = Path(sys.prefix) / "lib"
    dirs = [str(p) for p in sorted(site.glob("ros_*.libs")) if p.is_dir()]
    if (prefix_lib / "librcl.so").exists():
        dirs.insert(0, str(prefix_lib))
    return dirs


def environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: this process's environment) with what rclpy's wheels need.

    Raises :class:`~sidestep.core.errors.DependencyError` (one line, the install command) when
    rclpy is not installed."""
    env = dict(os.environ if base is None else base)
    where = rclpy_location()
    if where is None:
        raise DependencyError(
            f"sidestep ros2 needs rclpy, the ROS 2 Python client: {INSTALL} "
            "(or source a ROS 2 distribution's setup.bash)"
        )
    for k, v in DEFAULTS.items():
        env.setdefault(k, v)
    have = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    add = [d for d in wheel_library_dirs(where) if d not in have]
    if add:
        env["LD_LIBRARY_PATH"] = os.pathsep.join(add + have)
    env["_ROS_WHEELS_BOOTSTRAP_COMPLETE"] = "1"  # the wheels' own start-up hook: done here
    return env


def prepare() -> None:
    """Make this process ready for rclpy: set the middleware defaults and, when the loader's
    path lacks the wheels' libraries, run this command again with them (once)."""
    env = environment()
    needs_restart = env.get("LD_LIBRARY_PATH", "") != os.environ.get("LD_LIBRARY_PATH", "")
    for k in DEFAULTS:
        os.environ[k] = env[k]
    if needs_restart and not os.environ.get(GUARD):
        env[GUARD] = "1"
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, list(sys.orig_argv), env)


def import_rclpy() -> None:
    """Import rclpy, or raise :class:`DependencyError` saying why and how to install it."""
    try:
        import rclpy  # noqa: F401
        from rclpy.impl.implementation_singleton import rclpy_implementation  # noqa: F401
    except ImportError as e:
        raise DependencyError(f"sidestep ros2: rclpy cannot be loaded ({e}); {INSTALL}") from None


__all__ = ["INSTALL", "environment", "import_rclpy", "prepare", "rclpy_location"]
