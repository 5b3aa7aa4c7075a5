"""What the ROS 2 client scripts of the node tests share (each runs as a process of its own beside the
node, in the test's network namespace, and prints one JSON line the test reads): spinning until a
condition holds, a service call and its time, and an error reported as that JSON line."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy

NO_ANSWER = "the node did not answer in time"


def spin_until(node: Any, cond: Callable[[], bool], wall: float = 30.0, publish: Callable[[], Any] | None = None,
               period: float = 0.02, what: str = NO_ANSWER) -> None:
    """Spin ``node`` (calling ``publish`` before each spin) until ``cond()``; TimeoutError(``what``) after
    ``wall`` s."""
    start = time.monotonic()
    while not cond():
        if time.monotonic() - start > wall:
            raise TimeoutError(what)
        if publish is not None:
            publish()
        rclpy.spin_once(node, timeout_sec=period)


def call_service(node: Any, client: Any, request: Any, wall: float = 30.0, ready_wall: float | None = None,
                 period: float = 0.02, what: str = NO_ANSWER) -> tuple[Any, float]:
    """``(response, s from the call to the answer)`` of ``request`` on ``client`` once it is ready."""
    spin_until(node, client.service_is_ready, wall if ready_wall is None else ready_wall, period=period, what=what)
    start = time.monotonic()
    future = client.call_async(request)
    spin_until(node, future.done, wall, period=period, what=what)
    return future.result(), time.monotonic() - start


def reporting_errors(main: Callable[..., Any], *args: Any) -> None:
    """``main(*args)``; an exception becomes the JSON line ``{"error": ...}`` and exit status 1, so the
    test fails with it rather than with a missing line."""
    try:
        main(*args)
    except Exception as exc:  # noqa: BLE001 - report to the test, which fails with it
        print(json.dumps({"error": repr(exc)}))
        sys.exit(1)
