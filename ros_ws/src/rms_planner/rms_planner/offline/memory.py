"""How much memory a solve needs, estimated before anything is allocated.

A long reference makes a large NLP: IPOPT with MUMPS holds the KKT matrix and its
factors, ``riccati`` its stage blocks (Hessian, Jacobian, Riccati matrices), FATROP its
stage matrices, CasADi the expanded functions. Measured here (peak resident memory of the
process during the plan, ``bench``'s ``peak_rss_mb``): about 1-2.7 kB per NLP variable
for IPOPT (overtaking 12 / 24 / 48 s, thesis and vestibular cost, 28 k to 172 k
variables) and 2.7 kB per variable at 1.4 M variables (the 600 s ride: 3.6 GB); 1.8 kB
for ``riccati`` there (2421 MB; its peak comes during the iterations, not while the NLP
and its stage structure are built). One estimate serves all solvers.
:func:`check_memory` refuses a plan whose estimate, at :data:`BYTES_PER_VARIABLE`, exceeds
the memory the system has available, with a message that says how long a reference fits,
instead of letting the process be killed half-way.
"""

from __future__ import annotations

from pathlib import Path

from rms_planner.errors import OptionsError

BYTES_PER_VARIABLE = 4096
"""Estimated peak memory per NLP variable (above the measured 1-3 kB: a margin), bytes."""

BASE_BYTES = 512 * 2**20
"""Memory a plan needs besides the NLP (Python, CasADi, Pinocchio, the compiled library)."""


def available_memory_bytes(meminfo: str | Path = "/proc/meminfo") -> int | None:
    """The memory the system can give without swapping (``MemAvailable``), or None.

    Args:
        meminfo: the kernel's memory report (Linux).

    Returns:
        Bytes, or None where the report is missing or has no ``MemAvailable``.
    """
    try:
        text = Path(meminfo).read_text(encoding="ascii")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            parts = line.split()
            return int(parts[1]) * 1024 if len(parts) >= 2 and parts[1].isdigit() else None
    return None


def estimated_bytes(n_variables: int) -> int:
    """The estimated peak memory of a solve with ``n_variables`` NLP variables, bytes."""
    return BASE_BYTES + BYTES_PER_VARIABLE * int(n_variables)


def check_memory(n_variables: int, *, n_samples: int, available_bytes: int | None = None) -> None:
    """Refuse a solve that would not fit in memory (module docstring).

    Args:
        n_variables: the NLP's variables.
        n_samples: the reference's samples (for the message).
        available_bytes: the memory available; None reads ``/proc/meminfo`` (no check
            where the system does not say).

    Raises:
        OptionsError: naming the reference, its length, the estimate and what is
            available.
    """
    available = available_memory_bytes() if available_bytes is None else available_bytes
    if available is None:
        return
    need = estimated_bytes(n_variables)
    if need <= available:
        return
    fits = max(int((available - BASE_BYTES) / BYTES_PER_VARIABLE * n_samples / n_variables), 0)
    gib = 2.0**30
    msg = (
        f"reference: {n_samples} samples make {n_variables} NLP variables, about "
        f"{need / gib:.1f} GiB to solve, but only {available / gib:.1f} GiB are available; "
        f"plan at most about {fits} samples ({fits * 0.012:.0f} s) at a time"
    )
    raise OptionsError(msg)


__all__ = [
    "BASE_BYTES",
    "BYTES_PER_VARIABLE",
    "available_memory_bytes",
    "check_memory",
    "estimated_bytes",
]
