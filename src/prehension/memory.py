"""Posture memory: the last m goal postures (article: m = 200), saved and loaded atomically."""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from prehension import validation as v
from prehension.errors import MemoryFileError
from prehension.fileio import write_json
from prehension.model import JOINT_NAMES

_FORMAT = "prehension-posture-memory"
_VERSION = 1


class PostureMemory:
    """A store of the last ``capacity`` goal postures.

    Args:
        capacity: how many postures are kept (the article's m), 1 .. 100000.
        postures: initial postures [rad], shape (k, 9); only the last ``capacity`` are kept.
    """

    def __init__(self, capacity: int = 200, postures: Iterable[NDArray[np.float64]] = ()) -> None:
        self.capacity = v.integer("memory", capacity, 1, 100_000)
        self._store: deque[NDArray[np.float64]] = deque(maxlen=self.capacity)
        self._array: NDArray[np.float64] | None = None
        rows = postures if isinstance(postures, np.ndarray) else list(postures)
        if len(rows):
            # One read-only copy of the kept rows: the store holds its rows (read-only views)
            # and it is the stacked array until the next add.
            block = np.array(v.matrix("postures", rows, len(JOINT_NAMES))[-self.capacity :])
            block.setflags(write=False)
            self._store.extend(block)
            self._array = block

    @classmethod
    def seeded(
        cls,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        rng: np.random.Generator,
        capacity: int = 200,
        count: int | None = None,
    ) -> PostureMemory:
        """A store filled with ``count`` (default ``capacity``) random postures within limits."""
        n = capacity if count is None else v.integer("count", count, 0, capacity)
        draws = rng.uniform(lower, upper, size=(n, len(lower)))
        return cls(capacity, draws)

    def add(self, posture: NDArray[np.float64]) -> None:
        """Store a goal posture (the oldest is forgotten when the store is full)."""
        p = v.vector("posture", posture, len(JOINT_NAMES)).copy()
        p.setflags(write=False)
        self._store.append(p)
        self._array = None

    def __len__(self) -> int:
        return len(self._store)

    def array(self) -> NDArray[np.float64]:
        """Stored postures, oldest first, shape (k, 9); read-only (kept until the next add)."""
        if not self._store:
            return np.zeros((0, len(JOINT_NAMES)))
        if self._array is None:
            self._array = np.stack(list(self._store))
            self._array.setflags(write=False)
        return self._array

    def save(self, path: str | Path) -> Path:
        """Write the store to a JSON file atomically (temporary name, then rename)."""
        path = Path(path)
        doc = {
            "format": _FORMAT,
            "version": _VERSION,
            "joint_names": list(JOINT_NAMES),
            "capacity": self.capacity,
            "postures_rad": self.array().tolist(),
        }
        write_json(path, doc, indent=None)
        return path

    @classmethod
    def load(cls, path: str | Path) -> PostureMemory:
        """Read a store written by :meth:`save`.

        Raises:
            MemoryFileError: the file is missing, not JSON, made for other joints, or holds
                postures that are not rows of nine finite angles, or a capacity outside
                [1, 100000].
        """
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except FileNotFoundError:
            raise MemoryFileError(f"posture memory file not found: {path}") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise MemoryFileError(f"posture memory file {path} is corrupt: {exc}") from None
        if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
            raise MemoryFileError(f"{path} is not a prehension posture memory file")
        if doc.get("joint_names") != list(JOINT_NAMES):
            raise MemoryFileError(
                f"{path} was saved for joints {doc.get('joint_names')}, "
                f"expected {list(JOINT_NAMES)}"
            )
        rows, capacity = doc.get("postures_rad"), doc.get("capacity")
        n = len(JOINT_NAMES)
        if not isinstance(rows, list) or not all(isinstance(r, list) and len(r) == n for r in rows):
            raise MemoryFileError(
                f"posture memory file {path} is corrupt: postures_rad must have shape (k, {n})"
            )
        try:
            arr = np.asarray(rows, dtype=np.float64).reshape(-1, n)
        except (TypeError, ValueError, OverflowError) as exc:
            raise MemoryFileError(f"posture memory file {path} is corrupt: {exc}") from None
        if not np.all(np.isfinite(arr)):
            raise MemoryFileError(f"posture memory file {path} holds non-finite angles")
        if isinstance(capacity, bool) or not isinstance(capacity, int):
            raise MemoryFileError(
                f"posture memory file {path} is corrupt: capacity must be an integer, "
                f"got {capacity!r}"
            )
        if not 1 <= capacity <= 100_000:
            raise MemoryFileError(
                f"posture memory file {path} is corrupt: capacity must be in [1, 100000], "
                f"got {capacity}"
            )
        return cls(capacity, arr)
