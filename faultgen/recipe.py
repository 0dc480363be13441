"""Recipes: TOML parameter sets → validated, immutable :class:`Recipe`.

A recipe is data (PyBaMM's "parameter set"): the machine as named components,
the operating point, the fault, the solver settings and, for datasets, the
sampling plan. SI units, the unit in every key name (angles of the geometry are
given in degrees, ``_deg``, as the paper's Table 1 does, and converted at the
boundary). The keys are listed in :mod:`faultgen.recipe_schema`.

* Fixed sections ``[operating] [fault] [simulation] [noise] [sampling]``; every
  key has a default.
* Component sections, tables keyed by name: ``[shafts.NAME] [disks.NAME]
  [bearings.NAME] [meshes.NAME] [loads.NAME]``. A component key is reached with
  a dotted path (``bearings.DE.designation``); ``*`` in an override stands for
  every component of the section (``--set 'bearings.*.preload_m=3e-5'``).
* ``base = "paper"`` (a shipped recipe's name or a path relative to the recipe)
  starts from another recipe: tables merge key by key, the recipe gives only what
  differs.
* A recipe in the first version's flat form (``[gear] [shafts] [bearing]`` of
  the paper's two-shaft machine) is converted on load into components
  ``shafts.input``, ``shafts.output``, ``meshes.mesh`` and ``bearings.B1..B4``;
  :attr:`Recipe.notes` says so.

Overrides use TOML value syntax (``--set fault.order=9``); a bare word that is
not valid TOML is a string (``--set fault.type=inner``).

Bad input raises :class:`faultgen.errors.InputError` with one line that names
the key, the value and what is allowed; unknown keys get the closest known key
suggested.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from .errors import InputError
from .recipe_schema import (BEARING_GEOMETRY_KEYS, COMPONENTS, LEGACY, REQUIRED, SECTIONS, SPALL_KEYS,
                            WAVINESS_KEYS, Key)

__all__ = ["Recipe", "load_recipe", "parse_override", "recipe_from_dict", "key_spec", "SECTIONS",
           "COMPONENTS"]

#: component names: a letter, then letters, digits, ``-`` or single ``_`` (they become channel
#: prefixes, and ``__`` separates the parts of a parameter column name)
_NAME = re.compile(r"^[A-Za-z](?:[A-Za-z0-9-]|_(?!_))*$")

#: internal steps per output sample when ``simulation.steps_per_sample = "auto"``: the band
#: min(0.4 fs, 0.1 fs k) then reaches the anti-alias filter's 0.4 fs
AUTO_STEPS_PER_SAMPLE = 4

#: Parts of a recipe that change the structure or the static load of the system:
#: scenarios differing only in other keys share one System (and its modal basis).
SYSTEM_SECTIONS = ("shafts", "disks", "bearings", "meshes")  # sensors and rotating loads are not
SYSTEM_KEYS = ("operating.input_torque_nm", "operating.input_shaft", "operating.gravity_m_s2",
               "operating.gravity_direction", "simulation.mode_cutoff_hz", "simulation.static_correction")


# --------------------------------------------------------------------------- the Recipe object
#: the types of a recipe's leaves, checked first: ``isinstance(leaf, typing.Mapping)`` costs about a
#: microsecond, and most of the few hundred nodes of a resolved recipe are leaves (freezing and
#: thawing them were a third of a ``with_overrides`` before, which a dataset's plan makes per scenario)
_LEAVES = frozenset((str, float, int, bool, type(None)))


def _freeze(obj):
    if type(obj) in _LEAVES:
        return obj
    if isinstance(obj, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in obj.items()})
    if isinstance(obj, (list, tuple)):
        return tuple(_freeze(v) for v in obj)
    return obj


def _thaw(obj):
    if type(obj) in _LEAVES:
        return obj
    if isinstance(obj, Mapping):
        return {k: _thaw(v) for k, v in obj.items()}
    if isinstance(obj, tuple):
        return [_thaw(v) for v in obj]
    return obj


@dataclass(frozen=True, eq=False)
class Recipe:
    """A validated, immutable recipe with every key resolved.

    Index with a dotted key (``recipe["fault.type"]``,
    ``recipe["bearings.DE.ball_count"]``) or get a whole section
    (``recipe.section("bearings")``). :meth:`to_dict` gives a plain,
    JSON-serialisable copy; :meth:`with_overrides` a new, re-validated recipe.

    Attributes
    ----------
    notes : tuple of str
        What the loader did beyond validation (a flat recipe converted).
    """

    data: Mapping[str, Any]
    source: str | None = None
    notes: tuple = field(default=())

    def __getitem__(self, dotted: str) -> Any:
        node = self.data
        for part in dotted.split("."):
            try:
                node = node[part]
            except (KeyError, TypeError):
                raise KeyError(dotted) from None
        return node

    def get(self, dotted: str, default=None):
        try:
            return self[dotted]
        except KeyError:
            return default

    def section(self, name: str) -> Mapping[str, Any]:
        return self.data[name]

    def names(self, section: str) -> tuple[str, ...]:
        """Names of the components of a section, in recipe order."""
        return tuple(self.data[section])

    def to_dict(self) -> dict:
        return _thaw(self.data)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Recipe":
        """A new recipe with ``{"section.key": value}`` applied and validated."""
        raw = self.to_dict()
        for dotted, value in overrides.items():
            _set_dotted(raw, dotted, value)
        return recipe_from_dict(raw, source=self.source)

    def fingerprint(self, keys: Iterable[str] | None = None, sections: Iterable[str] = ()) -> str:
        """Stable hash of the given keys and sections (all of the recipe when both empty)."""
        d = self.to_dict()
        if keys is None and not sections:
            part = d
        else:
            part = {s: d[s] for s in sections}
            for k in keys or ():
                part[k] = self[k]
        blob = json.dumps(part, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def system_fingerprint(self) -> str:
        """Hash of what defines the System: components, static loads, gravity, torque and modal settings.

        Rotating loads (unbalance, rotating forces) do not change the static
        equilibrium or the modes: scenarios that differ only in them share a System.
        """
        d = self.to_dict()
        part = {s: d[s] for s in SYSTEM_SECTIONS}
        part["loads"] = {n: v for n, v in d["loads"].items() if v["kind"] == "static"}
        for k in SYSTEM_KEYS:
            part[k] = self[k]
        part["simulation.mode_cutoff_hz"] = mode_cutoff_hz(self)  # "auto" follows fs
        blob = json.dumps(part, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def __eq__(self, other):
        return isinstance(other, Recipe) and self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash(self.fingerprint())

    def __repr__(self):
        return f"Recipe(source={self.source!r}, fault={self['fault.type']!r}, speed={self['operating.input_speed_hz']} Hz)"


# --------------------------------------------------------------------------- values
def _fmt(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {_fmt(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _err(key: str, value, allowed: str) -> InputError:
    return InputError(f"recipe error: {key} = {_fmt(value)}: allowed {allowed}")


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _coerce(dotted: str, spec: Key, value):
    """Check the type and range of one value; return it in canonical form."""
    kind = spec.kind
    allowed = spec.allowed or (" | ".join(_fmt(c) for c in spec.choices) if spec.choices else kind)
    if value is REQUIRED:
        raise InputError(f"recipe error: {dotted} is missing: allowed {allowed}")
    if kind == "int_or_auto":
        if value == "auto":
            return value
        kind = "int"
    if kind.endswith("_or_catalogue"):
        if isinstance(value, str):
            if value not in spec.choices:
                raise _err(dotted, value, allowed)
            return value
        kind = kind.removesuffix("_or_catalogue")
    if kind == "float":
        if not _is_number(value) or math.isnan(value):
            raise _err(dotted, value, allowed)
        value = float(value)
        if math.isinf(value) and not (spec.check and spec.check(value)):
            raise _err(dotted, value, allowed)
    elif kind == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise _err(dotted, value, allowed)
    elif kind == "bool":
        if not isinstance(value, bool):
            raise _err(dotted, value, allowed)
    elif kind == "str":
        if not isinstance(value, str) or value not in spec.choices:
            raise _err(dotted, value, " | ".join(_fmt(c) for c in spec.choices))
        return value
    elif kind == "name":
        if isinstance(value, int) and not isinstance(value, bool):
            value = str(value)  # --set bearings.DE.designation=6205 parses as a TOML integer
        if not isinstance(value, str):
            raise _err(dotted, value, allowed)
        return value
    elif kind == "float_or_str":
        if isinstance(value, str):
            if value not in spec.choices:
                raise _err(dotted, value, allowed)
            return value
        if not _is_number(value) or not math.isfinite(value):
            raise _err(dotted, value, allowed)
        value = float(value)
    elif kind in ("int_pair", "float_pair"):
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise _err(dotted, value, allowed)
        if kind == "int_pair":
            if not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
                raise _err(dotted, value, allowed)
            value = tuple(int(v) for v in value)
        else:
            if not all(_is_number(v) and math.isfinite(v) for v in value):
                raise _err(dotted, value, allowed)
            value = tuple(float(v) for v in value)
    elif kind == "float_triple":
        if _is_number(value):
            value = (value,) * 3
        if (not isinstance(value, (list, tuple)) or len(value) != 3
                or not all(_is_number(v) and math.isfinite(v) for v in value)):
            raise _err(dotted, value, allowed)
        value = tuple(float(v) for v in value)
    elif kind == "float_list":
        if _is_number(value):
            value = (value,)
        if not isinstance(value, (list, tuple)) or not all(_is_number(v) and math.isfinite(v) for v in value):
            raise _err(dotted, value, allowed)
        value = tuple(float(v) for v in value)
    elif kind == "float_rows":
        if not isinstance(value, (list, tuple)) or not all(
                isinstance(row, (list, tuple)) and len(row) == 4
                and all(_is_number(v) and math.isfinite(v) for v in row) for row in value):
            raise _err(dotted, value, allowed)
        value = tuple(tuple(float(v) for v in row) for row in value)
    elif kind == "table":
        if not isinstance(value, Mapping):
            raise _err(dotted, value, allowed)
        return copy.deepcopy(dict(value))
    if spec.check is not None and not spec.check(value):
        raise _err(dotted, value, allowed)
    return value


def key_spec(dotted: str) -> Key:
    """The :class:`~faultgen.recipe_schema.Key` of a dotted key (``fault.order``, ``bearings.DE.preload_m``).

    Raises
    ------
    KeyError
        Not a key of the schema.
    """
    parts = dotted.split(".")
    if len(parts) == 2 and parts[0] in SECTIONS and parts[1] in SECTIONS[parts[0]]:
        return SECTIONS[parts[0]][parts[1]]
    if len(parts) == 3 and parts[0] in COMPONENTS and parts[2] in COMPONENTS[parts[0]]:
        return COMPONENTS[parts[0]][parts[2]]
    raise KeyError(dotted)


def _set_dotted(raw: dict, dotted: str, value) -> None:
    parts = dotted.split(".")
    if len(parts) < 2 or not all(parts):
        raise InputError(f"recipe error: {dotted!r}: a key is written section.key or section.NAME.key, "
                         f"e.g. fault.order or bearings.DE.designation")
    if len(parts) > 3:
        raise InputError(f"recipe error: {dotted!r}: at most three parts, section.NAME.key")
    section = parts[0]
    if section in LEGACY and section not in raw and len(parts) == 2 and _is_new_form(raw):
        raise InputError(f"recipe error: {dotted!r}: the recipe describes its machine as components; "
                         f"allowed keys such as {_legacy_hint(section)}")
    raw.setdefault(section, {})
    if not isinstance(raw[section], dict):
        raise InputError(f"recipe error: {section} = {_fmt(raw[section])}: allowed a table")
    if len(parts) == 2:
        raw[section][parts[1]] = value
        return
    name, key = parts[1], parts[2]
    targets = list(raw[section]) if name == "*" else [name]
    if name == "*" and not targets:
        raise InputError(f"recipe error: {dotted!r}: the recipe has no {section}")
    for target in targets:
        table = raw[section].setdefault(target, {})
        if not isinstance(table, dict):
            raise InputError(f"recipe error: {section}.{target} = {_fmt(table)}: allowed a table")
        table[key] = value


def _legacy_hint(section: str) -> str:
    return {"gear": "meshes.NAME.teeth", "bearing": "bearings.NAME.preload_m or bearings.*.preload_m",
            "shafts": "shafts.NAME.diameter_m"}.get(section, f"{section}.NAME.key")


# --------------------------------------------------------------------------- the flat form
def _is_new_form(raw: Mapping) -> bool:
    return not _is_legacy(raw)


def _is_legacy(raw: Mapping) -> bool:
    """The flat form: [gear]/[bearing], a flat [shafts], or no machine at all (the first
    version's defaults: the paper's two-shaft machine)."""
    return _has_flat_machine(raw) or not any(s in raw for s in COMPONENTS)


def _has_flat_machine(raw: Mapping) -> bool:
    if "gear" in raw or "bearing" in raw:
        return True
    shafts = raw.get("shafts")
    return isinstance(shafts, Mapping) and any(not isinstance(v, Mapping) for v in shafts.values())


def _resolve_fixed(sections: Mapping[str, Mapping[str, Key]], raw: Mapping, prefix: str = "") -> dict:
    out = {}
    for section, keys in sections.items():
        content = raw.get(section, {})
        if not isinstance(content, Mapping):
            raise _err(prefix + section, content, "a table")
        for key in content:
            if key not in keys:
                known = list(keys)
                raise InputError(f"recipe error: unknown key {prefix}{section}.{key}{_suggest(key, known)}; "
                                 f"allowed keys of [{prefix}{section}]: {', '.join(known)}")
        out[section] = {key: _coerce(f"{prefix}{section}.{key}", spec, content.get(key, spec.default))
                        for key, spec in keys.items()}
    return out


def _hands(arrangement: str) -> tuple[int, int]:
    """Hands s of the (smaller z, larger z) bearings of a pair (docs/model.md §4.6)."""
    return (1, -1) if arrangement == "back_to_back" else (-1, 1)


def _convert_legacy(raw: Mapping) -> dict:
    """The first version's flat ``[gear] [shafts] [bearing]`` → components (same machine, same numbers)."""
    old = _resolve_fixed(LEGACY, raw)
    g, s, b = old["gear"], old["shafts"], old["bearing"]
    length = s["length_m"]
    for key in ("input_bearing_positions_m", "output_bearing_positions_m"):
        lo, hi = s[key]
        if not (0 <= lo < hi <= length):
            raise _err(f"shafts.{key}", [lo, hi], f"two increasing positions in [0, {length}] (shafts.length_m)")
    for key in ("gear_position_m", "input_torque_position_m", "output_torque_position_m"):
        if not 0 <= s[key] <= length:
            raise _err(f"shafts.{key}", s[key], f"a position in [0, {length}] (shafts.length_m)")
    half = b["ball_diameter_m"] / 2
    for key in ("inner_groove_radius_m", "outer_groove_radius_m"):
        if not b[key] > half:
            raise _err(f"bearing.{key}", b[key], f"a radius > ball_diameter_m/2 = {half:g} m (a conforming groove)")
    new = {k: copy.deepcopy(v) for k, v in raw.items() if k not in LEGACY}
    material = {k: s[k] for k in ("element_length_m", "young_modulus_pa", "poisson_ratio", "density_kg_m3",
                                  "timoshenko")}
    new["shafts"] = {
        "input": {"length_m": length, "diameter_m": s["input_diameter_m"], **material,
                  "input_torque_position_m": s["input_torque_position_m"]},
        "output": {"length_m": length, "diameter_m": s["output_diameter_m"], **material,
                   "load_torque_position_m": s["output_torque_position_m"]},
    }
    new["meshes"] = {"mesh": {"pinion_shaft": "input", "gear_shaft": "output",
                              "pinion_position_m": s["gear_position_m"], "gear_position_m": s["gear_position_m"],
                              "density_kg_m3": s["density_kg_m3"], **_thaw(g)}}
    hands = _hands(b["arrangement"])
    geometry = {k: b[k] for k in (*BEARING_GEOMETRY_KEYS, "young_modulus_pa", "poisson_ratio",
                                  "hertz_constant_n_m1p5", "preload_m")}
    new["bearings"] = {}
    for shaft, names, key in (("input", ("B1", "B2"), "input_bearing_positions_m"),
                              ("output", ("B3", "B4"), "output_bearing_positions_m")):
        for name, z, hand in zip(names, s[key], hands):
            new["bearings"][name] = {"shaft": shaft, "position_m": z, "hand": hand, "radial_clearance_m": 0.0,
                                     **geometry}
    new.setdefault("operating", {})
    new["operating"] = {"input_shaft": "input", **new["operating"]}
    new.setdefault("fault", {})
    new["fault"] = {"bearing": "B1", **new["fault"]}
    # the first version's solver defaults (2 steps per sample, modes to 10 kHz) keep their meaning
    new["simulation"] = {"steps_per_sample": 2, "mode_cutoff_hz": 10000.0, **new.get("simulation", {})}
    return new


# --------------------------------------------------------------------------- components
def _resolve_components(raw: Mapping) -> dict:
    out = {}
    seen: dict[tuple, str] = {}
    for section, keys in COMPONENTS.items():
        content = raw.get(section, {})
        if not isinstance(content, Mapping):
            raise _err(section, content, f"a table of named {section}, e.g. [{section}.NAME]")
        out[section] = {}
        for name, table in content.items():
            where = f"{section}.{name}"
            if not _NAME.match(name):
                raise _err(where, name, "a name of letters, digits, - and single _ starting with a letter")
            if not isinstance(table, Mapping):
                raise _err(where, table, f"a table of keys of [{section}.NAME]")
            # one name per component (case-insensitive: names become channel prefixes); a sensor may
            # take its bearing's name (its channel <name>_acc_* differs from the bearing's)
            other = seen.get((name.lower(), section == "sensors"))
            if other is not None:
                raise _err(where, name, f"a name not used by another component ({other} has it)")
            seen[(name.lower(), section == "sensors")] = where
            for key in table:
                if key not in keys:
                    known = list(keys)
                    raise InputError(f"recipe error: unknown key {where}.{key}{_suggest(key, known)}; "
                                     f"allowed keys of [{section}.NAME]: {', '.join(known)}")
            values = {}
            for key, spec in keys.items():
                value = table.get(key, spec.default)
                if section == "bearings" and key in BEARING_GEOMETRY_KEYS + ("radial_clearance_m",) \
                        and value == "catalogue":
                    values[key] = value  # filled from the designation below
                    continue
                values[key] = _coerce(f"{where}.{key}", spec, value)
            out[section][name] = values
    for name, b in out["bearings"].items():
        _fill_from_catalogue(name, b)
    return out


def _fill_from_catalogue(name: str, b: dict) -> None:
    where = f"bearings.{name}"
    if b["designation"]:
        from .model.catalogue import lookup

        entry = lookup(b["designation"], key=f"{where}.designation")
        for key in BEARING_GEOMETRY_KEYS + ("radial_clearance_m",):
            if b[key] == "catalogue":
                b[key] = getattr(entry, key)
        b["designation"] = entry.designation
    else:
        missing = [k for k in BEARING_GEOMETRY_KEYS if b[k] == "catalogue"]
        if missing:
            raise InputError(f"recipe error: {where}.{missing[0]} is missing: allowed a value, or "
                             f"{where}.designation = a catalogue bearing (e.g. \"6205\")")
        if b["radial_clearance_m"] == "catalogue":
            b["radial_clearance_m"] = 0.0
    for key in BEARING_GEOMETRY_KEYS + ("radial_clearance_m",):
        b[key] = _coerce(f"{where}.{key}", COMPONENTS["bearings"][key], b[key])
    if isinstance(b["ball_count"], float):
        b["ball_count"] = int(b["ball_count"])


# --------------------------------------------------------------------------- validation
def recipe_from_dict(raw: Mapping[str, Any], source: str | None = None) -> Recipe:
    """Validate a nested dict (as parsed from TOML) and resolve defaults.

    ``base`` is resolved relative to ``source`` (a shipped recipe's name or a
    path); the flat form of the first version is converted (see the module
    docstring).
    """
    if not isinstance(raw, Mapping):
        raise InputError("recipe error: the recipe must be a table of sections")
    raw = _with_base(raw, source, ())
    notes = []
    if _is_legacy(raw):
        raw = _convert_legacy(raw)
        notes.append("converted from the flat [gear] [shafts] [bearing] form into shafts.input, "
                     "shafts.output, meshes.mesh and bearings.B1..B4")
    known = list(SECTIONS) + list(COMPONENTS)
    for section in raw:
        if section not in known:
            raise InputError(f"recipe error: unknown section [{section}]{_suggest(section, known)}; "
                             f"allowed sections: {', '.join(known)}")
    resolved = _resolve_fixed(SECTIONS, raw)
    resolved.update(_resolve_components(raw))
    _check_relations(resolved)
    if resolved["sampling"]["space"]:
        from .dataset.sampler import validate_space  # the sampler owns the space grammar

        validate_space(resolved)
    return Recipe(data=_freeze(resolved), source=source, notes=tuple(notes))


def _shaft_length(r: dict, where: str, shaft: str) -> float:
    if shaft not in r["shafts"]:
        names = list(r["shafts"])
        raise _err(f"{where}.shaft" if not where.startswith("meshes") else where, shaft,
                   f"the name of a shaft ({', '.join(names) or 'none defined'}){_suggest(shaft, names)}")
    return r["shafts"][shaft]["length_m"]


def _check_position(r: dict, key: str, z: float, shaft: str) -> None:
    length = r["shafts"][shaft]["length_m"]
    if not 0 <= z <= length * (1 + 1e-12):
        raise _err(key, z, f"a position in [0, {length:g}] (shafts.{shaft}.length_m)")


def _check_relations(r: dict) -> None:
    """Checks that involve more than one key."""
    if not r["shafts"]:
        raise InputError("recipe error: shafts = {}: allowed at least one [shafts.NAME] table")
    if not r["bearings"]:
        raise InputError("recipe error: bearings = {}: allowed at least one [bearings.NAME] table")
    for name, s in r["shafts"].items():
        where = f"shafts.{name}"
        if s["segments"]:
            rows = sorted(s["segments"])
            if abs(rows[0][0]) > 1e-12 or abs(rows[-1][1] - s["length_m"]) > 1e-9 or any(
                    abs(a[1] - b[0]) > 1e-12 for a, b in zip(rows, rows[1:])) or any(
                    not (row[1] > row[0] and row[2] > row[3] >= 0) for row in rows):
                raise _err(f"{where}.segments", [list(x) for x in s["segments"]],
                           f"contiguous rows [start_m, end_m, outer_m, inner_m] from 0 to {s['length_m']:g} "
                           f"with outer > inner >= 0")
        elif not s["diameter_m"] > 0:
            raise _err(f"{where}.diameter_m", s["diameter_m"], "a number > 0 (or give segments)")
        elif not s["inner_diameter_m"] < s["diameter_m"]:
            raise _err(f"{where}.inner_diameter_m", s["inner_diameter_m"],
                       f"a number in [0, {s['diameter_m']:g}) (shafts.{name}.diameter_m)")
        for key in ("input_torque_position_m", "load_torque_position_m"):
            if s[key] != "none":
                _check_position(r, f"{where}.{key}", s[key], name)
    op = r["operating"]
    if op["input_shaft"] == "":
        op["input_shaft"] = next(iter(r["shafts"]))
    elif op["input_shaft"] not in r["shafts"]:
        names = list(r["shafts"])
        raise _err("operating.input_shaft", op["input_shaft"],
                   f"the name of a shaft ({', '.join(names)}){_suggest(op['input_shaft'], names)}")
    for name, d in r["disks"].items():
        where = f"disks.{name}"
        _shaft_length(r, where, d["shaft"])
        _check_position(r, f"{where}.position_m", d["position_m"], d["shaft"])
        given = [d[k] != "auto" for k in ("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2")]
        if any(given) and not all(given):
            missing = [k for k, g in zip(("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2"), given)
                       if not g][0]
            raise _err(f"{where}.{missing}", "auto", "a number > 0: give mass and both inertias, or none")
        if not any(given) and not (d["outer_diameter_m"] > d["inner_diameter_m"] and d["width_m"] > 0):
            raise _err(f"{where}.outer_diameter_m", d["outer_diameter_m"],
                       f"a diameter > inner_diameter_m with width_m > 0 (or give mass_kg and the inertias)")
        if all(given) and d["polar_inertia_kg_m2"] > 2 * d["diametral_inertia_kg_m2"] * (1 + 1e-9):
            raise _err(f"{where}.polar_inertia_kg_m2", d["polar_inertia_kg_m2"],
                       f"at most 2 x {where}.diametral_inertia_kg_m2 (a rigid body has Ip <= 2 Id)")
    if len(r["meshes"]) > 1:
        raise _err("meshes", list(r["meshes"]), "at most one mesh (multi-stage trains are not supported yet)")
    for name, m in r["meshes"].items():
        where = f"meshes.{name}"
        _shaft_length(r, f"{where}.pinion_shaft", m["pinion_shaft"])
        _shaft_length(r, f"{where}.gear_shaft", m["gear_shaft"])
        if m["pinion_shaft"] == m["gear_shaft"]:
            raise _err(f"{where}.gear_shaft", m["gear_shaft"],
                       f"a shaft other than the pinion's ({m['pinion_shaft']}): a mesh joins two shafts")
        _check_position(r, f"{where}.pinion_position_m", m["pinion_position_m"], m["pinion_shaft"])
        _check_position(r, f"{where}.gear_position_m", m["gear_position_m"], m["gear_shaft"])
        keys = [f"{wheel}_{q}" for wheel in ("pinion", "gear")
                for q in ("mass_kg", "polar_inertia_kg_m2", "diametral_inertia_kg_m2")]
        for wheel in ("pinion", "gear"):
            wk = [k for k in keys if k.startswith(wheel)]
            given = [m[k] != "auto" for k in wk]
            if any(given) and not all(given):
                missing = [k for k, g in zip(wk, given) if not g][0]
                raise _err(f"{where}.{missing}", "auto", f"a number > 0: give all of {', '.join(wk)} or none")
            if all(given) and m[wk[1]] > 2 * m[wk[2]] * (1 + 1e-9):
                raise _err(f"{where}.{wk[1]}", m[wk[1]], f"at most 2 x {where}.{wk[2]} (a rigid body has Ip <= 2 Id)")
    _shaft_speed_ratios(r)  # every shaft must get a speed
    for name, b in r["bearings"].items():
        where = f"bearings.{name}"
        _shaft_length(r, where, b["shaft"])
        _check_position(r, f"{where}.position_m", b["position_m"], b["shaft"])
        half = b["ball_diameter_m"] / 2
        for key in ("inner_groove_radius_m", "outer_groove_radius_m"):
            if not b[key] > half:
                raise _err(f"{where}.{key}", b[key], f"a radius > ball_diameter_m/2 = {half:g} m (a conforming groove)")
        if not b["pitch_diameter_m"] > 2 * b["ball_diameter_m"]:
            raise _err(f"{where}.pitch_diameter_m", b["pitch_diameter_m"],
                       f"a diameter > 2 x ball_diameter_m = {2 * b['ball_diameter_m']:g} m")
        d0 = b["inner_groove_radius_m"] + b["outer_groove_radius_m"] - b["ball_diameter_m"]
        if b["radial_clearance_m"] >= d0:
            raise _err(f"{where}.radial_clearance_m", b["radial_clearance_m"],
                       f"a number < d0 = ri + ro - Db = {d0:.3g} m")
    for name, ld in r["loads"].items():
        where = f"loads.{name}"
        if ld["bearing"]:
            if ld["bearing"] not in r["bearings"]:
                names = list(r["bearings"])
                raise _err(f"{where}.bearing", ld["bearing"],
                           f"the name of a bearing ({', '.join(names)}){_suggest(ld['bearing'], names)}")
            if ld["shaft"]:
                raise _err(f"{where}.shaft", ld["shaft"], "empty when bearing is given (the bearing's station)")
        else:
            if not ld["shaft"]:
                raise _err(f"{where}.shaft", "", "the name of a shaft (or give bearing)")
            _shaft_length(r, where, ld["shaft"])
            _check_position(r, f"{where}.position_m", ld["position_m"], ld["shaft"])
        if ld["acts_on"] == "housing":
            if ld["kind"] != "static" or not ld["bearing"]:
                raise _err(f"{where}.acts_on", ld["acts_on"],
                           "\"shaft\" unless kind = \"static\" and bearing is given (a force on a bearing's housing)")
            if not r["bearings"][ld["bearing"]]["housing_mass_kg"] > 0:
                raise _err(f"{where}.acts_on", ld["acts_on"],
                           f"\"shaft\": bearings.{ld['bearing']} has no housing (housing_mass_kg = 0)")
        irrelevant = {"static": ("mass_eccentricity_kg_m", "amplitude_n"),
                      "unbalance": ("force_n", "amplitude_n"),
                      "rotating": ("force_n", "mass_eccentricity_kg_m")}[ld["kind"]]
        for key in irrelevant:
            if ld[key] != COMPONENTS["loads"][key].default:
                raise _err(f"{where}.{key}", ld[key], f"its default for kind = {_fmt(ld['kind'])}")
    for name, sn in r["sensors"].items():
        where = f"sensors.{name}"
        if sn["bearing"] not in r["bearings"]:
            names = list(r["bearings"])
            raise _err(f"{where}.bearing", sn["bearing"],
                       f"the name of a bearing ({', '.join(names)}){_suggest(sn['bearing'], names)}")
        if not r["bearings"][sn["bearing"]]["housing_mass_kg"] > 0:
            raise _err(f"{where}.bearing", sn["bearing"], f"a bearing with a housing (bearings.{sn['bearing']}."
                                                          f"housing_mass_kg > 0): a sensor sits on a housing")
        n = len(sn["resonances_hz"])
        for key in ("damping_ratios", "gains"):
            if len(sn[key]) != n:
                raise _err(f"{where}.{key}", list(sn[key]), f"{n} values, one per resonance ({where}.resonances_hz)")
        fs = r["simulation"]["fs_hz"]
        for i, f_hz in enumerate(sn["resonances_hz"]):
            if not f_hz * sn["resonance_scale"] < 0.5 * fs:
                raise _err(f"{where}.resonances_hz", list(sn["resonances_hz"]),
                           f"frequencies x resonance_scale below the output Nyquist frequency {0.5 * fs:g} Hz "
                           f"(simulation.fs_hz; resonance {i} is {f_hz * sn['resonance_scale']:g} Hz)")
        for i, z in enumerate(sn["damping_ratios"]):
            if not 0 < z * sn["damping_scale"] < 1:
                raise _err(f"{where}.damping_ratios", list(sn["damping_ratios"]),
                           f"ratios x damping_scale in (0, 1) (resonance {i}: {z * sn['damping_scale']:g})")
    f = r["fault"]
    names = list(r["bearings"])
    if f["bearing"] == "":
        f["bearing"] = names[0]
    elif f["bearing"] not in r["bearings"]:
        raise _err("fault.bearing", f["bearing"], f"the name of a bearing ({', '.join(names)})"
                                                  f"{_suggest(f['bearing'], names)}")
    b = r["bearings"][f["bearing"]]
    _check_fault_kind(f, b)
    d0 = b["inner_groove_radius_m"] + b["outer_groove_radius_m"] - b["ball_diameter_m"]
    limit = 0.1 * d0
    for key in ("amplitude_m", "axial_amplitude_m"):
        a = f[key]
        if a > limit:
            raise _err(f"fault.{key}", a, f"a number in [0, {limit:.3g}] m (10 % of the bearing clearance "
                                          f"d0 = ri + ro - Db = {d0:.3g} m)")
    s = r["simulation"]
    band = 0.4 * s["fs_hz"]
    if _mode_cutoff(s) < band:
        raise _err("simulation.mode_cutoff_hz", s["mode_cutoff_hz"],
                   f"a number >= 0.4 x simulation.fs_hz = {band:g} Hz (the output band)")
    _check_fault_model(r)
    _check_noise_mode(r)


def _check_fault_model(r: dict) -> None:
    """A fault needs a bearing model that evaluates it.

    The constant-stiffness ("spring") bearings are linearised at the static
    equilibrium: the kernel never evaluates the waviness terms for them, so a
    fault would be a label on a healthy signal (issue #11, item 1).
    """
    kind, model = r["fault"]["type"], r["simulation"]["bearing_model"]
    if kind != "none" and model == "spring":
        raise _err("fault.type", kind, f'"none" with simulation.bearing_model = "{model}" (constant-stiffness '
                                       'bearings do not evaluate waviness); a fault needs '
                                       'simulation.bearing_model = "hertz"')


#: noise keys of the absolute floor (the default mode); noise.snr_db is the other mode
NOISE_DENSITY_KEYS = ("acceleration_density_m_s2_rthz", "displacement_density_m_rthz", "force_density_n_rthz")


def _check_noise_mode(r: dict) -> None:
    """Either absolute noise floors (densities) or ``noise.snr_db``, not both."""
    n = r["noise"]
    if math.isfinite(n["snr_db"]):
        given = [k for k in NOISE_DENSITY_KEYS if n[k] > 0]
        if given:
            raise _err("noise.snr_db", n["snr_db"], f"inf while noise.{given[0]} = {n[given[0]]:g} is set "
                                                    "(one noise mode: absolute densities or snr_db)")


def _steps_per_sample(s: Mapping) -> int:
    return AUTO_STEPS_PER_SAMPLE if s["steps_per_sample"] == "auto" else int(s["steps_per_sample"])


def _mode_cutoff(s: Mapping) -> float:
    return max(10000.0, float(s["fs_hz"])) if s["mode_cutoff_hz"] == "auto" else float(s["mode_cutoff_hz"])


def steps_per_sample(recipe: Recipe) -> int:
    """Internal steps per output sample: ``simulation.steps_per_sample``, or 4 for ``"auto"``
    (the band ``min(0.4 fs, 0.1 fs k)`` then reaches the anti-alias filter's 0.4 fs)."""
    return _steps_per_sample(recipe.section("simulation"))


def mode_cutoff_hz(recipe: Recipe) -> float:
    """Highest natural frequency of the modal basis, Hz: ``simulation.mode_cutoff_hz``, or
    ``max(10 kHz, fs)`` for ``"auto"`` (2.5 times the band)."""
    return _mode_cutoff(recipe.section("simulation"))


def _check_fault_kind(f: dict, b: dict) -> None:
    """A waviness has no spall keys and a spall no waviness keys (their defaults), and a spall fits its bearing."""
    fault_keys = SECTIONS["fault"]
    if f["kind"] == "waviness":
        for key in SPALL_KEYS:
            if f[key] != fault_keys[key].default:
                raise _err(f"fault.{key}", f[key], f"its default {_fmt(fault_keys[key].default)} for "
                                                   f"fault.kind = \"waviness\" (a spall key; set fault.kind = \"spall\")")
        if f["type"] == "ball" and f["order"] % 2:
            # an odd-order ball waviness is a constant-width shape: its two contacts cancel (paper
            # eq. 5; Yhland 1992: balls excite only even orders), the signal is the healthy one
            raise _err("fault.order", f["order"], "an even order for a ball waviness (an odd order is a "
                                                  "constant-width shape and gives the healthy signal)")
        return
    for key in WAVINESS_KEYS:
        if f[key] != fault_keys[key].default:
            raise _err(f"fault.{key}", f[key], f"its default {_fmt(fault_keys[key].default)} for "
                                               f"fault.kind = \"spall\" (a waviness key)")
    if f["type"] == "none":
        return
    if not f["size_m"] > 0:
        raise _err("fault.size_m", f["size_m"], "a length > 0 m for a spall (e.g. 1.8e-4, CWRU's 0.007 in)")
    if not f["depth_m"] > 0:
        raise _err("fault.depth_m", f["depth_m"], "a depth > 0 m for a spall (e.g. 2.79e-4, CWRU's 0.011 in)")
    z, db, dm = b["ball_count"], b["ball_diameter_m"], b["pitch_diameter_m"]
    if f["type"] == "ball":
        if not f["size_m"] < math.pi * db:
            raise _err("fault.size_m", f["size_m"], f"a ball defect shorter than the ball's circumference "
                                                    f"pi Db = {math.pi * db:.4g} m")
        if not f["ball_index"] < z:
            raise _err("fault.ball_index", f["ball_index"], f"an integer in [0, {z - 1}] (the bearing has {z} balls)")
    else:
        cos_a = math.cos(math.radians(b["contact_angle_deg"]))
        race = (dm - db * cos_a) / 2 if f["type"] == "inner" else (dm + db * cos_a) / 2
        if not f["size_m"] < 2 * math.pi * race:
            raise _err("fault.size_m", f["size_m"], f"a defect shorter than the {f['type']} race circumference "
                                                    f"{2 * math.pi * race:.4g} m")


def _shaft_speed_ratios(r: Mapping) -> dict[str, float]:
    """Signed speed of every shaft per unit input speed, through the meshes (f_gear = -f_pinion z1/z2)."""
    ratios: dict[str, float] = {}
    for name, s in r["shafts"].items():
        if s["speed_ratio"] != "auto":
            ratios[name] = float(s["speed_ratio"])
    inp = r["operating"]["input_shaft"]
    ratios.setdefault(inp, 1.0)
    changed = True
    while changed:
        changed = False
        for m in r["meshes"].values():
            z1, z2 = m["teeth"]
            p, g = m["pinion_shaft"], m["gear_shaft"]
            if p in ratios and g not in ratios:
                ratios[g] = -ratios[p] * z1 / z2
                changed = True
            elif g in ratios and p not in ratios:
                ratios[p] = -ratios[g] * z2 / z1
                changed = True
    for name in r["shafts"]:
        if name not in ratios:
            raise _err(f"shafts.{name}.speed_ratio", "auto",
                       "a number: the shaft is not joined to the input shaft by a mesh")
    return ratios


def shaft_speed_ratios(recipe: Recipe) -> dict[str, float]:
    """Signed speed of every shaft per unit ``operating.input_speed_hz``, by name."""
    return _shaft_speed_ratios(recipe.data)


# --------------------------------------------------------------------------- inheritance and loading
def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.key=value`` with the value in TOML syntax.

    A value that is not valid TOML is taken as a string, so
    ``fault.type=inner`` works without quotes.
    """
    key, eq, value = text.partition("=")
    key = key.strip()
    if not eq or not key:
        raise InputError(f"--set {text!r}: expected section.key=value, e.g. --set fault.order=9")
    value = value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


#: the recipes shipped with the package (``recipes/`` of a source checkout links here)
RECIPE_DIR = Path(__file__).resolve().parent / "recipes"


def shipped_recipe(name: str) -> Path | None:
    """Path of a shipped recipe by name (``"paper"``, ``"unity.toml"``), or None."""
    stem = Path(name).name.removesuffix(".toml")
    path = RECIPE_DIR / f"{stem}.toml"
    return path if path.is_file() else None


def _read_toml(path: Path) -> dict:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"recipe error: {str(path)!r}: no such file") from None
    except OSError as exc:
        raise InputError(f"recipe error: {str(path)!r}: cannot read ({exc.strerror})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"recipe error: {path}: invalid TOML: {exc}") from None


def _locate(name: str, source: str | None) -> Path:
    """A recipe named by ``base``/``load_recipe``: a path (relative to ``source``'s folder) or a shipped name."""
    path = Path(name)
    if not path.is_absolute() and source is not None and not path.exists():
        near = Path(source).parent / path
        if near.exists() or near.with_suffix(".toml").exists():
            path = near if near.exists() else near.with_suffix(".toml")
    if not path.exists() and shipped_recipe(name) is not None and Path(name).parent == Path("."):
        path = shipped_recipe(name)
    return path


def _deep_merge(base: dict, top: Mapping) -> dict:
    out = copy.deepcopy(base)
    for k, v in top.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict) and k != "space":
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _with_base(raw: Mapping, source: str | None, chain: tuple) -> dict:
    """``raw`` merged onto its ``base`` recipes (recursively); ``base`` removed."""
    raw = dict(raw)
    base = raw.pop("base", None)
    if base is None:
        return raw
    if not isinstance(base, str) or not base:
        raise _err("base", base, "the name of a shipped recipe or a path to a recipe file")
    path = _locate(base, source)
    if not path.exists():
        shipped = sorted(p.stem for p in RECIPE_DIR.glob("*.toml"))
        raise _err("base", base, f"a shipped recipe ({', '.join(shipped)}) or an existing file"
                                 f"{_suggest(base, shipped)}")
    key = str(path.resolve())
    if key in chain:
        raise _err("base", base, f"a recipe that does not lead back to itself (cycle: "
                                 f"{' -> '.join(Path(c).name for c in chain + (key,))})")
    parent = _with_base(_read_toml(path), str(path), chain + (key,))
    if _has_flat_machine(raw) and not _is_legacy(parent):
        raise _err("base", base, "a base in the same form as the recipe (flat [gear]/[bearing], or components)")
    if _is_legacy(parent) and not _has_flat_machine(raw):
        parent = _convert_legacy(parent)
    return _deep_merge(parent, raw)


def load_recipe(path: str | Path, overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Recipe:
    """Read a TOML recipe, apply overrides and validate it.

    Parameters
    ----------
    path : str or Path
        The TOML file, or the name of a shipped recipe (``paper``, ``unity``,
        ``quick``, ``waviness_sweep``, ``cwru``, ``mfpt``) when no such file exists.
    overrides : mapping or iterable of str, optional
        ``{"fault.order": 9}`` or ``["fault.order=9", ...]`` (TOML value syntax);
        ``bearings.DE.designation``-style keys reach components, ``bearings.*.key``
        every component of a section.

    Returns
    -------
    Recipe
        The resolved recipe (every key present).

    Raises
    ------
    InputError
        Missing or unreadable file, TOML syntax errors, unknown keys, wrong
        types or values out of range (one line naming key, value and what is
        allowed), a missing or cyclic ``base``.
    """
    path = _locate(str(path), None)
    raw = _with_base(_read_toml(path), str(path), (str(path.resolve()),))
    if overrides:
        if _is_legacy(raw):
            raw = _convert_legacy(raw) if not _legacy_overrides(overrides) else raw
        items = overrides.items() if isinstance(overrides, Mapping) else (parse_override(o) for o in overrides)
        for dotted, value in items:
            _set_dotted(raw, dotted, value)
    return recipe_from_dict(raw, source=str(path))


def _legacy_overrides(overrides) -> bool:
    keys = overrides.keys() if isinstance(overrides, Mapping) else (o.partition("=")[0].strip() for o in overrides)
    return any(k.split(".")[0] in ("gear", "bearing") or (k.startswith("shafts.") and k.count(".") == 1)
               for k in keys)
