"""Start-up and shutdown shared by every node's ``main()``.

rclpy on these wheels delivers SIGINT and SIGTERM as ``ExternalShutdownException`` (or
``KeyboardInterrupt``, or ``RCLError`` "context is not valid" when the signal lands between the
loop's check and the executor's wait); all end the node cleanly with status 0. A
configuration error ends it with one line and status 2, like the ``vbi`` command; a runtime
failure the node reports (e.g. wind that never comes) with status 1.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.subscription import Subscription

from sim_core.errors import SimCoreError


class NodeFailure(SimCoreError):  # noqa: N818 (a failure, not a programming error)
    """A node cannot go on (the message says why); its process exits with status 1."""


def queued(subscription: Subscription, first: Any, limit: int) -> Iterator[Any]:
    """``first``, then up to ``limit`` messages already queued on ``subscription``, in order
    (deserialized, or serialized bytes for a raw subscription).

    A graph at factor 0 sends bursts: taking them in one callback costs one executor round per
    burst instead of one per message. The bound keeps the node's other callbacks (the clock,
    the other topics, timers) from waiting long. Uses ``subscription.handle.take_message``,
    which rclpy's executor itself calls (not a public API; checked on the pinned wheels).
    """
    yield first
    with subscription.handle:
        for _ in range(limit):
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if taken is None:
                return
            yield taken[0]


def use_sim_time(node: Node) -> None:
    """Run ``node`` on ``/clock``: every node of the graph but the clock source does."""
    node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])


def run_node(
    factory: Callable[[], Node], args: Sequence[str] | None = None, *, name: str = "node"
) -> int:
    """Create the node, spin it until shutdown, and return the process exit status."""
    rclpy.init(args=list(args) if args is not None else sys.argv)
    node: Node | None = None
    status = 0
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.1)
        status = int(getattr(node, "exit_status", 0))
    except (KeyboardInterrupt, ExternalShutdownException):
        status = 0
    except RCLError as exc:
        # A signal between the loop's rclpy.ok() and the executor's wait shuts the context
        # down under it: rclpy raises "context is not valid". That is a clean stop too.
        if rclpy.ok() or "context is not valid" not in str(exc):
            raise
        status = 0
    except NodeFailure as exc:
        sys.stderr.write(f"{node.get_name() if node else name}: {exc}\n")
        status = 1
    except SimCoreError as exc:
        sys.stderr.write(f"{node.get_name() if node else name}: {exc}\n")
        status = 2
    except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
        # A parameter override outside its descriptor's range or of the wrong type.
        sys.stderr.write(f"{node.get_name() if node else name}: bad parameter: {exc}\n")
        status = 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return status
