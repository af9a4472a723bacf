"""One exception tree for the package.

Every error the package raises on purpose derives from :class:`PrehensionError`, so a caller
can catch them all at once; the subclasses say what went wrong.
"""

from __future__ import annotations


class PrehensionError(Exception):
    """Base class of every error raised by prehension."""


class InvalidInputError(PrehensionError, ValueError):
    """A value given by the caller is out of its allowed range.

    The message names the field and the allowed range or the valid names.
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


class SceneError(PrehensionError):
    """A scene cannot be composed: things overlap, a mesh is unusable, and so on."""


class ModelError(PrehensionError):
    """The MJCF model files are missing or do not compile."""


class MemoryFileError(PrehensionError):
    """A posture-memory file is missing, corrupt or does not match the model."""


class RenderError(PrehensionError):
    """No OpenGL backend could start, or a render could not be written."""
