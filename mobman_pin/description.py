"""Deprecated alias of :mod:`mobman_pin.dynamics.description` (kept for one release)."""

from ._deprecated import alias

if __name__ == "__main__":  # the old command, python -m mobman_pin.description render
    import sys

    from .dynamics.description import main

    sys.exit(main())
alias(__name__)
