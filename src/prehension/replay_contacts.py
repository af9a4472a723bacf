"""MuJoCo's contact array of one ``MjData`` as fixed NumPy views, for the replay's reads.

``d.contact`` builds a new wrapper, and each of its fields a new array, on every access
(about a microsecond each); the replay reads the contacts at every sample and every grip
period.  The contacts always sit at the start of the data's arena, whose address is fixed
for the life of the ``MjData``, so the views here are made once (at the first contact seen)
and sliced to ``d.ncon`` at each read: the same bytes as ``d.contact``'s fields.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

#: The fields viewed, with their per-contact shape and dtype.
_FIELDS: dict[str, tuple[tuple[int, ...], str]] = {
    "dist": ((), "<f8"),
    "pos": ((3,), "<f8"),
    "frame": ((9,), "<f8"),
    "dim": ((), "<i4"),
    "geom": ((2,), "<i4"),
    "efc_address": ((), "<i4"),
}


class _Memory:
    """An ``__array_interface__`` over foreign memory that keeps its owner alive."""

    def __init__(
        self,
        address: int,
        shape: tuple[int, ...],
        typestr: str,
        strides: tuple[int, ...],
        owner: Any,
    ) -> None:
        self.__array_interface__ = {
            "data": (address, False),
            "shape": shape,
            "typestr": typestr,
            "strides": strides,
            "version": 3,
        }
        self.owner = owner


class ContactViews:
    """Views of ``d``'s whole contact array (as many contacts as its arena can hold).

    Made by :func:`contact_views` once ``d`` has a contact; slice each to ``d.ncon``.

    Attributes:
        rows: every contact's bytes, shape (capacity, itemsize), uint8.
        itemsize: bytes per contact (``sizeof(mjContact)``).
        offsets: each viewed field's byte offset within a contact.
        dist, pos, frame, dim, geom, efc_address: the fields, shapes (capacity, ...).
    """

    def __init__(self, d: mujoco.MjData) -> None:
        contact = d.contact
        dist = contact.dist
        if not len(dist):
            raise ValueError("contact views need a contact to locate the array")
        base = int(dist.__array_interface__["data"][0])
        itemsize = int(dist.strides[0])
        capacity = int(d.narena) // itemsize
        self.base, self.itemsize = base, itemsize
        self.offsets: dict[str, int] = {}
        for name, (shape, typestr) in _FIELDS.items():
            field = getattr(contact, name)
            offset = int(field.__array_interface__["data"][0]) - base
            if field.dtype != np.dtype(typestr) or field.strides[0] != itemsize:
                raise ValueError(f"unexpected layout of mjContact.{name}")
            self.offsets[name] = offset
            inner = tuple(int(s) for s in field.strides[1:])
            view = np.asarray(
                _Memory(base + offset, (capacity, *shape), typestr, (itemsize, *inner), d)
            )
            setattr(self, name, view)
        self.rows: NDArray[np.uint8] = np.asarray(
            _Memory(base, (capacity, itemsize), "|u1", (itemsize, 1), d)
        )
        self.dist: NDArray[np.float64]
        self.pos: NDArray[np.float64]
        self.frame: NDArray[np.float64]
        self.dim: NDArray[np.int32]
        self.geom: NDArray[np.int32]
        self.efc_address: NDArray[np.int32]

    def still_valid(self, d: mujoco.MjData) -> bool:
        """Whether ``d``'s contacts still begin where these views do (they always should)."""
        return d.ncon == 0 or int(d.contact.dist.__array_interface__["data"][0]) == self.base

    def field(self, rows: NDArray[np.uint8], name: str) -> NDArray[Any]:
        """Field ``name`` of contacts copied as :attr:`rows` bytes, shape (k, ...), a copy."""
        shape, typestr = _FIELDS[name]
        size = np.dtype(typestr).itemsize * math.prod(shape)
        off = self.offsets[name]
        raw = np.ascontiguousarray(rows[:, off : off + size])
        return raw.view(typestr).reshape((len(rows), *shape))


def contact_views(d: mujoco.MjData) -> ContactViews | None:
    """:class:`ContactViews` of ``d``, or ``None`` while it has no contact."""
    return ContactViews(d) if d.ncon else None


class ContactCache:
    """The :class:`ContactViews` of one ``MjData``, made at its first contact and kept for
    its life (the replays that take a pooled ``MjData`` share them).

    Args:
        d: the data.

    Attributes:
        views: the views once made (``None`` before the data's first contact).
    """

    def __init__(self, d: mujoco.MjData) -> None:
        self.d = d
        self.views: ContactViews | None = None

    def make(self) -> ContactViews:
        """:attr:`views`, made now if need be (the data must have a contact)."""
        if self.views is None:
            self.views = ContactViews(self.d)
        return self.views


__all__ = ["ContactCache", "ContactViews", "contact_views"]
