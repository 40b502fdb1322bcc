"""Clean command-line errors: bad input ends a CLI with one line naming the problem."""
from __future__ import annotations

import functools
import sys
from typing import Callable

__all__ = ['cli_errors']

#: errors that mean "bad input" (a config field, a robot name, a file) rather than a bug
INPUT_ERRORS = (ValueError, KeyError, FileNotFoundError)


def cli_errors(prog: str) -> Callable:
    """Decorate a `main(argv) -> int`: an input error prints `prog: message` and returns 2."""
    def wrap(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def run(*args, **kwargs) -> int:
            try:
                return main(*args, **kwargs)
            except INPUT_ERRORS as exc:
                text = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
                print(f'{prog}: error: {text}', file=sys.stderr)
                return 2
        return run
    return wrap
