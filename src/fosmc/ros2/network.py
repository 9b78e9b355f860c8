"""Where the nodes talk: the environment that keeps DDS on this host, in a domain of its own.

ROS 2 reads its discovery settings from the environment when ``rclpy``
initialises. :func:`localhost_environment` gives the variables that limit
discovery and traffic to the loopback interface (``ROS_AUTOMATIC_DISCOVERY_RANGE
=LOCALHOST``, and ``ROS_LOCALHOST_ONLY=1`` for older distributions) and pick a
domain; :func:`domain_id_for` gives a distinct domain to each of several
concurrent runs (tests, benchmarks), so that they do not hear one another.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

__all__ = ["DOMAIN_IDS", "domain_id_for", "is_localhost", "localhost_environment"]

DOMAIN_IDS = range(1, 102)  # the ids whose ports are valid on Linux, but 0 (everyone's default)


def domain_id_for(index: int, pid: int | None = None) -> int:
    """A domain id in :data:`DOMAIN_IDS` for run ``index`` of process ``pid``.

    Parameters
    ----------
    index : int
        The run's index within its process (a test's number, say).
    pid : int, optional
        The process id (default this process's).

    Returns
    -------
    int
        ``1 + (7 pid + index) mod 101``: distinct for the indices of one process
        (up to 101 of them), and likely distinct between processes.
    """
    pid = os.getpid() if pid is None else int(pid)
    return DOMAIN_IDS[0] + (7 * pid + int(index)) % len(DOMAIN_IDS)


def localhost_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """A copy of ``base`` (default ``os.environ``) with DDS kept on the loopback.

    Parameters
    ----------
    domain_id : int
        The ``ROS_DOMAIN_ID``, in :data:`DOMAIN_IDS`.
    base : mapping, optional
        The environment to start from.

    Returns
    -------
    dict
        The environment, with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``,
        ``ROS_LOCALHOST_ONLY=1``, ``ROS_DOMAIN_ID``, and no static peers.
    """
    if int(domain_id) not in DOMAIN_IDS:
        raise ValueError(f"domain_id must lie in [{DOMAIN_IDS[0]}, {DOMAIN_IDS[-1]}], got "
                         f"{domain_id!r}")  # fmt: skip
    env = dict(os.environ if base is None else base)
    env.pop("ROS_STATIC_PEERS", None)  # peers would be reached beyond the loopback
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_LOCALHOST_ONLY="1",
               ROS_DOMAIN_ID=str(int(domain_id)))  # fmt: skip
    return env


def is_localhost(env: Mapping[str, str] | None = None) -> bool:
    """Whether ``env`` (default ``os.environ``) keeps discovery on this host.

    Parameters
    ----------
    env : mapping, optional
        The environment.

    Returns
    -------
    bool
        True if ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is ``LOCALHOST`` (or, where it
        is not set, ``ROS_LOCALHOST_ONLY`` is 1) and no static peers are set.
    """
    env = os.environ if env is None else env
    if env.get("ROS_STATIC_PEERS"):
        return False
    rng = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    if rng:
        return rng.upper() == "LOCALHOST"
    return env.get("ROS_LOCALHOST_ONLY") == "1"
