"""Start-up and shutdown shared by every node's ``main()``.

SIGINT and SIGTERM ask a node to stop: the node's own handler (rclpy's is not installed) ends
the spin loop, the node's ``drain()`` (if it has one) handles what was delivered before the
signal (the wind node the last /clock ticks, the recorder the queued messages), and the node
closes with status 0. rclpy may still end a spin with ``ExternalShutdownException``,
``KeyboardInterrupt`` or ``RCLError`` "context is not valid" when its context is shut down
from outside; those are clean stops too. A configuration error ends the node with one line and
status 2, like the ``vbi`` command; a runtime failure the node reports (e.g. wind that never
comes) with status 1.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription

from sim_core.errors import SimCoreError

#: The signals that ask a node to stop (after its drain()).
_STOPS = (signal.SIGINT, signal.SIGTERM)


class NodeFailure(SimCoreError):  # noqa: N818 (a failure, not a programming error)
    """A node cannot go on (the message says why); its process exits with status 1."""


def queued(subscription: Subscription, first: Any, limit: int) -> Iterator[Any]:
    """``first``, then up to ``limit`` messages already queued on ``subscription``, in order
    (deserialized, or serialized bytes for a raw subscription).

    A graph at factor 0 sends bursts: taking them in one callback costs one executor round per
    burst instead of one per message. The bound keeps the node's other callbacks (the clock,
    the other topics, timers) from waiting long.
    """
    yield first
    yield from taken(subscription, limit)


def taken(subscription: Subscription, limit: int) -> Iterator[Any]:
    """Up to ``limit`` messages already queued on ``subscription``, in order, without waiting.

    Uses ``subscription.handle.take_message``, which rclpy's executor itself calls (not a
    public API; checked on the pinned wheels).
    """
    with subscription.handle:
        for _ in range(limit):
            message = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if message is None:
                return
            yield message[0]


def use_sim_time(node: Node) -> None:
    """Run ``node`` on ``/clock``: every node of the graph but the clock source does."""
    node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])


def run_node(
    factory: Callable[[], Node], args: Sequence[str] | None = None, *, name: str = "node"
) -> int:
    """Create the node, spin it until it is done or asked to stop (SIGINT, SIGTERM), let it
    drain, and return the process exit status."""
    rclpy.init(
        args=list(args) if args is not None else sys.argv,
        signal_handler_options=SignalHandlerOptions.NO,
    )
    stop: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, _: stop.append(signum)) for sig in _STOPS}
    node: Node | None = None
    status = 0
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, "done", False) and not stop:
            executor.spin_once(timeout_sec=0.1)
        drain = getattr(node, "drain", None)
        if stop and drain is not None and rclpy.ok():
            drain()
        status = int(getattr(node, "exit_status", 0))
    except (KeyboardInterrupt, ExternalShutdownException):
        status = 0
    except RCLError as exc:
        # A context shut down from outside between the loop's rclpy.ok() and the executor's
        # wait: rclpy raises "context is not valid". That is a clean stop too.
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
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return status
