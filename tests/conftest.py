"""Test-wide setup: headless rendering through EGL unless the caller chose a backend, and
the property-based tests' profile.

MuJoCo picks its OpenGL backend when it is first imported, and several test modules import
``mujoco`` before ``prehension`` (whose ``__init__`` sets the same default), so the default
is set here, before any test module is imported.

Hypothesis: the examples are derandomised by default, so the suite fails or passes the same
way on every machine and every run (CI included, whether or not it sets ``CI``).
``HYPOTHESIS_PROFILE=explore`` draws new examples on each run, for hunting new cases (a
failure is kept in ``.hypothesis/`` and replayed first next time).
"""

import os

from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
