"""Write ``vbi_layout.json``, the Foxglove layout of the graph (``python make_layout.py``).

Built with foxglove-sdk's own layout types (:mod:`foxglove.layouts`), so that the JSON is what
Foxglove reads: the 3D scene (the bridge's markers, the car's box, its frames from ``/tf``, its
odometry pose, the wind cloud coloured by its lateral speed ``v``) in ``map`` following
``base_link``;
the GNSS track on a map; the IMU's lateral and vertical specific force; the estimator's
lateral spectrum (the latest message, against its bin index: a Spectrum has no frequency
array to plot against); the identified peak frequencies against the model's lateral modes of
``/bridge/modes`` (by index); and the estimated frequencies over time.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import foxglove.layouts as fl

OUTPUT = Path(__file__).resolve().parent / "vbi_layout.json"
IMU = "/vehicle/imu/data_raw"
#: ModalMode.KIND_LATERAL (vbi_interfaces/msg/ModalMode).
KIND_LATERAL = 2


def scene() -> fl.ThreeDeePanel:
    return fl.ThreeDeePanel(
        title="bridge, car and wind (map)",
        config=fl.ThreeDeeConfig(
            follow_tf="base_link",
            follow_mode="follow-position",
            camera_state=fl.ThreeDeeCameraState(
                distance=250.0, perspective=True, phi=55.0, theta_offset=-60.0, far=5000.0
            ),
            topics={
                "/bridge/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
                "/vehicle/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
                "/wind/field/cloud": fl.BaseRendererPointCloudTopicSettings(
                    visible=True,
                    point_size=6.0,
                    color_mode="colormap",
                    color_field="v",
                    color_map="turbo",
                ),
                "/vehicle/odom": fl.BaseRendererPoseTopicSettings(
                    visible=True, type="arrow", arrow_scale=(6.0, 1.0, 1.0)
                ),
            },
        ),
    )


def plot(title: str, series: list[fl.PlotSeries], **config: Any) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(paths=series, **config))


def layout() -> fl.Layout:
    force = plot(
        "IMU specific force (m/s^2): lateral y, vertical z",
        [
            fl.PlotSeries(value=f"{IMU}.linear_acceleration.y", label="lateral (y)"),
            fl.PlotSeries(value=f"{IMU}.linear_acceleration.z", label="vertical (z)"),
        ],
        following_view_width=10.0,
    )
    spectrum = plot(
        "estimator: lateral spectrum (latest), against bin index",
        [fl.PlotSeries(value="/estimator/spectrum.channels[0].power[:]", label="power")],
        x_axis_val="index",
    )
    against = plot(
        "identified peaks vs the model's lateral modes (Hz, by index)",
        [
            fl.PlotSeries(
                value="/estimator/lateral_frequencies.peaks[:].frequency_hz", label="identified"
            ),
            fl.PlotSeries(
                value=f"/bridge/modes.modes[:]{{kind=={KIND_LATERAL}}}.frequency_hz",
                label="model (lateral)",
            ),
        ],
        x_axis_val="index",
    )
    tracked = plot(
        "identified peak frequencies over time (Hz)",
        [
            fl.PlotSeries(
                value="/estimator/lateral_frequencies.peaks[:].frequency_hz", label="peaks"
            )
        ],
    )
    gnss = fl.MapPanel(
        title="GNSS fix",
        config=fl.MapConfig(follow_topic="/vehicle/gnss/fix", zoom_level=16.0),
    )
    right = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=1, content=gnss),
            fl.SplitItem(proportion=1, content=force),
            fl.SplitItem(proportion=1, content=spectrum),
            fl.SplitItem(proportion=1, content=against),
            fl.SplitItem(proportion=1, content=tracked),
        ],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[
                fl.SplitItem(proportion=3, content=scene()),
                fl.SplitItem(proportion=2, content=right),
            ],
        )
    )


def main() -> int:
    OUTPUT.write_text(layout().to_json() + "\n", encoding="utf-8")
    print(f"wrote {OUTPUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
