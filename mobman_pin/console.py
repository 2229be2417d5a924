"""What the commands print besides their results: warnings as one line each."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager


def _one_line(message: Warning | str, *args: object, **kwargs: object) -> None:
    print(f"warning: {message}", file=sys.stderr)


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Inside, a warning (an URDF's unphysical inertias) prints as one ``warning:`` line, without a source line."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line
        yield
