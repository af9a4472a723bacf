"""Where the package's files are: the MJCF models, whether from a clone or a wheel."""

from __future__ import annotations

from pathlib import Path

from prehension.errors import ModelError

_PACKAGE_DIR = Path(__file__).resolve().parent


def models_dir() -> Path:
    """The folder that holds ``arm.xml`` and ``scene.xml``.

    An installed wheel carries the models inside the package (``prehension/models``); a clone
    (or an editable install of it) keeps them at the repository's top level (``models/``).
    """
    for candidate in (_PACKAGE_DIR / "models", _PACKAGE_DIR.parent.parent / "models"):
        if (candidate / "scene.xml").is_file():
            return candidate
    raise ModelError(
        f"cannot find the MJCF models: looked in {_PACKAGE_DIR / 'models'} and "
        f"{_PACKAGE_DIR.parent.parent / 'models'}; reinstall prehension"
    )


def model_path(name: str = "scene.xml") -> Path:
    """Path of one model file under :func:`models_dir` (``arm.xml`` or ``scene.xml``)."""
    path = models_dir() / name
    if not path.is_file():
        valid = sorted(p.name for p in models_dir().glob("*.xml"))
        raise ModelError(f"model file {name!r} not found; valid names: {valid}")
    return path
