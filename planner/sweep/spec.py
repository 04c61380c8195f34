"""A sweep as a declarative grid: the spec, its runs and their keys.

A spec is a TOML file or a dict of the same shape::

    controller = "planner"        # or reynolds, olfati-saber, cbf-qp, or a list of them
    [base]                        # FlockConfig fields shared by every run
    n = 8
    duration = 1.0
    [grid]                        # each key a list; the sweep is their product
    alpha = [1.0, 10.0]
    seed = [0, 1]

Optional top-level keys: ``name`` and ``description`` (text, carried into the report), and
``[scenario.NAME]`` tables: named bundles of FlockConfig fields laid over ``base``, one more
axis of the product (the column ``scenario``), for settings that are not one field::

    [scenario.default]
    [scenario.squeeze]
    D = 0.6

``controller`` may also be a key of ``[grid]``. Field names are checked against
:class:`planner.FlockConfig` when the spec is read; the values are checked by FlockConfig
itself inside each run, so an invalid combination (``k >= n``) is a failed run with its
traceback, not a failed sweep.

Each run's key is the SHA-256 of the canonical JSON (sorted keys, no spaces) of its
configuration, its controller and the library version: the same run under the same
library has the same key on every machine. The configuration is the whole
``FlockConfig(**fields).to_dict()`` (defaults filled in, numbers converted as FlockConfig
converts them), so ``alpha = 10`` and an omitted ``alpha`` are the same run; a combination
FlockConfig rejects is keyed by its fields as given.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import os
import pathlib
import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["SPEC_KEYS", "SweepSpec", "Run", "load_spec", "run_key", "config_fields"]

#: Top-level keys a spec may have.
SPEC_KEYS: tuple[str, ...] = ("name", "description", "controller", "base", "scenario",
                               "grid")


def config_fields() -> tuple[str, ...]:
    """Names of the :class:`planner.FlockConfig` fields a spec may set (all but ``initial``)."""
    from planner.flock.config import FlockConfig

    return tuple(f.name for f in dataclasses.fields(FlockConfig) if f.name != "initial")


def _controllers() -> tuple[str, ...]:
    from planner.cli import CONTROLLERS

    return CONTROLLERS


def _check_field(where: str, name: str) -> None:
    allowed = config_fields()
    if name == "initial":
        raise ValueError(f"{where} field 'initial' cannot be swept (an initial state is an "
                         f"array pair); allowed fields: {', '.join(allowed)}")
    if name not in allowed:
        raise ValueError(f"{where} has unknown FlockConfig field {name!r}; allowed fields: "
                         f"{', '.join(allowed)}")


def _scalar(where: str, value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise ValueError(f"{where} must be a number, a boolean or a string, got {value!r}")


def _check_controller(where: str, name: Any) -> str:
    if not isinstance(name, str) or name not in _controllers():
        raise ValueError(f"{where} must be one of {', '.join(_controllers())}, got {name!r}")
    return name


def run_key(config: Mapping[str, Any], controller: str, version: str | None = None) -> str:
    """The key of one run: hex SHA-256 of the canonical JSON of config, controller, version.

    Parameters
    ----------
    config : mapping
        FlockConfig fields (JSON-serialisable values).
    controller : str
    version : str, optional
        Library version; default the installed ``cdflock`` version.
    """
    if version is None:
        from planner.cli import package_version

        version = package_version()
    doc = {"config": dict(config), "controller": str(controller), "version": str(version)}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclasses.dataclass(frozen=True, slots=True)
class Run:
    """One run of a sweep.

    Attributes
    ----------
    key : str
        :func:`run_key` of the run.
    controller : str
    config : dict
        FlockConfig keyword arguments (base fields with the grid point over them).
    point : dict
        The grid point alone (``controller`` and ``scenario`` included), in grid order.
    """

    key: str
    controller: str
    config: dict
    point: dict


@dataclasses.dataclass(frozen=True, slots=True)
class SweepSpec:
    """A validated sweep: base fields, grid axes and controllers.

    Attributes
    ----------
    base : dict
        FlockConfig fields shared by every run.
    grid : dict of str to tuple
        Swept FlockConfig fields, in spec order; the sweep is their product.
    controllers : tuple of str
    scenarios : dict of str to dict
        Named field bundles laid over ``base`` (empty: no scenario axis).
    name, description : str
    """

    base: dict
    grid: dict
    controllers: tuple[str, ...]
    scenarios: dict = dataclasses.field(default_factory=dict)
    name: str = "sweep"
    description: str = ""

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepSpec:
        """Validate a spec given as a dict (the TOML file's shape).

        Raises
        ------
        ValueError
            An unknown top-level key or FlockConfig field (the message names it and lists
            the allowed ones), a grid value that is not a non-empty list, a field both in
            ``base`` and ``grid``, an unknown controller.
        TypeError
            When ``data`` is not a mapping.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"spec must be a mapping, got {type(data).__name__}")
        unknown = [k for k in data if k not in SPEC_KEYS]
        if unknown:
            raise ValueError(f"spec has unknown key {unknown[0]!r}; allowed keys: "
                             f"{', '.join(SPEC_KEYS)}")
        base_in = data.get("base", {})
        grid_in = data.get("grid", {})
        for where, table in (("base", base_in), ("grid", grid_in)):
            if not isinstance(table, Mapping):
                raise ValueError(f"spec {where!r} must be a table, got {table!r}")
        base = {}
        for name, value in base_in.items():
            _check_field("spec base", name)
            base[name] = _scalar(f"base.{name}", value)
        grid: dict[str, tuple] = {}
        controllers: Any = data.get("controller", "planner")
        for name, values in grid_in.items():
            if isinstance(values, str | bytes) or not isinstance(values, Sequence) \
                    or not values:
                raise ValueError(f"grid.{name} must be a non-empty list, got {values!r}")
            if name == "controller":
                if "controller" in data:
                    raise ValueError("controller is given both at the top and in grid; "
                                     "give it once")
                controllers = list(values)
                continue
            _check_field("spec grid", name)
            if name in base:
                raise ValueError(f"field {name!r} is both in base and in grid; give it once")
            grid[name] = tuple(_scalar(f"grid.{name}[{q}]", v) for q, v in enumerate(values))
            if len(set(map(repr, grid[name]))) != len(grid[name]):
                raise ValueError(f"grid.{name} repeats a value: {list(values)!r}")
        if isinstance(controllers, str):
            controllers = [controllers]
        if not isinstance(controllers, Sequence) or not controllers:
            raise ValueError(f"controller must be a name or a non-empty list of names, got "
                             f"{controllers!r}")
        controllers = tuple(_check_controller("controller", c) for c in controllers)
        if len(set(controllers)) != len(controllers):
            raise ValueError(f"controller repeats a name: {list(controllers)!r}")
        scenarios_in = data.get("scenario", {})
        if not isinstance(scenarios_in, Mapping):
            raise ValueError(f"spec 'scenario' must be a table of tables, got {scenarios_in!r}")
        scenarios = {}
        for label, fields in scenarios_in.items():
            if not isinstance(fields, Mapping):
                raise ValueError(f"scenario.{label} must be a table, got {fields!r}")
            scenarios[str(label)] = {}
            for field, value in fields.items():
                _check_field(f"spec scenario.{label}", field)
                if field in grid:
                    raise ValueError(f"field {field!r} is both in scenario.{label} and in "
                                     "grid; give it once")
                scenarios[str(label)][field] = _scalar(f"scenario.{label}.{field}", value)
        name = data.get("name", "sweep")
        description = data.get("description", "")
        for key, text in (("name", name), ("description", description)):
            if not isinstance(text, str):
                raise ValueError(f"spec {key} must be text, got {text!r}")
        return cls(base=base, grid=grid, controllers=controllers, scenarios=scenarios, name=name,
                   description=description)

    @property
    def fields(self) -> tuple[str, ...]:
        """The grid's columns: ``controller``, ``scenario`` (when there are scenarios), then
        the swept fields in spec order."""
        return ("controller", *(("scenario",) if self.scenarios else ()), *self.grid)

    def __len__(self) -> int:
        count = len(self.controllers) * max(1, len(self.scenarios))
        for values in self.grid.values():
            count *= len(values)
        return count

    def runs(self, version: str | None = None) -> list[Run]:
        """Every run of the sweep: controllers outermost, then scenarios, then the grid in
        spec order."""
        out = []
        names = list(self.grid)
        scenarios = self.scenarios.items() if self.scenarios else [(None, {})]
        for controller in self.controllers:
            for label, fields in scenarios:
                for values in itertools.product(*(self.grid[n] for n in names)):
                    point = dict(zip(names, values, strict=True))
                    config = {**self.base, **fields, **point}
                    head = {"controller": controller}
                    if label is not None:
                        head["scenario"] = label
                    out.append(Run(key=run_key(_resolved(config), controller, version),
                                   controller=controller, config=config,
                                   point={**head, **point}))
        return out


def _resolved(fields: dict) -> dict:
    """Every FlockConfig field of the run (defaults included), or ``fields`` as given when
    FlockConfig rejects them (the run will fail with that error)."""
    from planner.flock.config import FlockConfig

    try:
        return FlockConfig(**fields).to_dict()
    except (TypeError, ValueError):
        return dict(fields)


def load_spec(spec: str | os.PathLike[str] | Mapping[str, Any] | SweepSpec) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML file path, a dict, or a spec (returned as is).

    Raises
    ------
    ValueError
        A missing or unreadable file (the message names it) or an invalid spec.
    """
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        return SweepSpec.from_dict(spec)
    path = pathlib.Path(spec)
    if not path.is_file():
        raise ValueError(f"spec file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"spec file {str(path)!r} is not valid TOML: {exc}") from exc
    data.setdefault("name", path.stem)
    return SweepSpec.from_dict(data)
