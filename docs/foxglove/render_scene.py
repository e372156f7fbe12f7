"""A matplotlib rendering of ``vbi_layout.json``'s panels from a bag (not a Foxglove screenshot).

``python docs/foxglove/render_scene.py BAG --at 15 --out docs/figures/foxglove_scene.png``

Every message is decoded from the bag's MCAP schemas (``mcap_ros2``, as Foxglove decodes them).
The 3D panel's scene at ``--at`` s of bag time: the last ``/bridge/markers`` (deck slab, pylon,
stays, the deflected deck axis with its scale, the traffic boxes), the car placed by ``/tf``
(``map`` -> ``odom`` -> ``base_link``) with its frame's axes, its box of ``/vehicle/markers``
(a square at this scale) and its ``/vehicle/odom`` trail, the
last ``/wind/field/cloud`` coloured by its lateral speed ``v``; beside it the layout's plots:
the IMU's lateral and vertical specific force, and the last lateral spectrum with the model's
lateral modes of ``/bridge/modes``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

KIND_LATERAL = 2


def read(bag: Path, until_ns: int) -> dict[str, list[tuple[int, Any]]]:
    """Decoded messages per topic up to ``until_ns`` of log time: (log time, message)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[tuple[int, Any]]] = {}
    for path in sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]:
        with path.open("rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _s, channel, message, msg in reader.iter_decoded_messages(
                ending_at=until_ns, log_time_order=True
            ):
                out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


def _xyz(points: Any) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in points]).reshape(-1, 3)


def _rotate(q: Any, v: np.ndarray) -> np.ndarray:
    u, w = np.array([q.x, q.y, q.z]), q.w
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def draw_scene(ax: Any, data: dict[str, list[tuple[int, Any]]]) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    markers = {m.ns: m for m in data["/bridge/markers"][-1][1].markers}
    deck = markers["deck"]
    cx, cy, cz = deck.pose.position.x, deck.pose.position.y, deck.pose.position.z
    hx, hy, top = deck.scale.x / 2, deck.scale.y / 2, cz + deck.scale.z / 2
    slab = [[(cx - hx, cy - hy, top), (cx + hx, cy - hy, top), (cx + hx, cy + hy, top),
             (cx - hx, cy + hy, top)]]  # fmt: skip
    ax.add_collection3d(Poly3DCollection(slab, facecolor=(0.6, 0.6, 0.62, 0.35)))
    for ns, color, width in (("pylon", "0.45", 3.0), ("stays", "tab:orange", 0.8)):
        if ns in markers:
            segments = _xyz(markers[ns].points).reshape(-1, 2, 3)
            ax.add_collection3d(Line3DCollection(segments, colors=color, linewidths=width))
    deflected = markers["deck_deflected"]
    shape = _xyz(deflected.points)
    ax.plot(*shape.T, color="tab:blue", linewidth=1.5, label=deflected.text)
    traffic = _xyz(markers["traffic"].points)
    if traffic.size:
        ax.scatter(*traffic.T, marker="s", s=18, color="tab:red", label="traffic (boxes)")
    cloud = data["/wind/field/cloud"][-1][1]
    fields = np.frombuffer(bytes(cloud.data), dtype="<f4").reshape(-1, 6)
    wind = ax.scatter(
        fields[:, 0], fields[:, 1], fields[:, 2], c=fields[:, 4], cmap="turbo", s=4, alpha=0.8
    )
    trail = np.array(
        [
            [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
            for _t, m in data["/vehicle/odom"]
        ]
    )
    ax.plot(*trail.T, color="black", linewidth=2.0, label="/vehicle/odom trail")
    base = data["/tf"][-1][1].transforms[1].transform
    origin = np.array([base.translation.x, base.translation.y, base.translation.z])
    for axis, color in zip(np.eye(3) * 25.0, ("red", "green", "blue"), strict=True):
        tip = origin + _rotate(base.rotation, axis)
        ax.plot(*np.column_stack([origin, tip]), color=color, linewidth=2.0)
    ax.text(*(origin + np.array([0.0, 0.0, 12.0])), "base_link", fontsize=8)
    for _t, msg in data.get("/vehicle/markers", [])[-1:]:
        (box,) = msg.markers  # in base_link, locked to it: placed by /tf
        p = box.pose.position
        centre = origin + _rotate(base.rotation, np.array([p.x, p.y, p.z]))
        ax.scatter(*centre, marker="s", s=30, color="tab:green", label="test car (box)")
    ax.set_xlim(-60, 560)
    ax.set_ylim(-120, 120)
    ax.set_zlim(-60, 160)
    ax.set_box_aspect((620, 240, 220))
    ax.view_init(elev=22, azim=-62)
    ax.set_xlabel("map x (m)")
    ax.set_ylabel("map y (m)")
    ax.set_zlabel("map z (m)")
    ax.legend(loc="upper left", fontsize=7)
    ax.figure.colorbar(
        wind, ax=ax, orientation="horizontal", shrink=0.35, pad=0.02, label="wind cloud: v (m/s)"
    )


def draw_plots(force: Any, spectrum: Any, data: dict[str, list[tuple[int, Any]]]) -> None:
    imu = data["/vehicle/imu/data_raw"]
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _t, m in imu])
    acc = np.array([[m.linear_acceleration.y, m.linear_acceleration.z] for _t, m in imu])
    force.plot(t, acc[:, 0], linewidth=0.6, label="lateral (y)")
    force.plot(t, acc[:, 1] - 9.81, linewidth=0.6, label="vertical (z) - 9.81")
    force.set_xlabel("stamp (s)")
    force.set_ylabel("m/s$^2$")
    force.set_title("IMU specific force", fontsize=9)
    force.legend(fontsize=7)
    spectra = data.get("/estimator/spectrum", [])
    if spectra:
        last = spectra[-1][1]
        power = np.asarray(last.channels[0].power)
        f = last.frequency_start_hz + last.frequency_step_hz * np.arange(power.size)
        band = f <= 3.0
        spectrum.semilogy(f[band], power[band], linewidth=0.8, label="estimator spectrum (latest)")
        spectrum.set_ylabel(last.unit)
    modes = data.get("/bridge/modes", [])
    if modes:
        lateral = [m.frequency_hz for m in modes[-1][1].modes if m.kind == KIND_LATERAL]
        for k, fm in enumerate(lateral):
            spectrum.axvline(fm, color="tab:red", linewidth=0.7, label="lateral modes" * (k == 0))
    spectrum.set_xlim(0.0, 3.0)
    spectrum.set_xlabel("Hz")
    spectrum.set_title("lateral spectrum vs /bridge/modes", fontsize=9)
    spectrum.legend(fontsize=7)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path)
    parser.add_argument("--at", type=float, default=15.0, help="bag time of the scene, s")
    parser.add_argument("--out", type=Path, default=Path("foxglove_scene.png"))
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read(args.bag, round(args.at * 1e9))
    fig = plt.figure(figsize=(15, 7.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(2.2, 1.0))
    draw_scene(fig.add_subplot(grid[:, 0], projection="3d"), data)
    draw_plots(fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1]), data)
    fig.suptitle(
        f"matplotlib rendering of docs/foxglove/vbi_layout.json's panels from {args.bag.name} "
        f"at t = {args.at:g} s (not a Foxglove screenshot)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
