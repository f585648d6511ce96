# SPDX-License-Identifier: GPL-3.0-or-later
"""Bearing geometry and characteristic fault orders (include/rebsim/bearing.h).

Orders are events per shaft revolution; multiply by the shaft speed in Hz for Hz.
"""
import math
from ctypes import POINTER, byref, c_double, c_int

from . import _lib as L
from .errors import InvalidParameterError

__all__ = ["orders", "order", "catalogue", "geometry"]

_KEYS = ("elements", "element_diameter", "pitch_diameter", "contact_angle_deg")


def _entry_dict(e):
    g = e.geometry
    return {"name": e.name.decode(), "alias": e.alias.decode() if e.alias else None, "unit": e.unit.decode(),
            "source": e.source.decode(), "elements": int(g.n_elements), "element_diameter": g.element_diameter,
            "pitch_diameter": g.pitch_diameter, "contact_angle_deg": math.degrees(g.contact_angle_rad)}


def catalogue():
    """The built-in bearings: a list of dicts (name, alias, unit, source and the geometry keys)."""
    return [_entry_dict(L.reb_bearing_catalogue_get(i).contents) for i in range(L.reb_bearing_catalogue_count())]


def geometry(bearing=None, *, elements=None, element_diameter=None, pitch_diameter=None, contact_angle_deg=0.0):
    """The geometry dict of a catalogue name ('6205', 'SKF 6205-2RS', ...; case, spaces, '-' and '_'
    ignored) or of the keyword values (elements, element_diameter, pitch_diameter in one length
    unit, contact_angle_deg)."""
    if isinstance(bearing, str):
        e = POINTER(L.BearingEntry)()
        L.check(L.reb_bearing_lookup(bearing.encode(), byref(e)))
        return _entry_dict(e.contents)
    if isinstance(bearing, dict):
        unknown = set(bearing) - set(_KEYS) - {"name", "alias", "unit", "source"}
        if unknown:
            raise InvalidParameterError(f"bearing geometry: unknown key {sorted(unknown)[0]!r} ({', '.join(_KEYS)})")
        g = {"contact_angle_deg": 0.0}
        g.update({k: bearing[k] for k in _KEYS if k in bearing})
        return g
    if bearing is not None:
        raise TypeError("bearing: a catalogue name or a geometry dict")
    return {"elements": elements, "element_diameter": element_diameter, "pitch_diameter": pitch_diameter,
            "contact_angle_deg": contact_angle_deg}


def _c_geometry(g):
    for k in ("elements", "element_diameter", "pitch_diameter"):
        if g.get(k) is None:
            raise InvalidParameterError(f"bearing geometry: {k} missing")
    n = g["elements"]
    if n != int(n) or n < 1:
        raise InvalidParameterError(f"bearing geometry: elements must be a whole number >= 1 (got {n})")
    return L.BearingGeometry(int(n), float(g["element_diameter"]), float(g["pitch_diameter"]),
                             math.radians(float(g.get("contact_angle_deg", 0.0))))


def orders(bearing=None, **geometry_keys):
    """The five characteristic orders of a bearing: a dict ftf, bpfo, bpfi, bsf, bsf2 (2 x BSF),
    with ``name`` for a catalogue bearing. ``bearing`` is a catalogue name or a geometry dict, or
    give elements=, element_diameter=, pitch_diameter=, contact_angle_deg= (degrees, default 0).
    SKF 6205: BPFO 3.5848, BPFI 5.4152, FTF 0.3983, BSF 2.3567."""
    g = geometry(bearing, **geometry_keys)
    o = L.BearingOrders()
    L.check(L.reb_bearing_orders_compute(byref(_c_geometry(g)), byref(o)))
    out = {k: getattr(o, k) for k in ("ftf", "bpfo", "bpfi", "bsf", "bsf2")}
    if "name" in g:
        out["name"] = g["name"]
    return out


def order(bearing, fault, **geometry_keys):
    """The order of one fault kind: 'outer' (BPFO), 'inner' (BPFI), 'ball' (BSF), 'ball2' (2 x BSF),
    'cage' (FTF); also 'bpfo', 'bpfi', 'bsf', '2xbsf', 'ftf'."""
    k = c_int(0)
    L.check(L.reb_fault_kind_parse(str(fault).encode(), byref(k)))
    v = c_double(0)
    L.check(L.reb_bearing_order(byref(_c_geometry(geometry(bearing, **geometry_keys))), k.value, byref(v)))
    return v.value
