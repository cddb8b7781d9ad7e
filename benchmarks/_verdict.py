"""The last lines of every benchmark: one MISSED line per missed target, and its exit status."""

from __future__ import annotations


def verdict(checks: list[tuple[bool, str]]) -> int:
    """checks: (met, what was measured against what) per target. Prints a MISSED line for each
    target missed, or that all were met; returns the exit status (0 all met, 1 otherwise)."""
    missed = [what for met, what in checks if not met]
    for what in missed:
        print(f"  MISSED: {what}")
    if not missed:
        print("  targets met")
    return 1 if missed else 0
