"""Campaign files: a base scenario and a grid of runs, validated and expanded.

A campaign file is TOML (the format and every key: ``docs/campaigns.md``)::

    name = "quick"

    [base]                      # a scenario as in a scenario file: a preset plus overrides,
    preset = "yang2004"         # or file = "../scenarios/x.toml" (relative to this file)
    [base.solver]
    duration_s = 11.0

    [grid]                      # every combination of these is one run
    seeds = [1, 2]              # or {first = 1, count = 50}
    speed_kmh = [9.0, 18.0]     # test_car.speed_mps = speed / 3.6
    wind_mps = [20.0]           # wind.mean_speed_mps
    passes = [1]                # test_car.passes
    [grid.damage.intact]        # named cases: stay sets lost, and a seed offset
    [grid.damage."stay 27"]
    lost_cables = [27]
    seed_offset = 1000
    [grid.estimator.default]    # named estimator settings (EstimatorConfig fields, for every
    segment_s = 4.0             # channel, or in a [lateral] / [vertical] sub-table)

    [score]
    channels = ["vertical"]     # lateral, vertical
    methods = ["estimator", "paper"]
    hit_fraction = 0.03

    [change]                    # optional: each damage case against the reference case
    reference = "intact"
    window_fraction = 0.2

Every grid point's scenario and estimator settings are built (and so validated) when the file
is loaded, so a bad key or value fails at once, naming the file and the key. A run's identity
is its :attr:`RunSpec.key`, a text made of the grid point's values only (``seed=3
speed_kmh=72 damage=intact``; a float as the shortest text that reads back as the same float),
so it is the same in every process and every session, and two values give two keys.

A grid too large to hold is refused before it is expanded: :data:`BYTES_PER_RUN` times the
runs against the memory available (:func:`sim_core.vbi.budget.available_bytes`), as
``vbi simulate`` refuses a run that does not fit.

:attr:`Campaign.fingerprint` is the resolved campaign (the base scenario with every value,
each grid axis, damage case and estimator setting as built, what is scored, the change
detection, the runs' count and keys' digest): what a resumed output directory must match.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim_core import scenario as scenario_module
from sim_core.campaign.errors import CampaignError
from sim_core.campaign.scoring import CAR_MODELS, METHODS, SPECS
from sim_core.config import from_mapping, read_document
from sim_core.errors import ConfigError
from sim_core.identify import plugin
from sim_core.identify.plugin import DEFAULT_TIMEOUT_S
from sim_core.identify.tracker import EstimatorConfig, breaks_inside
from sim_core.scenario import SEED_MAX, Scenario

TOP_KEYS = ("name", "description", "base", "grid", "score", "change")
#: Grid axes in the order they appear in a run key (the seed comes first).
AXES = ("speed_kmh", "wind_mps", "passes", "damage", "estimator")
GRID_KEYS = ("seeds", *AXES)
SCORE_KEYS = (
    "channels",
    "methods",
    "hit_fraction",
    "pass_counts",
    "car_models",
    "method_settings",
    "timeout_s",
)
CHANGE_KEYS = ("reference", "window_fraction")
DAMAGE_KEYS = ("lost_cables", "seed_offset")
#: Memory one run holds in the ``vbi campaign`` process and on a Dask scheduler, bytes,
#: measured here: its :class:`RunSpec` and scenario, 0.7 kB (``tracemalloc``, a 40,000-run
#: KPH grid); its row, 5.6 kB (the tiny Yang campaign's, one channel and two methods; more
#: with more); its task and future, 12 kB (resident memory of a client, scheduler and worker
#: in one process, 20,000 finished futures held). Rounded up: enough to refuse a grid that
#: misses by orders of magnitude (``seeds = {first = 0, count = 10000000}``) before it is
#: expanded.
BYTES_PER_RUN = 20_000


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: its grid point, its scenario and what to score.

    Attributes:
        key: the run's identity, from its grid point (``seed=1 speed_kmh=72 ...``).
        cell: the key without the seed: the runs of one cell are summarised together.
        point: the grid point, axis -> value (``seed`` and the axes the grid names).
        scenario: the run's scenario (seed = grid seed + the damage case's offset).
        estimator: channel -> the estimator settings of the run (``EstimatorConfig``).
        channels, methods: what is scored (methods a channel does not have are skipped).
        hit_fraction: relative error under which a mode counts as found.
        keep_spectra: keep each pass's averaged spectrum (a ``[change]`` campaign).
        pass_counts: score the peaks after each of these pass counts too (``by_passes``).
        car_models: the estimator's car models for ``pass_counts`` (exact, perturbed).
        method_settings: a plug-in method's settings, by its name.
        timeout_s: wall-time limit of each plug-in (not built in) over the run, s.
    """

    key: str
    cell: str
    point: dict[str, Any]
    scenario: Scenario
    estimator: dict[str, EstimatorConfig]
    channels: tuple[str, ...]
    methods: tuple[str, ...]
    hit_fraction: float
    keep_spectra: bool = False
    pass_counts: tuple[int, ...] = ()
    car_models: tuple[str, ...] = ("exact",)
    method_settings: dict[str, dict[str, Any]] = field(default_factory=dict)
    timeout_s: float = DEFAULT_TIMEOUT_S

    @property
    def run_id(self) -> str:
        """A file-name-safe identity: ``run-`` and 12 hex digits of the key's SHA-1."""
        return "run-" + hashlib.sha1(self.key.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class ChangeSpec:
    """Change detection: each damage case against ``reference``, per seed and mode."""

    reference: str
    window_fraction: float = 0.2


@dataclass(frozen=True)
class Campaign:
    """A loaded campaign: its runs in grid order, and how to score and summarise them."""

    name: str
    description: str
    runs: tuple[RunSpec, ...]
    channels: tuple[str, ...]
    methods: tuple[str, ...]
    hit_fraction: float
    axes: tuple[str, ...]
    change: ChangeSpec | None = None
    source: str = ""
    digest: str = field(default="", compare=False)
    fingerprint: dict[str, Any] = field(default_factory=dict, compare=False)
    #: A plug-in method's channels (the built-ins' are ``SPECS[channel].methods``).
    plugin_channels: dict[str, tuple[str, ...]] = field(default_factory=dict, compare=False)

    def methods_of(self, channel: str) -> tuple[str, ...]:
        """The campaign's methods that ``channel`` has, in the campaign's order."""
        return tuple(
            m
            for m in self.methods
            if m in SPECS[channel].methods or channel in self.plugin_channels.get(m, ())
        )


def load(path: str | Path, **overrides: Any) -> Campaign:
    """Load and expand a campaign file.

    Args:
        path: the TOML file.
        overrides: top-level tables or keys replaced before validation (e.g.
            ``grid={"seeds": {"first": 1, "count": 50}}`` is merged into ``[grid]``); what
            the benchmark scripts' options change.

    Raises:
        CampaignError: the file is missing or not TOML, or a key or value is invalid (the
            message names the file and the key).
    """
    path = Path(path)
    try:
        data = read_document(path, "campaign", toml=True)
    except ConfigError as exc:
        raise CampaignError(str(exc)) from None
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(data.get(key), Mapping):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return from_dict(data, where=path.name, root=path.parent)


def from_dict(
    data: Mapping[str, Any], *, where: str = "campaign", root: Path = Path()
) -> Campaign:
    """A campaign from its mapping (see the module docstring); ``root`` resolves
    ``base.file``.

    Raises:
        CampaignError: naming ``where`` and the key at fault.
    """
    try:
        return _build(data, where, Path() if root is None else root)
    except CampaignError:
        raise
    except ConfigError as exc:
        raise CampaignError(
            str(exc) if str(exc).startswith(where) else f"{where}: {exc}"
        ) from None


def _build(data: Mapping[str, Any], where: str, root: Path) -> Campaign:
    _known(data, TOP_KEYS, where, "")
    name = _string(data.get("name", Path(where).stem), where, "name")
    description = _string(data.get("description", ""), where, "description")
    base = _base(_table(data.get("base", {}), where, "base"), where, root)
    grid = _table(data.get("grid", {}), where, "grid")
    _known(grid, GRID_KEYS, where, "grid")
    score = _table(data.get("score", {}), where, "score")
    _known(score, SCORE_KEYS, where, "score")
    channels = _choices(score.get("channels", ["lateral"]), tuple(SPECS), where, "score.channels")
    methods, plugin_channels = _methods(score.get("methods", ["estimator"]), where)
    method_settings = _method_settings(score.get("method_settings"), methods, where)
    timeout_s = _number(
        score.get("timeout_s", DEFAULT_TIMEOUT_S), where, "score.timeout_s", low=0.0
    )
    hit = _number(score.get("hit_fraction", 0.03), where, "score.hit_fraction", low=0.0)
    pass_counts = tuple(
        _integer(v, where, f"score.pass_counts[{i}]", low=1)
        for i, v in enumerate(
            _list(score["pass_counts"], where, "score.pass_counts")
            if "pass_counts" in score
            else []
        )
    )
    car_models = _choices(
        score.get("car_models", ["exact"]), CAR_MODELS, where, "score.car_models"
    )
    seeds = _seeds(grid.get("seeds", [base.seed]), where)
    if not isinstance(seeds, range):  # a range's seeds are distinct
        _distinct("grid.seeds", seeds, where)
    values: dict[str, list[Any]] = {}
    for axis, inclusive in (("speed_kmh", False), ("wind_mps", True)):
        if axis in grid:
            values[axis] = [
                _number(v, where, f"grid.{axis}[{i}]", low=0.0, inclusive=inclusive)
                for i, v in enumerate(_list(grid[axis], where, f"grid.{axis}"))
            ]
            _distinct(f"grid.{axis}", values[axis], where)
    if "passes" in grid:
        values["passes"] = [
            _integer(v, where, f"grid.passes[{i}]", low=1)
            for i, v in enumerate(_list(grid["passes"], where, "grid.passes"))
        ]
        _distinct("grid.passes", values["passes"], where)
    damages = _damages(grid.get("damage"), where)
    if damages is not None:
        values["damage"] = list(damages)
    estimators = _named(grid.get("estimator"), where, "grid.estimator")
    if estimators is not None:
        values["estimator"] = list(estimators)
    change = None
    if "change" in data:
        change = _change(_table(data["change"], where, "change"), damages, where)
    axes = tuple(a for a in AXES if a in values)
    _check_size(len(seeds), {a: len(values[a]) for a in axes}, where)
    top = seeds[-1] if isinstance(seeds, range) else max(seeds)
    for name, (_, offset) in (damages or {}).items():
        if top + offset > SEED_MAX:
            raise CampaignError(
                f"{where}: grid.damage.{name}.seed_offset = {offset} puts seed {top} past "
                f"{SEED_MAX} (the largest master seed)"
            )
    runs = []
    estimator_fingerprint: dict[str, dict[str, Any]] = {}
    cache: dict[tuple[Any, ...], tuple[Scenario, dict[str, EstimatorConfig]]] = {}
    for combo in itertools.product(*(values[a] for a in axes)):
        point = dict(zip(axes, combo, strict=True))
        lost, offset = damages[point["damage"]] if damages and "damage" in point else ((), 0)
        settings = estimators[point["estimator"]] if estimators and "estimator" in point else {}
        cell_key = tuple(combo)
        if cell_key not in cache:
            scenario = _scenario(base, point, lost, where)
            configs = {
                channel: _estimator_config(channel, settings, scenario, where, point)
                for channel in channels
            }
            cache[cell_key] = (scenario, configs)
            estimator_fingerprint.setdefault(
                str(point.get("estimator", "")), {c: v.to_dict() for c, v in configs.items()}
            )
        scenario, configs = cache[cell_key]
        cell = point_text(point, axes)
        for seed in seeds:
            key = f"seed={seed}" + (f" {cell}" if axes else "")
            runs.append(
                RunSpec(
                    key=key,
                    cell=cell,
                    point={"seed": seed, **point},
                    scenario=scenario.replace(seed=seed + offset),
                    estimator=configs,
                    channels=channels,
                    methods=methods,
                    hit_fraction=hit,
                    keep_spectra=change is not None,
                    pass_counts=pass_counts,
                    car_models=car_models,
                    method_settings=method_settings,
                    timeout_s=timeout_s,
                )
            )
    if not runs:
        raise CampaignError(f"{where}: the grid is empty")
    for method, served in plugin_channels.items():  # a bad setting fails at load
        for channel in (c for c in channels if c in served):
            context = plugin.EstimatorContext.from_scenario(runs[0].scenario, channel)
            try:
                plugin.start(method, context, method_settings.get(method, {}))
            except plugin.PluginError as exc:
                raise CampaignError(f"{where}: score.method_settings.{method}: {exc}") from None
    keys = [r.key for r in runs]
    if len(set(keys)) != len(keys):
        raise CampaignError(f"{where}: two grid points have the same run key")
    digest = hashlib.sha1("\n".join(keys).encode()).hexdigest()
    fingerprint = {
        "base": base.to_dict(),
        "grid": {
            "seeds": {"first": seeds.start, "count": len(seeds)}
            if isinstance(seeds, range)
            else list(seeds),
            **{axis: values[axis] for axis in axes if axis not in ("damage", "estimator")},
            "damage": None
            if damages is None
            else {k: {"lost_cables": list(v[0]), "seed_offset": v[1]} for k, v in damages.items()},
            "estimator": estimator_fingerprint,
        },
        "score": {
            "channels": list(channels),
            "methods": list(methods),
            "hit_fraction": hit,
            "pass_counts": list(pass_counts),
            "car_models": list(car_models),
            # only when given: the fingerprint of a campaign without plug-ins is unchanged
            **({"method_settings": method_settings} if method_settings else {}),
            **({"timeout_s": timeout_s} if "timeout_s" in score else {}),
        },
        "change": None if change is None else dataclasses.asdict(change),
        "runs": {"count": len(keys), "keys_sha1": digest},
    }
    return Campaign(
        name=name,
        description=description,
        runs=tuple(runs),
        channels=channels,
        methods=methods,
        hit_fraction=hit,
        axes=axes,
        change=change,
        source=where,
        digest=digest,
        fingerprint=fingerprint,
        plugin_channels=plugin_channels,
    )


def _methods(raw: Any, where: str) -> tuple[tuple[str, ...], dict[str, tuple[str, ...]]]:
    """``score.methods``: built-ins (:data:`METHODS`) and plug-ins (found now, so that an
    unknown name fails at load); the methods and each plug-in's channels."""
    items = _list(raw, where, "score.methods")
    plugins: dict[str, tuple[str, ...]] = {}
    for i, item in enumerate(items):
        if not isinstance(item, str) or not item:
            raise CampaignError(f"{where}: score.methods[{i}] = {item!r} is not a method name")
        if item in METHODS:
            continue
        try:
            plugins[item] = plugin.channels_of(plugin.load(item))
        except plugin.PluginError as exc:
            raise CampaignError(f"{where}: score.methods[{i}]: {exc}") from None
    if len(set(items)) != len(items):
        raise CampaignError(f"{where}: score.methods lists a value twice")
    return tuple(items), plugins


def _method_settings(raw: Any, methods: tuple[str, ...], where: str) -> dict[str, dict[str, Any]]:
    """``[score.method_settings.NAME]``: a plug-in method's settings (the built-ins take
    ``grid.estimator``'s)."""
    named = _named(raw, where, "score.method_settings") if raw is not None else {}
    for name in named or {}:
        if name in METHODS:
            raise CampaignError(
                f"{where}: score.method_settings.{name}: a built-in method takes its settings "
                "from grid.estimator"
            )
        if name not in methods:
            raise CampaignError(
                f"{where}: score.method_settings.{name}: {name!r} is not in score.methods"
            )
    return named or {}


def _distinct(key: str, items: Any, where: str) -> None:
    """Refuse a grid axis that lists a value twice (as its run keys write it)."""
    seen: set[str] = set()
    for item in items:
        text = _text(item)
        if text in seen:
            raise CampaignError(f"{where}: {key} lists {text} twice")
        seen.add(text)


def _check_size(n_seeds: int, lengths: Mapping[str, int], where: str) -> None:
    """Refuse a grid whose runs would not fit in memory (:data:`BYTES_PER_RUN` each), before
    it is expanded."""
    from sim_core.vbi.budget import available_bytes, format_bytes

    count = n_seeds * math.prod(lengths.values())
    available = available_bytes()
    if available is None or count * BYTES_PER_RUN <= available:
        return
    shape = " x ".join([f"{n_seeds} seeds", *(f"{n} {axis}" for axis, n in lengths.items())])
    raise CampaignError(
        f"{where}: the grid has {count:,} runs ({shape}); holding them needs about "
        f"{format_bytes(count * BYTES_PER_RUN)} of memory ({format_bytes(BYTES_PER_RUN)} a "
        f"run), {format_bytes(available)} available: split it into smaller campaigns"
    )


def _base(table: Mapping[str, Any], where: str, root: Path) -> Scenario:
    """The base scenario: ``preset`` or ``file`` (relative to the campaign), overrides."""
    table = dict(table)
    label = f"{where}: base"
    if "file" in table:
        if "preset" in table:
            raise CampaignError(f"{where}: base.file and base.preset exclude each other")
        file = table.pop("file")
        if not isinstance(file, str):
            raise CampaignError(f"{where}: base.file: expected a path, got {file!r}")
        loaded = scenario_module.load(root / file)
        merged = scenario_module._merge(loaded.to_dict(), table, label)
        return from_mapping(Scenario, merged, where=label)
    return scenario_module.from_dict(table, where=label)


def _scenario(
    base: Scenario, point: Mapping[str, Any], lost: tuple[int, ...], where: str
) -> Scenario:
    """The base scenario at one grid point (before its seed)."""
    label = point_text(point, tuple(point))
    try:
        car = base.test_car
        if "speed_kmh" in point:
            car = car.replace(speed_mps=point["speed_kmh"] / 3.6)
        if "passes" in point:
            car = car.replace(passes=point["passes"])
        wind = base.wind
        bridge = base.bridge
        if "wind_mps" in point:
            # 0 m/s is calm air: the wind switched off (WindConfig's mean speed must be > 0)
            speed = point["wind_mps"]
            wind = (
                wind.replace(enabled=True, mean_speed_mps=speed)
                if speed > 0
                else wind.replace(enabled=False)
            )
        if lost:
            if bridge.kind != "cable_stayed":
                raise ConfigError(f"lost_cables needs a cable-stayed bridge, not {bridge.kind}")
            bridge = bridge.replace(cable_stayed=bridge.cable_stayed.replace(lost_cables=lost))
        return base.replace(test_car=car, wind=wind, bridge=bridge)
    except ConfigError as exc:
        raise CampaignError(f"{where}: grid point {label}: {exc}") from None


def _estimator_config(
    channel: str,
    settings: Mapping[str, Any],
    scenario: Scenario,
    where: str,
    point: Mapping[str, Any],
) -> EstimatorConfig:
    """The channel's defaults over the scenario's deck, with the case's settings."""
    name = point.get("estimator", "")
    label = f"{where}: grid.estimator.{name}" if name else f"{where}: estimator"
    values = {k: v for k, v in settings.items() if k not in SPECS}
    values.update(settings.get(channel, {}))
    defaults = EstimatorConfig.for_map(channel, scenario)
    merged = {**defaults.to_dict(), **values}
    if "span_breaks_m" not in values:  # a narrowed deck keeps the map's breaks inside it
        merged["span_breaks_m"] = breaks_inside(
            defaults.span_breaks_m, merged["bridge_start_m"], merged["bridge_end_m"]
        )
    return from_mapping(EstimatorConfig, merged, where=label)


def _damages(raw: Any, where: str) -> dict[str, tuple[tuple[int, ...], int]] | None:
    named = _named(raw, where, "grid.damage")
    if named is None:
        return None
    out = {}
    for name, table in named.items():
        _known(table, DAMAGE_KEYS, where, f"grid.damage.{name}")
        lost = tuple(
            _integer(v, where, f"grid.damage.{name}.lost_cables[{i}]", low=1)
            for i, v in enumerate(
                _list(
                    table.get("lost_cables", []),
                    where,
                    f"grid.damage.{name}.lost_cables",
                    empty=True,
                )
            )
        )
        offset = _integer(
            table.get("seed_offset", 0), where, f"grid.damage.{name}.seed_offset", low=0
        )
        out[name] = (lost, offset)
    return out


def _named(raw: Any, where: str, key: str) -> dict[str, dict[str, Any]] | None:
    """A table of named cases, each a table (``[grid.damage.NAME]``)."""
    if raw is None:
        return None
    table = _table(raw, where, key)
    if not table:
        raise CampaignError(f"{where}: {key}: name at least one case")
    out = {}
    for name, case in table.items():
        if not name or any(c in name for c in "=\n"):
            raise CampaignError(f"{where}: {key}: case name {name!r} must be non-empty, no '='")
        out[str(name)] = dict(_table(case, where, f"{key}.{name}"))
    return out


def _change(table: Mapping[str, Any], damages: Mapping[str, Any] | None, where: str) -> ChangeSpec:
    _known(table, CHANGE_KEYS, where, "change")
    if damages is None:
        raise CampaignError(f"{where}: change needs grid.damage cases to compare")
    reference = _string(table.get("reference", next(iter(damages))), where, "change.reference")
    if reference not in damages:
        raise CampaignError(
            f"{where}: change.reference = {reference!r} is not a grid.damage case "
            f"(cases: {', '.join(damages)})"
        )
    window = _number(table.get("window_fraction", 0.2), where, "change.window_fraction", low=0.0)
    if window >= 1.0:
        raise CampaignError(f"{where}: change.window_fraction = {window} must be < 1")
    return ChangeSpec(reference=reference, window_fraction=window)


def _seeds(raw: Any, where: str) -> range | list[int]:
    """The grid's seeds: a list, or ``{first, count}`` as a range (not expanded, so that a
    huge count is refused by :func:`_check_size` before it takes any memory)."""
    if isinstance(raw, Mapping):
        _known(raw, ("first", "count"), where, "grid.seeds")
        first = _integer(raw.get("first", 1), where, "grid.seeds.first", low=0)
        count = _integer(raw.get("count", 1), where, "grid.seeds.count", low=1)
        if first + count - 1 > SEED_MAX:
            raise CampaignError(
                f"{where}: grid.seeds: first + count - 1 = {first + count - 1} is past "
                f"{SEED_MAX} (the largest master seed)"
            )
        return range(first, first + count)
    return [
        _integer(v, where, f"grid.seeds[{i}]", low=0, high=SEED_MAX)
        for i, v in enumerate(_list(raw, where, "grid.seeds"))
    ]


def _known(table: Mapping[str, Any], keys: tuple[str, ...], where: str, prefix: str) -> None:
    for key in table:
        if key not in keys:
            path = f"{prefix}.{key}" if prefix else key
            raise CampaignError(
                f"{where}: unknown key '{path}' (known keys: {', '.join(sorted(keys))})"
            )


def _table(raw: Any, where: str, key: str) -> Mapping[str, Any]:
    if not isinstance(raw, Mapping):
        raise CampaignError(f"{where}: {key}: expected a table, got {raw!r}")
    return raw


def _list(raw: Any, where: str, key: str, *, empty: bool = False) -> list[Any]:
    if not isinstance(raw, list) or not (raw or empty):
        raise CampaignError(f"{where}: {key}: expected a non-empty list, got {raw!r}")
    return raw


def _string(raw: Any, where: str, key: str) -> str:
    if not isinstance(raw, str):
        raise CampaignError(f"{where}: {key}: expected a string, got {raw!r}")
    return raw


def _number(raw: Any, where: str, key: str, *, low: float, inclusive: bool = False) -> float:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
        raise CampaignError(f"{where}: {key}: expected a number, got {raw!r}")
    if raw < low or (raw == low and not inclusive):
        raise CampaignError(
            f"{where}: {key} = {raw!r} must be {'>=' if inclusive else '>'} {low:g}"
        )
    return float(raw)


def _integer(
    raw: Any, where: str, key: str, *, low: int | None = None, high: int | None = None
) -> int:
    if isinstance(raw, bool) or not isinstance(raw, int):
        raise CampaignError(f"{where}: {key}: expected an integer, got {raw!r}")
    if low is not None and raw < low:
        raise CampaignError(f"{where}: {key} = {raw!r} must be >= {low}")
    if high is not None and raw > high:
        raise CampaignError(f"{where}: {key} = {raw!r} must be <= {high}")
    return raw


def _choices(raw: Any, allowed: tuple[str, ...], where: str, key: str) -> tuple[str, ...]:
    items = _list(raw, where, key)
    for i, item in enumerate(items):
        if item not in allowed:
            raise CampaignError(
                f"{where}: {key}[{i}] = {item!r} is not one of {', '.join(allowed)}"
            )
    if len(set(items)) != len(items):
        raise CampaignError(f"{where}: {key} lists a value twice")
    return tuple(items)


def point_text(point: Mapping[str, Any], axes: tuple[str, ...]) -> str:
    """``axis=value`` of each of ``axes`` (floats exact, see :func:`_text`), space-separated;
    "all" if there are none."""
    return " ".join(f"{a}={_text(point[a])}" for a in axes) or "all"


def _text(value: Any) -> str:
    """A grid value as a run key writes it: an integral float without its ``.0`` (``72``),
    any other float as ``repr`` (the shortest text that reads back as the same float:
    ``72.000001``), so that two values never share a key."""
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    return str(value)
