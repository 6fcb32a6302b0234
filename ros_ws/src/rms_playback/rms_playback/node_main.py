"""The ``main`` of every rms node: init, spin until Ctrl-C / SIGTERM, clean up."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node


def run_node(
    name: str,
    factory: Callable[[], Node],
    *,
    executor: Callable[[], Executor],
    errors: tuple[type[BaseException], ...],
    args: list[str] | None = None,
    destroy: Callable[[Node], None] = Node.destroy_node,
) -> int:
    """Create a node, spin it until Ctrl-C / SIGTERM, and always destroy it and shut down.

    Args:
        name: the executable's name, prefixed to error messages.
        factory: creates the node (after ``rclpy.init``).
        executor: creates the executor to spin on.
        errors: exceptions that mean bad input (printed as one line, exit code 1).
        args: command-line arguments for ``rclpy.init``.
        destroy: how to destroy the node (default ``destroy_node()``).

    Returns:
        The exit code: 0, or 1 after one of ``errors``.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        spinner = executor()
        spinner.add_node(node)
        spinner.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 1
    finally:
        if node is not None:
            destroy(node)
        rclpy.try_shutdown()
    return 0


__all__ = ["run_node"]
