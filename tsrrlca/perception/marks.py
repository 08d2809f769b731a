"""The detectors' :class:`~tsrrlca.vocabulary.Landmark` objects, made without a second look.

``Landmark.__post_init__`` converts and checks what it is given (a kind, finite numbers, a
distance >= 0). The detectors of this package give it Python floats they computed from cleaned
readings (:mod:`tsrrlca.perception.readings`: no NaN, no infinity, ranges >= 0) and a
:class:`~tsrrlca.vocabulary.LandmarkKind`, which pass those checks unchanged, so
:func:`landmark` sets the four fields directly: the same object (equal, same hash) in less than
half the time, a dozen times a frame.
"""

from __future__ import annotations

from tsrrlca.vocabulary import Landmark, LandmarkKind

_new = object.__new__
_distance = Landmark.distance.__set__  # the slots' own setters: a frozen dataclass's fields
_angle = Landmark.angle_deg.__set__
_attribute = Landmark.attribute.__set__
_kind = Landmark.kind.__set__


def landmark(distance: float, angle_deg: float, attribute: float, kind: LandmarkKind) -> Landmark:
    """``Landmark(distance, angle_deg, attribute, kind)`` for numbers a detector computed:
    Python floats, not NaN, ``distance >= 0`` (m, deg, as :class:`Landmark` says)."""
    mark = _new(Landmark)
    _distance(mark, distance)
    _angle(mark, angle_deg)
    _attribute(mark, attribute)
    _kind(mark, kind)
    return mark
