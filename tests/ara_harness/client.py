"""An rclpy node in the test process, spun in a background thread, with graph-waiting helpers."""

from __future__ import annotations

import itertools
import threading
import time
import warnings
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.client import Client
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, ShutdownException
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer

from ara_harness.wait import wait_until

_ids = itertools.count()


class Collector:
    """Keeps every message received on one topic; :meth:`wait_for` blocks until enough arrive."""

    def __init__(self, client: "RosTestClient", msg_type, topic: str, qos) -> None:
        self._client = client
        self.topic = topic
        self.messages: list = []
        self._cond = threading.Condition()
        self.subscription = client.node.create_subscription(msg_type, topic, self._on_msg, qos)

    def _on_msg(self, msg) -> None:
        with self._cond:
            self.messages.append(msg)
            self._cond.notify_all()

    def clear(self) -> None:
        with self._cond:
            self.messages.clear()

    def wait_for(self, count: int = 1, predicate: Callable[[Any], bool] | None = None, timeout: float = 10.0) -> list:
        """Wait until ``count`` messages (matching ``predicate`` when given) have arrived; return them."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                matching = [m for m in self.messages if predicate is None or predicate(m)]
                if len(matching) >= count:
                    return matching
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    dead = "" if self._client.spinning() else "; the test client's spin thread is dead"
                    raise TimeoutError(
                        f"{self.topic}: {len(matching)} of {count} expected messages within {timeout:.1f} s "
                        f"({len(self.messages)} received in all){dead}"
                    )
                self._cond.wait(remaining)

    def wait_for_publishers(self, count: int = 1, timeout: float = 15.0) -> None:
        wait_until(
            lambda: self.subscription.get_publisher_count() >= count,
            timeout,
            message=f"no publisher on {self.topic} within {timeout:.1f} s",
        )


class RosTestClient:
    """A private rclpy context + node, spun by a multi-threaded executor in a daemon thread.

    Entities made during a test (a fake action server, a publisher) are removed with
    :meth:`destroy` (or inside :meth:`paused`), never with ``node.destroy_*`` directly: rclpy's
    executor gathers the node's entities into a wait set without a lock, and an action server
    destroyed between the gathering and ``add_to_wait_set`` raises ``RCLError`` in the spin thread,
    which then dies -- every later test of the module would get no messages at all (CI, stop 11).
    """

    _SPIN_PERIOD_S = 0.02  # the longest a destroy waits for the spin thread to let go

    def __init__(self, name: str | None = None) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name or f"ara_test_client_{next(_ids)}", context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        self.executor.add_node(self.node)
        self.spin_errors: list[BaseException] = []
        # the spin thread runs spin_once only while nobody holds paused(); a pauser waits for the
        # running spin_once (its wait-set gathering included) to return, then the thread waits
        self._pause = threading.Condition()
        self._pausers = 0
        self._spinning = False
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._closing.is_set() and self.context.ok():
            with self._pause:
                while self._pausers and not self._closing.is_set():
                    self._pause.wait(0.1)
                self._spinning = True
            try:
                self.executor.spin_once(timeout_sec=self._SPIN_PERIOD_S)
            except (ExternalShutdownException, ShutdownException):
                return
            except Exception as exc:  # noqa: BLE001 - a callback's error must not stop the spinning
                if self._closing.is_set() or not self.context.ok():
                    return
                # (spin_once re-raises a finished callback's exception here) the test that caused
                # it sees its own failure; the client keeps serving the next tests
                self.spin_errors.append(exc)
                warnings.warn(f"ros test client: a callback raised {exc!r}", RuntimeWarning, stacklevel=1)
            finally:
                with self._pause:
                    self._spinning = False
                    self._pause.notify_all()

    def spinning(self) -> bool:
        """Whether the spin thread still runs (a dead one delivers nothing: say so in a failure)."""
        return self._thread.is_alive()

    @contextmanager
    def paused(self) -> Iterator[None]:
        """Hold the executor between two waits (for up to one spin period) while the body runs."""
        with self._pause:
            self._pausers += 1
            while self._spinning and self._thread.is_alive():
                self._pause.wait(0.1)
        try:
            yield
        finally:
            with self._pause:
                self._pausers -= 1
                self._pause.notify_all()

    def destroy(self, *entities) -> None:
        """Destroy timers, publishers, subscriptions, services, clients and action servers/clients
        of :attr:`node` safely while it spins (see the class docstring)."""
        with self.paused():
            for entity in entities:
                if entity is None:
                    continue
                if isinstance(entity, (ActionClient, ActionServer)):
                    entity.destroy()
                elif isinstance(entity, Timer):
                    entity.cancel()
                    self.node.destroy_timer(entity)
                elif isinstance(entity, Publisher):
                    self.node.destroy_publisher(entity)
                elif isinstance(entity, Subscription):
                    self.node.destroy_subscription(entity)
                elif isinstance(entity, Service):
                    self.node.destroy_service(entity)
                elif isinstance(entity, Client):
                    self.node.destroy_client(entity)
                else:
                    raise TypeError(f"cannot destroy {entity!r}: not an rclpy entity of this client")

    def close(self) -> None:
        self._closing.set()
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)

    def __enter__(self) -> "RosTestClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- graph ------------------------------------------------------------------------------
    def wait_for_node(self, name: str, namespace: str = "/", timeout: float = 15.0) -> None:
        """Wait until a node ``name`` in ``namespace`` is in the graph."""

        def present() -> bool:
            return (name, namespace) in self.node.get_node_names_and_namespaces()

        where = f"{namespace.rstrip('/')}/{name}"
        wait_until(present, timeout, interval=0.05, message=f"node {where} not in the graph within {timeout:.1f} s")

    def wait_for_topic(self, topic: str, timeout: float = 15.0) -> list[str]:
        """Wait until ``topic`` (a full name, e.g. ``/points``) has an endpoint; return its types."""
        full = topic if topic.startswith("/") else "/" + topic

        def types():
            return dict(self.node.get_topic_names_and_types()).get(full)

        message = f"topic {full} not in the graph within {timeout:.1f} s"
        return wait_until(types, timeout, interval=0.05, message=message)

    # -- topics -----------------------------------------------------------------------------
    def publisher(self, msg_type, topic: str, qos: QoSProfile | int = 10):
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscribers(self, publisher, count: int = 1, timeout: float = 15.0) -> None:
        wait_until(
            lambda: publisher.get_subscription_count() >= count,
            timeout,
            message=f"no subscriber on {publisher.topic_name} within {timeout:.1f} s",
        )

    def collector(self, msg_type, topic: str, qos: QoSProfile | int = 10) -> Collector:
        return Collector(self, msg_type, topic, qos)

    # -- services ---------------------------------------------------------------------------
    def client(self, srv_type, name: str):
        return self.node.create_client(srv_type, name)

    def wait_for_service(self, client, timeout: float = 15.0) -> None:
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {client.srv_name} not available within {timeout:.1f} s")

    def call(self, client, request, timeout: float = 10.0):
        """Call a service (waiting for it first) and return the response."""
        self.wait_for_service(client, timeout)
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            client.remove_pending_request(future)
            raise TimeoutError(f"service {client.srv_name} did not answer within {timeout:.1f} s")
        return future.result()

    # -- actions ----------------------------------------------------------------------------
    def action_client(self, action_type, name: str) -> ActionClient:
        return ActionClient(self.node, action_type, name)

    def wait_for_action_server(self, client: ActionClient, timeout: float = 15.0) -> None:
        if not client.wait_for_server(timeout_sec=timeout):
            raise TimeoutError(f"action server {client._action_name} not available within {timeout:.1f} s")

    def _wait_future(self, future, timeout: float, what: str):
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            raise TimeoutError(f"{what} not done within {timeout:.1f} s")
        return future.result()

    def send_goal(self, client: ActionClient, goal, feedback_cb=None, timeout: float = 30.0):
        """Send a goal and wait for its result: ``(accepted, result_response or None)``.

        ``result_response`` has ``.status`` (action_msgs/GoalStatus) and ``.result``.
        """
        self.wait_for_action_server(client, min(timeout, 15.0))
        future = client.send_goal_async(goal, feedback_callback=feedback_cb)
        handle = self._wait_future(future, timeout, "goal acceptance")
        if not handle.accepted:
            return False, None
        result = self._wait_future(handle.get_result_async(), timeout, "goal result")
        return True, result

    def send_goal_handle(self, client: ActionClient, goal, feedback_cb=None, timeout: float = 15.0):
        """Send a goal and return its handle once accepted or rejected (to cancel it, say)."""
        self.wait_for_action_server(client, timeout)
        future = client.send_goal_async(goal, feedback_callback=feedback_cb)
        return self._wait_future(future, timeout, "goal acceptance")

    def wait(self, future, timeout: float = 10.0, what: str = "future"):
        """Wait for any rclpy future spun by this client's executor."""
        return self._wait_future(future, timeout, what)
