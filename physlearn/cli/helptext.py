"""Help text as a terminal shows it: the reStructuredText inline markup of the docstrings it is made from, removed.

The subcommands' descriptions are their modules' docstrings, written for the API reference (````physlearn run````,
``:mod:`physlearn.training.active```); ``--help`` prints them through :func:`plain`, so one text serves
both readers without the terminal showing backquotes and roles (:class:`physlearn.cli.main` parsers print their
whole help through :func:`plain`, whichever formatter lays it out).
"""

from __future__ import annotations

import re

#: ``:role:`~pkg.mod.name``` -> ``name`` (the tilde: the last dotted part, as Sphinx shows it); ``:role:`target``` ->
#: ``target``.
_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`(~?)([^`]+)`")
#: ````literal```` and ```interpreted``` -> the text inside.
_LITERAL = re.compile(r"``([^`]+)``|`([^`]+)`")


def _role(match: re.Match) -> str:
    target = match.group(2)
    return target.rsplit(".", 1)[-1] if match.group(1) else target


def plain(text: str) -> str:
    """``text`` without reST inline markup (roles, literals, interpreted text)."""
    text = _ROLE.sub(_role, text)
    return _LITERAL.sub(lambda m: m.group(1) or m.group(2), text)
