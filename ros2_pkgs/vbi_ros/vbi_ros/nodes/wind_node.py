"""Wind node: owns the stochastic wind field and publishes it ahead of sim time.

Publishes, for every time step of the field (``wind.sample_rate_hz``):
``/wind/field`` (WindField: fluctuations at the field stations, reliable, transient local so a
late joiner gets the recent samples), every ``cloud_every``-th step ``/wind/field/cloud``
(PointCloud2 of total velocities, for viewers) and ``/wind/anemometer`` (total velocity at
one deck-level station). It keeps the published field ``lookahead_s`` ahead of ``/clock``;
before the first clock message it publishes ``[0, lookahead_s]``. The cloud and the
anemometer are readings of "now": each is published once ``/clock`` reaches its stamp. The field is
:class:`sim_core.wind.field.SpectralWindGenerator` seeded from the scenario's ``wind``
stream, so the simulator rebuilds exactly the field an offline run uses.
"""

from __future__ import annotations

import math
import sys
import time
from collections import deque

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from vbi_interfaces.msg import WindField

from sim_core.wind.field import SampledWindField, SpectralWindGenerator
from vbi_ros import conversions, names, qos
from vbi_ros.nodes.runner import queued, run_node, taken, use_sim_time
from vbi_ros.parameters import declare_ranged, declare_scenario

#: Default of ``cloud_every``: /wind/field/cloud at every n-th field step.
CLOUD_EVERY = 10
#: Longest wait at a stop for the subscribers' acknowledgements of the last messages, s.
_DRAIN_ACK_S = 2.0
#: Most queued /clock ticks taken in one callback (see :meth:`WindNode._on_clock`).
_BURST = 1000


class WindNode(Node):
    """Publishes the scenario's wind field ``lookahead_s`` ahead of ``/clock``."""

    def __init__(self) -> None:
        super().__init__("wind")
        use_sim_time(self)
        self.scenario = declare_scenario(self, ("wind",))
        wind = self.scenario.wind
        self.lookahead_s = declare_ranged(
            self,
            "lookahead_s",
            5.0,
            "how far ahead of /clock the field is published [s]",
            0.1,
            600.0,
        )
        self.cloud_every = declare_ranged(
            self,
            "cloud_every",
            CLOUD_EVERY,
            "publish /wind/field/cloud every n-th field step",
            1,
            100000,
        )
        self.anemometer_x_m = self.declare_parameter(
            "anemometer_x_m",
            0.5 * (wind.x_start_m + wind.x_end_m) + 90.0,
            ParameterDescriptor(description="station of the deck anemometer (map x) [m]"),
        ).value
        self.generator = SpectralWindGenerator(wind, self.scenario.rng("wind"))
        self.dt_ns = conversions.seconds_to_ns(self.generator.dt_s)
        self.chunk_s = self.generator.block_s  # the span one evaluation of the field costs
        self.chunk: SampledWindField | None = None
        self.next_index = 0
        self.direction_rad = math.copysign(math.pi / 2, wind.direction_sign)
        self.field_pub = self.create_publisher(WindField, names.WIND_FIELD, qos.WIND_FIELD)
        # Offered reliable, as the simulator's streams (qos.SENSOR_PUBLISHER): a best-effort
        # viewer still matches, and the recorder gets every reading of a fast run.
        self.cloud_pub = self.create_publisher(
            conversions.PointCloud2, names.WIND_FIELD_CLOUD, qos.SENSOR_PUBLISHER
        )
        self.anemometer_pub = self.create_publisher(
            Vector3Stamped, names.WIND_ANEMOMETER, qos.SENSOR_PUBLISHER
        )
        self.clock_sub = self.create_subscription(Clock, names.CLOCK, self._on_clock, qos.CLOCK)
        self.get_logger().info(
            f"wind field: {self.generator.n_points} stations, {1 / self.generator.dt_s:g} Hz, "
            f"V0 = {wind.mean_speed_mps:g} m/s, lookahead {self.lookahead_s:g} s"
        )
        self._pending: deque[tuple[int, Vector3Stamped, conversions.PointCloud2 | None]] = deque()
        self._clock_seen = False
        self._publish_until(0)

    def _on_clock(self, msg: Clock) -> None:
        self._clock_seen = True
        # Ticks queued behind this one (a graph at factor 0 sends bursts) are taken here too:
        # publishing up to each tick in turn publishes what publishing up to the latest does,
        # in the same order, at one executor round per burst instead of one per tick.
        clock_ns = max(
            conversions.time_to_ns(tick.clock) for tick in queued(self.clock_sub, msg, _BURST)
        )
        self._publish_until(clock_ns)

    def drain(self) -> None:
        """On a stop request: the /clock ticks delivered but not yet taken, and the readings
        up to the last of them (the simulator may run up to ``lookahead_s`` ahead of the
        clock this node has taken, so at the end of a run these can be seconds of readings)."""
        ticks = [conversions.time_to_ns(tick.clock) for tick in taken(self.clock_sub, 100_000)]
        if ticks:
            self._publish_until(max(ticks))
        # Then until every reliable subscriber (the recorder) has them, as the simulator does.
        deadline = time.monotonic() + _DRAIN_ACK_S
        for publisher in (self.field_pub, self.anemometer_pub, self.cloud_pub):
            left = max(deadline - time.monotonic(), 0.0)
            publisher.wait_for_all_acked(Duration(seconds=left))

    def _row(self, index: int) -> tuple[int, np.ndarray]:
        t_s = index * self.generator.dt_s
        chunk = self.chunk
        if chunk is None or not chunk.t_start_s - 1e-9 <= t_s <= chunk.t_end_s + 1e-9:
            start = math.floor(t_s / self.chunk_s) * self.chunk_s
            chunk = self.generator.generate(start, self.chunk_s)
            self.chunk = chunk
        k = round((t_s - chunk.t_start_s) / self.generator.dt_s)
        sign = self.scenario.wind.direction_sign
        gust_map = np.column_stack([chunk.v_mps[k], sign * chunk.u_mps[k], chunk.w_mps[k]])
        return k, gust_map

    def _publish_until(self, clock_ns: int) -> None:
        horizon_ns = clock_ns + conversions.seconds_to_ns(self.lookahead_s)
        wind = self.scenario.wind
        while self.next_index * self.dt_ns <= horizon_ns:
            index = self.next_index
            t_ns = conversions.seconds_to_ns(index * self.generator.dt_s)
            _, gust_map = self._row(index)
            x = self.chunk.x_m  # type: ignore[union-attr]
            msg = conversions.wind_field_message(
                t_ns,
                x,
                np.zeros_like(x),
                np.full_like(x, wind.height_m),
                gust_map,
                mean_speed_mps=wind.mean_speed_mps,
                mean_direction_rad=self.direction_rad,
                reference_height_m=wind.height_m,
            )
            self.field_pub.publish(msg)
            cloud = conversions.wind_cloud_message(msg) if index % self.cloud_every == 0 else None
            self._pending.append((t_ns, self._anemometer(msg, x, gust_map), cloud))
            self.next_index += 1
        # The readings a viewer sees are published when sim time reaches their stamps.
        while self._pending and self._pending[0][0] <= clock_ns and self._clock_seen:
            _, anemometer, cloud = self._pending.popleft()
            self.anemometer_pub.publish(anemometer)
            if cloud is not None:
                self.cloud_pub.publish(cloud)

    def _anemometer(self, msg: WindField, x: np.ndarray, gust_map: np.ndarray) -> Vector3Stamped:
        total = conversions.mean_wind_map(msg) + np.array(
            [np.interp(self.anemometer_x_m, x, gust_map[:, i]) for i in range(3)]
        )
        out = Vector3Stamped()
        out.header = msg.header
        out.vector.x, out.vector.y, out.vector.z = (float(v) for v in total)
        return out


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run vbi_ros wind_node``."""
    return run_node(WindNode, args, name="wind")


if __name__ == "__main__":
    sys.exit(main())
