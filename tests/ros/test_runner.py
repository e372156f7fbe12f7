"""runner.taken / runner.queued: what a node takes in one callback or drains at a stop."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

pytestmark = pytest.mark.ros


@pytest.fixture
def context(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Iterator[object]:
    """An rclpy context of this process on the test's own domain, discovery on this host."""
    import rclpy
    from rclpy.context import Context

    for name in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(name, ros_env[name])
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def test_taken_returns_every_delivered_message_in_order_without_waiting(context: object) -> None:
    """Published and acknowledged, not yet taken by an executor: ``taken`` returns them all,
    oldest first, deserialized (or raw bytes for a raw subscription), then nothing."""
    import rclpy
    from rclpy.duration import Duration
    from rosgraph_msgs.msg import Clock
    from vbi_ros import conversions, qos
    from vbi_ros.nodes.runner import queued, taken

    node = rclpy.create_node("taken_test", context=context)  # type: ignore[arg-type]
    try:
        typed = node.create_subscription(Clock, "/taken_test", lambda _: None, qos.CLOCK)
        raw = node.create_subscription(Clock, "/taken_test", lambda _: None, qos.CLOCK, raw=True)
        publisher = node.create_publisher(Clock, "/taken_test", qos.CLOCK)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert publisher.get_subscription_count() == 2
        count = 1500  # more than one burst of the nodes' limits
        for i in range(count):
            msg = Clock()
            msg.clock = conversions.ns_to_time(i * 5_000_000)
            publisher.publish(msg)
        assert publisher.wait_for_all_acked(Duration(seconds=10))
        stamps = [conversions.time_to_ns(m.clock) for m in taken(typed, 10 * count)]
        assert stamps == [i * 5_000_000 for i in range(count)]
        assert list(taken(typed, 10)) == []
        first, *rest = list(taken(raw, 3))
        assert isinstance(first, bytes) and len(rest) == 2
        # queued: the message handed to the callback, then up to the limit of the queue.
        assert len(list(queued(raw, first, 5))) == 6
    finally:
        node.destroy_node()
