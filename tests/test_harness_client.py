"""The test client itself: it keeps spinning while a test's fakes come and go.

CI (stop 11) lost two tests of test_integration_switching.py three times each: FakeRobot.close()
destroyed its action servers while the client's executor was gathering its wait set, rclpy raised
RCLError ("action server pointer is invalid") in the spin thread, the thread died, and every later
test of the module received nothing. Entities are now destroyed through RosTestClient.destroy().
"""

from __future__ import annotations

import threading

import pytest
from ara_msgs.action import InchwormJump
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from std_msgs.msg import String

from ara_harness import RosTestClient, wait_until


@pytest.fixture
def client():
    c = RosTestClient()
    try:
        yield c
    finally:
        c.close()


def _busy_executor(client):
    # a fast timer keeps the executor waking and regathering its wait set, where the race was
    ticks = []
    timer = client.node.create_timer(0.001, lambda: ticks.append(1))
    return timer, ticks


def test_action_servers_destroyed_while_spinning_leave_the_client_working(client):
    # (with server.destroy() / node.destroy_publisher() instead of client.destroy(), these 1000
    # cycles killed the spin thread with that RCLError in 3 runs of 3, in about 4 s each)
    timer, ticks = _busy_executor(client)
    for i in range(1000):
        server = ActionServer(
            client.node,
            InchwormJump,
            f"harness_jump_{i}",
            lambda goal: InchwormJump.Result(),
            goal_callback=lambda g: GoalResponse.ACCEPT,
            cancel_callback=lambda g: CancelResponse.ACCEPT,
        )
        pub = client.publisher(String, f"harness_topic_{i}")
        client.destroy(server, pub)
    assert client._thread.is_alive(), client.spin_errors
    assert not client.spin_errors
    # ... and it still delivers: a message published now reaches a collector of the same client
    before = len(ticks)
    wait_until(lambda: len(ticks) > before + 5, 5, message="the client's timer stopped: spin thread dead")
    pub = client.publisher(String, "harness_after")
    got = client.collector(String, "harness_after")
    client.wait_for_subscribers(pub)
    pub.publish(String(data="still here"))
    assert got.wait_for(1, timeout=5)[0].data == "still here"
    client.destroy(timer, pub, got.subscription)


def test_a_callback_error_is_recorded_and_spinning_goes_on(client):
    boom = threading.Event()

    def bad_callback(_msg):
        boom.set()
        raise ValueError("a test callback failed")

    pub = client.publisher(String, "harness_bad")
    sub = client.node.create_subscription(String, "harness_bad", bad_callback, 10)
    client.wait_for_subscribers(pub)
    with pytest.warns(RuntimeWarning, match="a test callback failed"):
        pub.publish(String(data="x"))
        assert boom.wait(5)
        wait_until(lambda: client.spin_errors, 5, message="the callback's error was not recorded")
    assert isinstance(client.spin_errors[0], ValueError)
    got = client.collector(String, "harness_good")
    pub2 = client.publisher(String, "harness_good")
    client.wait_for_subscribers(pub2)
    pub2.publish(String(data="ok"))
    assert got.wait_for(1, timeout=5)[0].data == "ok"
    client.destroy(pub, sub, pub2, got.subscription)


def test_destroy_refuses_what_is_not_an_entity(client):
    with pytest.raises(TypeError, match="not an rclpy entity"):
        client.destroy("a string")
