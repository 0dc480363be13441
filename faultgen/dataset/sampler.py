"""Scenario sampler: the ``[sampling]`` section of a recipe → a list of :class:`Scenario`.

Grammar of ``[sampling.space]`` (README.md, "Recipes"; e.g. recipes/quick.toml); each key is a dotted
recipe key, each value one of:

================================================  ================================================
``[v1, v2, ...]``                                  choices (non-empty list)
``v``                                              a fixed value (shorthand for ``[v]``)
``{min = a, max = b}``                             uniform range (random, lhs)
``{min = a, max = b, log = true}``                 log-uniform range, ``a > 0``
``{min = a, max = b, num = n}``                    ``n`` points ``linspace(a, b, n)`` (``geomspace``
                                                   with ``log = true``); the grid takes all of them,
                                                   random and lhs draw among them (discrete
                                                   operating points, e.g. for a split by speed)
``{none = S, inner = S, outer = S, ball = S}``     per fault type: ``S`` is any of the above; a
                                                   fault type left out keeps the recipe's value
================================================  ================================================

Methods (``sampling.method``):

``grid``
    The full product of the choices (ranges need ``num``), fault type outermost,
    the other keys in sorted order, the last one varying fastest.
    ``sampling.scenarios`` is ignored.
``random``
    ``sampling.scenarios`` independent draws: each scenario draws one uniform
    number per key from its own generator, so scenario ``i`` does not depend on
    how many scenarios are drawn.
``lhs``
    A Latin hypercube of ``sampling.scenarios`` points
    (:class:`scipy.stats.qmc.LatinHypercube`'s, by :func:`latin_hypercube`), one dimension per key: every
    key's choices are taken (nearly) equally often, e.g. exactly
    ``scenarios / 4`` of each of four fault types when that divides.

A uniform number ``u`` in [0, 1) becomes a value as follows: choices and
``num`` points take the element ``floor(u n)``; a float range
``min + u (max - min)`` (log: in ``log`` space); an integer key
(``fault.order``) takes the integers ``ceil(min) .. floor(max)`` equally often
(log: the log-uniform draw, rounded).

Conventions
-----------
* For ``fault.type = "none"`` every other ``fault.*`` key is irrelevant (the
  bearing is healthy): it is not applied, its parameter column is null and its
  label is the one of :func:`faultgen.simulation.scenario_labels` (order 0,
  amplitude 0, bearing ``"none"``). The grid does not multiply healthy
  scenarios by such keys.
* The waviness phase ``fault.phase_rad`` of a faulty waviness scenario (not of a
  spall) is drawn uniform in [0, 2 pi) unless the space sets it (e.g. ``"fault.phase_rad" = 0.0``);
  likewise ``fault.axial_phase_rad`` when the race has an axial waviness
  amplitude.
* Scenario ``i`` gets its own seed from
  ``numpy.random.SeedSequence(sampling.seed, spawn_key=(0, i, 1))`` (63 bits),
  which becomes ``simulation.seed`` of the scenario (noise, random ball
  phases); its draws use ``spawn_key=(0, i, 0)``, the Latin hypercube
  ``spawn_key=(1,)``. Nothing depends on the number or order of workers.
"""
from __future__ import annotations

import copy
import difflib
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..errors import InputError

__all__ = ["Scenario", "sample_scenarios", "plan_scenarios", "iter_plan", "scenario_recipe", "validate_space",
           "param_column", "param_key", "FAULT_TYPES", "MAX_SCENARIOS"]

FAULT_TYPES = ("none", "inner", "outer", "ball")
RANGE_KEYS = ("min", "max", "num", "log")
#: refuse plans larger than this (a typo in a grid, not a dataset)
MAX_SCENARIOS = 1_000_000
_NUMERIC_KINDS = ("float", "int", "float_or_str")
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Scenario:
    """One scenario of a dataset.

    Attributes
    ----------
    scenario_id : int
        Index in the plan, 0 .. n-1.
    seed : int
        Its seed (63 bits), also in ``overrides["simulation.seed"]``.
    overrides : dict
        Dotted recipe keys to apply to the dataset recipe (``Recipe.with_overrides``).
    params : dict
        The sampled keys (space keys and drawn phases) and their values; ``None``
        where a key is irrelevant (``fault.*`` of a healthy scenario).
    """

    scenario_id: int
    seed: int
    overrides: Mapping[str, Any]
    params: Mapping[str, Any]


def param_column(dotted: str) -> str:
    """Column name of a sampled parameter: ``fault.phase_rad`` → ``param__fault__phase_rad``."""
    return "param__" + dotted.replace(".", "__")


def param_key(column: str) -> str:
    """The recipe key of a parameter column, :func:`param_column` inverted."""
    return column.removeprefix("param__").replace("__", ".")


# --------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class _Choices:
    values: tuple


@dataclass(frozen=True)
class _Range:
    lo: float
    hi: float
    log: bool
    num: int | None
    integer: bool

    def points(self) -> tuple:
        if self.num is None:
            raise AssertionError("a continuous range has no points")
        if self.log:
            pts = np.geomspace(self.lo, self.hi, self.num)
        else:
            pts = np.linspace(self.lo, self.hi, self.num)
        if self.integer:
            return tuple(dict.fromkeys(int(round(p)) for p in pts))
        return tuple(float(p) for p in pts)

    def at(self, u: float):
        if self.num is not None:
            pts = self.points()
            return pts[min(int(u * len(pts)), len(pts) - 1)]
        if self.integer and not self.log:
            lo, hi = math.ceil(self.lo), math.floor(self.hi)
            return int(lo + min(int(u * (hi - lo + 1)), hi - lo))
        if self.log:
            x = math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        else:
            x = self.lo + u * (self.hi - self.lo)
        if self.integer:
            return int(min(max(round(x), math.ceil(self.lo)), math.floor(self.hi)))
        return float(min(max(x, self.lo), self.hi))


@dataclass(frozen=True)
class _Dependent:
    by_type: Mapping[str, Any]  # fault type → _Choices | _Range


def _fmt(value) -> str:
    try:
        return json.dumps(value, default=str)
    except (TypeError, ValueError):
        return repr(value)


def _space_err(key: str, value, allowed: str) -> InputError:
    return InputError(f"sampling error: sampling.space.\"{key}\" = {_fmt(value)}: allowed {allowed}")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _dotted_keys(resolved: Mapping) -> list[str]:
    """Every key a scenario can set: the fixed sections and the keys of the recipe's components."""
    from ..recipe import COMPONENTS, SECTIONS

    keys = [f"{s}.{k}" for s, spec in SECTIONS.items() if s != "sampling" for k in spec]
    for section, spec in COMPONENTS.items():
        for name in resolved[section]:
            keys += [f"{section}.{name}.{k}" for k in spec]
    return keys


def _key_spec(dotted: str):
    from ..recipe import key_spec

    return key_spec(dotted)


def _parse_leaf(key: str, value, integer: bool, numeric: bool, where: str = ""):
    """A choice list, a scalar or a range table → _Choices | _Range (types checked later)."""
    label = key + where
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            raise _space_err(label, value, "a non-empty list of choices")
        return _Choices(tuple(value))
    if isinstance(value, Mapping):
        extra = [k for k in value if k not in RANGE_KEYS]
        if extra:
            close = difflib.get_close_matches(extra[0], RANGE_KEYS, n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _space_err(label, value, f"a range {{min, max, num, log}}; unknown key {extra[0]!r}{hint}")
        if not numeric:
            raise _space_err(label, value, f"a list of choices ({key} is not a number)")
        if "min" not in value or "max" not in value:
            raise _space_err(label, value, "a range with both min and max, e.g. {min = 15.0, max = 35.0}")
        lo, hi = value["min"], value["max"]
        if not (_is_number(lo) and _is_number(hi) and math.isfinite(lo) and math.isfinite(hi)):
            raise _space_err(label, value, "a range whose min and max are finite numbers")
        if lo > hi:
            raise _space_err(label, value, "a range with min <= max")
        log = value.get("log", False)
        if not isinstance(log, bool):
            raise _space_err(label, value, "log = true or false")
        if log and lo <= 0:
            raise _space_err(label, value, "a log range with min > 0")
        num = value.get("num")
        if num is not None and (isinstance(num, bool) or not isinstance(num, int) or num < 1):
            raise _space_err(label, value, "num = an integer >= 1 (number of points)")
        if integer and math.ceil(lo) > math.floor(hi):
            raise _space_err(label, value, f"a range that holds an integer ({key} is an integer)")
        return _Range(float(lo), float(hi), log, num, integer)
    return _Choices((value,))


def _parse_spec(key: str, value):
    spec = _key_spec(key)
    integer = spec.kind == "int"
    numeric = spec.kind in _NUMERIC_KINDS
    if isinstance(value, Mapping) and value and all(k in FAULT_TYPES for k in value):
        if key == "fault.type":
            raise _space_err(key, value, "a list of fault types (fault.type cannot depend on itself)")
        return _Dependent({t: _parse_leaf(key, v, integer, numeric, where=f".{t}") for t, v in value.items()})
    if isinstance(value, Mapping) and any(k in FAULT_TYPES for k in value):
        bad = [k for k in value if k not in FAULT_TYPES]
        close = difflib.get_close_matches(bad[0], FAULT_TYPES, n=1, cutoff=0.5)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise _space_err(key, value, f"a table keyed by fault types {', '.join(FAULT_TYPES)}; "
                                     f"{bad[0]!r} is not a fault type{hint}")
    if isinstance(value, Mapping) and value and not any(k in RANGE_KEYS for k in value):
        bad = next(iter(value))
        close = difflib.get_close_matches(bad, FAULT_TYPES + RANGE_KEYS, n=1, cutoff=0.7)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise _space_err(key, value, f"a range {{min, max, num, log}} or a table keyed by fault types "
                                     f"{', '.join(FAULT_TYPES)}; {bad!r} is neither{hint}")
    return _parse_leaf(key, value, integer, numeric)


def _leaves(spec):
    if isinstance(spec, _Dependent):
        return [(f".{t}", s) for t, s in spec.by_type.items()]
    return [("", spec)]


def _companions(specs: dict, key: str):
    """For ``fault.type``: per fault type, the first value the space gives each other ``fault.*`` key
    for that type (so that a type is checked with its own keys); nothing for other keys."""
    if key != "fault.type":
        return None

    def of(fault_type):
        out = {}
        for k, spec in specs.items():
            if not k.startswith("fault.") or k == "fault.type":
                continue
            leaf = _leaf_for(spec, fault_type)
            if isinstance(leaf, _Choices) and leaf.values:
                out[k] = leaf.values[0]
            elif isinstance(leaf, _Range):
                out[k] = leaf.points()[0] if leaf.num is not None else (
                    math.ceil(leaf.lo) if leaf.integer else leaf.lo)
        return out
    return of


def _check_values(base, key: str, where: str, leaf, companions=None) -> None:
    """Apply each choice (a range's ends, or its points) to the base recipe: the recipe's own key checks."""
    if isinstance(leaf, _Choices):
        values = leaf.values
    elif leaf.num is not None:
        values = leaf.points()
    elif leaf.integer:
        values = (math.ceil(leaf.lo), math.floor(leaf.hi))
    else:
        values = (leaf.lo, leaf.hi)
    seen = set()
    for v in values:
        tag = _fmt(v)
        if tag in seen:
            continue
        seen.add(tag)
        try:
            base.with_overrides({**(companions(v) if companions is not None else {}), key: v})
        except InputError as exc:
            msg = str(exc).splitlines()[0].removeprefix("recipe error: ")
            raise InputError(f"sampling error: sampling.space.\"{key}{where}\": {msg}") from None


def _base_recipe(resolved: Mapping) -> Any:
    """The recipe without its sampling space (what every scenario starts from)."""
    from ..recipe import Recipe, recipe_from_dict

    if isinstance(resolved, Recipe):
        if not resolved["sampling.space"]:
            return resolved
        return resolved.with_overrides({"sampling.space": {}})
    raw = copy.deepcopy({s: dict(v) for s, v in resolved.items()})
    raw["sampling"]["space"] = {}
    return recipe_from_dict(raw)


def _parse_space(resolved: Mapping) -> tuple[Any, dict]:
    """Check the whole ``[sampling]`` section; return (base recipe, {key: spec}) in dimension order."""
    sampling = resolved["sampling"]
    space = sampling["space"]
    method = sampling["method"]
    if not isinstance(space, Mapping):
        raise InputError(f"sampling error: sampling.space = {_fmt(space)}: allowed a table of recipe keys")
    known = _dotted_keys(resolved)
    for key in space:
        if key.startswith("sampling."):
            raise _space_err(key, space[key], "recipe keys of the scenarios; the [sampling] section "
                                              "cannot be sampled")
        if key.startswith("output."):
            raise _space_err(key, space[key], "recipe keys of the scenarios; the [output] section says what "
                                              "the whole dataset stores and cannot be sampled")
        if key == "simulation.seed":
            raise _space_err(key, space[key], "no value: simulation.seed of each scenario is derived "
                                              "from sampling.seed and the scenario index")
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InputError(f"sampling error: sampling.space.\"{key}\": unknown recipe key{hint}; "
                             f"allowed dotted recipe keys such as \"fault.order\"")
    if method in ("random", "lhs") and sampling["scenarios"] < 1:
        raise InputError(f"sampling error: sampling.scenarios = {sampling['scenarios']}: allowed an integer "
                         f">= 1 for method = \"{method}\" (grid takes the full product)")
    base = _base_recipe(resolved)
    specs = {}
    order = (["fault.type"] if "fault.type" in space else []) + sorted(k for k in space if k != "fault.type")
    for key in order:
        spec = _parse_spec(key, space[key])
        for where, leaf in _leaves(spec):
            if method == "grid" and isinstance(leaf, _Range) and leaf.num is None:
                raise _space_err(key + where, space[key] if not where else space[key][where[1:]],
                                 "in a grid a range with num = N points, e.g. {min = 15.0, max = 35.0, num = 5}")
        specs[key] = spec
    for key in order:
        for where, leaf in _leaves(specs[key]):
            # a fault type is checked with the values the space gives its own fault keys (a ball
            # waviness needs an even order: checked with the ball's orders, not the base's)
            _check_values(base, key, where, leaf, _companions(specs, key))
    if "fault.type" in specs:
        types = set(specs["fault.type"].values)
    else:
        types = {base["fault.type"]}
    for key, spec in specs.items():
        if isinstance(spec, _Dependent) and not (set(spec.by_type) & types):
            raise _space_err(key, space[key], f"a table keyed by fault types that the scenarios take "
                                              f"({', '.join(sorted(types))})")
    if method == "grid":
        n = _grid_size(base, specs)
        if n > MAX_SCENARIOS:
            raise InputError(f"sampling error: the grid has {n} scenarios: allowed at most {MAX_SCENARIOS}")
    elif sampling["scenarios"] > MAX_SCENARIOS:
        raise InputError(f"sampling error: sampling.scenarios = {sampling['scenarios']}: allowed at most "
                         f"{MAX_SCENARIOS}")
    return base, specs


def validate_space(resolved: Mapping) -> None:
    """Check ``[sampling]`` of a resolved recipe dict (called by :func:`faultgen.recipe.recipe_from_dict`).

    Raises
    ------
    InputError
        One line naming the key, the value and what is allowed: unknown keys
        (with the closest suggested), values of the wrong type or range for the
        key (the recipe's own checks), empty choice lists, ``min > max``, log
        ranges with ``min <= 0``, ranges without ``num`` in a grid, tables keyed
        by something that is not a fault type, ``scenarios = 0`` for random and
        lhs.
    """
    _parse_space(resolved)


# --------------------------------------------------------------------------- drawing
def _irrelevant(key: str, fault_type: str) -> bool:
    return fault_type == "none" and key.startswith("fault.") and key != "fault.type"


def _leaf_for(spec, fault_type: str):
    if isinstance(spec, _Dependent):
        return spec.by_type.get(fault_type)
    return spec


def _leaf_values(leaf) -> tuple:
    return leaf.values if isinstance(leaf, _Choices) else leaf.points()


def _leaf_at(leaf, u: float):
    if isinstance(leaf, _Choices):
        return leaf.values[min(int(u * len(leaf.values)), len(leaf.values) - 1)]
    return leaf.at(u)


_UNSET = object()


def _grid_rows(base, specs: dict):
    types = specs["fault.type"].values if "fault.type" in specs else (base["fault.type"],)
    others = [k for k in specs if k != "fault.type"]
    for ft in types:
        axes = []
        for key in others:
            leaf = _leaf_for(specs[key], ft)
            if leaf is None or _irrelevant(key, ft):
                axes.append((_UNSET,))
            else:
                axes.append(_leaf_values(leaf))
        for combo in itertools.product(*axes):
            row = {"fault.type": ft} if "fault.type" in specs else {}
            row.update({k: v for k, v in zip(others, combo)})
            yield ft, row


def _grid_size(base, specs: dict) -> int:
    types = specs["fault.type"].values if "fault.type" in specs else (base["fault.type"],)
    total = 0
    for ft in types:
        n = 1
        for key in specs:
            if key == "fault.type":
                continue
            leaf = _leaf_for(specs[key], ft)
            if leaf is not None and not _irrelevant(key, ft):
                n *= len(_leaf_values(leaf))
        total += n
    return total


def _row_from_unit(base, specs: dict, u: np.ndarray):
    keys = list(specs)
    row = {}
    ft = base["fault.type"]
    if "fault.type" in specs:
        ft = _leaf_at(specs["fault.type"], float(u[0]))
        row["fault.type"] = ft
    for j, key in enumerate(keys):
        if key == "fault.type":
            continue
        leaf = _leaf_for(specs[key], ft)
        row[key] = _UNSET if leaf is None or _irrelevant(key, ft) else _leaf_at(leaf, float(u[j]))
    return ft, row


def _scenario_seed(sampling_seed: int, index: int) -> int:
    state = np.random.SeedSequence(sampling_seed, spawn_key=(0, index, 1)).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def _draw_rng(sampling_seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(sampling_seed, spawn_key=(0, index, 0)))


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def _finish(base, specs: dict, index: int, ft: str, row: dict, rng: np.random.Generator, seed: int) -> Scenario:
    params = {k: (None if v is _UNSET else _plain(v)) for k, v in row.items()}
    overrides = {k: v for k, v in params.items() if v is not None}
    # waviness phases, drawn per scenario unless the space sets them
    phase = rng.uniform(0.0, _TWO_PI)
    axial_phase = rng.uniform(0.0, _TWO_PI)
    spall = overrides.get("fault.kind", base["fault.kind"]) == "spall"  # a spall has no waviness phase
    if ft != "none" and not spall:
        if "fault.phase_rad" not in specs:
            params["fault.phase_rad"] = overrides["fault.phase_rad"] = float(phase)
        axial = overrides.get("fault.axial_amplitude_m", base["fault.axial_amplitude_m"])
        if ft in ("inner", "outer") and axial > 0 and "fault.axial_phase_rad" not in specs:
            params["fault.axial_phase_rad"] = overrides["fault.axial_phase_rad"] = float(axial_phase)
    elif "fault.phase_rad" not in specs:
        params["fault.phase_rad"] = None
    overrides["simulation.seed"] = seed
    return Scenario(scenario_id=index, seed=seed, overrides=overrides, params=params)


def latin_hypercube(seed: np.random.SeedSequence, d: int, n: int) -> np.ndarray:
    """A Latin hypercube of ``n`` points in ``[0, 1)^d``: what
    ``scipy.stats.qmc.LatinHypercube(d=d, rng=numpy.random.default_rng(seed)).random(n)``
    gives (scipy 1.17: scrambled, strength 1, no optimisation), without importing
    ``scipy.stats`` (0.3-0.6 s of the generating process's start, before any chunk is handed
    out; tested equal, bit for bit).

    scipy's engine draws from a child of the generator it is given (``seed.spawn(1)[0]``): the
    offsets within the cells first (``uniform``, ``(n, d)``), then one shuffle of ``1 .. n`` per
    dimension; point ``i`` of dimension ``j`` is ``(perm_j[i] - offset[i, j]) / n``.

    Parameters
    ----------
    seed : numpy.random.SeedSequence
        The hypercube's seed sequence (it is not changed: its child is made anew).
    d, n : int
        Dimensions and points.

    Returns
    -------
    ndarray (n, d)
    """
    child = np.random.SeedSequence(seed.entropy, spawn_key=tuple(seed.spawn_key) + (seed.n_children_spawned,),
                                   pool_size=seed.pool_size)
    rng = np.random.Generator(np.random.PCG64(child))
    offsets = rng.uniform(size=(n, d))
    perms = np.tile(np.arange(1, n + 1), (d, 1))
    for j in range(d):
        rng.shuffle(perms[j, :])
    return (perms.T - offsets) / n


def sample_scenarios(recipe) -> list[Scenario]:
    """The scenarios of a dataset recipe (module docstring: grammar, methods, seeds).

    Parameters
    ----------
    recipe : Recipe
        A validated recipe with a ``[sampling]`` section. An empty space gives
        one scenario (grid) or ``sampling.scenarios`` replicates that differ in
        seed and waviness phase (random, lhs).

    Returns
    -------
    list of Scenario
        In plan order, ``scenario_id`` = 0 .. n-1.

    Raises
    ------
    InputError
        A bad space (see :func:`validate_space`), or a scenario whose
        combination of values the recipe refuses (the message names the
        scenario and its values).
    """
    resolved = recipe.to_dict()
    base, specs = _parse_space(resolved)
    sampling = resolved["sampling"]
    method, seed = sampling["method"], sampling["seed"]
    scenarios = []
    if method == "grid":
        for i, (ft, row) in enumerate(_grid_rows(base, specs)):
            scenarios.append(_finish(base, specs, i, ft, row, _draw_rng(seed, i), _scenario_seed(seed, i)))
    else:
        n = sampling["scenarios"]
        d = len(specs)
        if method == "lhs" and d > 0:
            unit = latin_hypercube(np.random.SeedSequence(seed, spawn_key=(1,)), d, n)
        else:
            unit = None
        for i in range(n):
            rng = _draw_rng(seed, i)
            u = rng.random(d) if unit is None else unit[i]
            ft, row = _row_from_unit(base, specs, u)
            scenarios.append(_finish(base, specs, i, ft, row, rng, _scenario_seed(seed, i)))
    return scenarios


def iter_plan(recipe):
    """:func:`plan_scenarios` as a generator: ``(base, iterator of (Scenario, Recipe))``, so that a
    caller can keep what it needs of each recipe and drop the recipe (the scenarios are drawn
    first, as a whole: the sampling design does not change)."""
    base = _base_recipe(recipe.to_dict())
    scenarios = sample_scenarios(recipe)
    return base, ((s, scenario_recipe(base, s)) for s in scenarios)


def plan_scenarios(recipe):
    """The scenarios of :func:`sample_scenarios` with the recipe of each.

    Returns
    -------
    base : Recipe
        The dataset recipe without its sampling space.
    pairs : list of (Scenario, Recipe)
        Each scenario and its validated recipe (``base.with_overrides(scenario.overrides)``).
    """
    base, pairs = iter_plan(recipe)
    return base, list(pairs)


def scenario_recipe(base, scenario: Scenario):
    """The validated recipe of one scenario (InputError names the scenario and its values)."""
    try:
        return base.with_overrides(scenario.overrides)
    except InputError as exc:
        msg = str(exc).splitlines()[0].removeprefix("recipe error: ")
        shown = {k: v for k, v in scenario.params.items() if v is not None}
        raise InputError(f"sampling error: scenario {scenario.scenario_id} {_fmt(shown)}: {msg}") from None
