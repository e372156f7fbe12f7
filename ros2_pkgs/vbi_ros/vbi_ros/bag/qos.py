"""Offered QoS profiles as rosbag2 stores them (``metadata.yaml`` version 9, MCAP channels).

Version 9 writes each profile as a mapping with lower-case policy names (``keep_last``,
``reliable``, ``transient_local``, ``automatic``) and durations as ``{sec, nsec}``; an
infinite duration is ``{sec: 9223372036, nsec: 854775807}`` (``2**63 - 1`` ns), as rclcpp
writes it. In the MCAP file the list is a YAML string in the channel metadata key
``offered_qos_profiles``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from vbi_ros.bag.errors import BagError

INFINITE_NS = 2**63 - 1
NS_PER_S = 1_000_000_000
HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_topic", "unknown", "best_available")


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile; durations in integer nanoseconds (``INFINITE_NS``: none)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for name, allowed in (
            ("history", HISTORY),
            ("reliability", RELIABILITY),
            ("durability", DURABILITY),
            ("liveliness", LIVELINESS),
        ):
            if getattr(self, name) not in allowed:
                raise BagError(f"QoS {name} '{getattr(self, name)}' is not one of {allowed}")

    def to_v9(self) -> dict[str, Any]:
        """The ``metadata.yaml`` version 9 mapping."""
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": _duration(self.deadline_ns),
            "lifespan": _duration(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": _duration(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }


def _duration(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // NS_PER_S, "nsec": t_ns % NS_PER_S}


def _ns(value: Any, where: str) -> int:
    if not isinstance(value, Mapping) or not {"sec", "nsec"} <= set(value):
        raise BagError(f"{where}: expected {{sec, nsec}}, got {value!r}")
    return int(value["sec"]) * NS_PER_S + int(value["nsec"])


def _policy(value: Any, allowed: tuple[str, ...], where: str) -> str:
    if isinstance(value, int) and 0 <= value < len(allowed):  # version 8 writes enum numbers
        return allowed[value]
    text = str(value).lower()
    if text not in allowed:
        raise BagError(f"{where}: unknown policy {value!r}")
    return text


def from_mapping(item: Mapping[str, Any], where: str = "offered_qos_profiles") -> QosProfile:
    """Parse one profile (version 8 numbers or version 9 names)."""
    try:
        return QosProfile(
            history=_policy(item.get("history", 1), HISTORY, f"{where}.history"),
            depth=int(item.get("depth", 0)),
            reliability=_policy(item.get("reliability", 1), RELIABILITY, f"{where}.reliability"),
            durability=_policy(item.get("durability", 2), DURABILITY, f"{where}.durability"),
            deadline_ns=_ns(item.get("deadline", _duration(INFINITE_NS)), f"{where}.deadline"),
            lifespan_ns=_ns(item.get("lifespan", _duration(INFINITE_NS)), f"{where}.lifespan"),
            liveliness=_policy(item.get("liveliness", 1), LIVELINESS, f"{where}.liveliness"),
            liveliness_lease_duration_ns=_ns(
                item.get("liveliness_lease_duration", _duration(INFINITE_NS)),
                f"{where}.liveliness_lease_duration",
            ),
            avoid_ros_namespace_conventions=bool(item.get("avoid_ros_namespace_conventions")),
        )
    except (TypeError, ValueError, AttributeError) as exc:
        raise BagError(f"{where}: {exc}") from None


def dump(profiles: Sequence[QosProfile]) -> str:
    """The YAML string of a profile list (an MCAP channel's ``offered_qos_profiles``)."""
    return yaml.safe_dump([p.to_v9() for p in profiles], sort_keys=False).strip()


def safe_yaml_load(text: str) -> Any:
    """``yaml.safe_load`` with libyaml's loader when PyYAML has it: the same safe schema, ten
    times faster (every channel of a bag carries a QoS list, and `vbi info` reads them all and
    the metadata)."""
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def parse(value: Any, where: str = "offered_qos_profiles") -> list[QosProfile]:
    """Profiles from a YAML string or an already parsed list ('' or None: none)."""
    if value in (None, ""):
        return []
    if isinstance(value, str):
        try:
            value = safe_yaml_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f"{where}: not YAML ({str(exc).splitlines()[0]})") from None
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
        raise BagError(f"{where}: expected a list of profiles")
    return [from_mapping(v, f"{where}[{i}]") for i, v in enumerate(value)]
