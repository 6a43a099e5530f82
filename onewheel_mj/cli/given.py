"""Which options the command line named: an option typed at its default value is still given.

argparse fills every option it was not given with its default, so a check such as "--timestep
applies to --backend mujoco only" cannot tell ``--timestep 0.001`` (the default, typed) from
no ``--timestep`` at all by looking at the values. :func:`parse` makes every action of the
parser and of its subcommands note its ``dest`` when argparse calls it, which it does only for
what the command line names, and returns the namespace with those dests in ``args.given``.
"""

from __future__ import annotations

import argparse

_given: set[str] = set()  # what the parse under way has seen (one parse at a time)
_classes: dict[type, type] = {}


def _noting(cls: type) -> type:
    """``cls`` whose call first notes its dest (one subclass per action class)."""
    if cls not in _classes:
        def __call__(self, parser, namespace, values, option_string=None):
            _given.add(self.dest)
            return cls.__call__(self, parser, namespace, values, option_string)

        _classes[cls] = type(f"Noting{cls.__name__}", (cls,), {"__call__": __call__})
    return _classes[cls]


def _note_all(parser: argparse.ArgumentParser) -> None:
    for action in parser._actions:
        if not type(action).__name__.startswith("Noting"):
            action.__class__ = _noting(type(action))
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _note_all(sub)


def parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """``parser.parse_args(argv)`` with ``args.given``: the dests the command line named."""
    _note_all(parser)
    _given.clear()
    args = parser.parse_args(argv)
    args.given = frozenset(_given)
    return args


def named(args: argparse.Namespace, dest: str, default_differs: bool) -> bool:
    """Whether ``dest`` was on the command line: from ``args.given`` when the namespace came
    from :func:`parse`; else (a namespace built in code) whether its value differs from the
    default, ``default_differs``."""
    given = getattr(args, "given", None)
    return default_differs if given is None else dest in given
