"""Test-wide setup: headless rendering through EGL unless the caller chose a backend.

MuJoCo picks its OpenGL backend when it is first imported, and several test modules import
``mujoco`` before ``prehension`` (whose ``__init__`` sets the same default), so the default
is set here, before any test module is imported.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
