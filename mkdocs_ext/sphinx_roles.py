"""A griffe extension for the API reference (mkdocs.yml): the docstrings name objects with Sphinx roles
(``:func:`check_path```, ``:class:`~a.b.C```), which Markdown would print with the role's name in front;
this turns each into the code span of its target (the last part after ``~``, as Sphinx shows it), before
mkdocstrings renders the docstring. Only the site reads it; the package never imports it."""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc|const):`(~?)([^`<]*?)\s*(?:<([^`>]+)>)?`")


def _code(m: re.Match) -> str:
    tilde, text, target = m.group(1), m.group(2), m.group(3)
    if target is not None and text:  # :role:`text <target>`
        return f"`{text}`"
    name = target or text
    return f"`{name.rsplit('.', 1)[-1] if tilde else name}`"


def plain(text: str) -> str:
    """``text`` with every Sphinx role replaced by the code span of its target."""
    return ROLE.sub(_code, text)


class SphinxRoles(griffe.Extension):
    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
