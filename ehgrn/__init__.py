"""ehgrn: an evolving hierarchical gene regulatory network for swarm entrapment, on MuJoCo."""

import ctypes.util
import os
import sys

__version__ = "0.1.0"


def _choose_gl_backend() -> None:
    """Offscreen rendering: OSMesa where Debian's libosmesa6 is installed, else EGL (with a
    one-line note). MuJoCo reads MUJOCO_GL when first imported, so this runs first."""
    if "MUJOCO_GL" in os.environ:
        return
    if ctypes.util.find_library("OSMesa"):
        os.environ["MUJOCO_GL"] = "osmesa"
    else:
        os.environ["MUJOCO_GL"] = "egl"
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        if "mujoco" not in sys.modules:
            print(
                "ehgrn: OSMesa not found (apt-get install libosmesa6); rendering with EGL",
                file=sys.stderr,
            )


_choose_gl_backend()
