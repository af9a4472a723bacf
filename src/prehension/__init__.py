"""prehension: posture-based motion planning for reach and grasp on MuJoCo.

An implementation of Rosenbaum, Meulenbroek, Vaughan & Jansen (2001), "Posture-based motion
planning: Applications to grasping", Psychological Review 108(4), 709-734.
"""

import os

# Headless rendering by default: MuJoCo picks its GL backend when first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

from prehension.errors import (
    InvalidInputError,
    MemoryFileError,
    ModelError,
    PrehensionError,
    RenderError,
    SceneError,
)
from prehension.model import JOINT_NAMES, Arm

__version__ = "0.1.0"

__all__ = [
    "JOINT_NAMES",
    "Arm",
    "InvalidInputError",
    "MemoryFileError",
    "ModelError",
    "PrehensionError",
    "RenderError",
    "SceneError",
    "__version__",
]
