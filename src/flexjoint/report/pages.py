"""The HTML pages' one template environment: Jinja2, autoescaped, strict.

Every page flexjoint writes as a file (the reproduction report of
:mod:`flexjoint.report.html`, the identification report of
:mod:`flexjoint.identify.report`) is a ``templates/*.html.j2`` file of this package,
rendered by :func:`render_page`.  The Python side prepares plain data (strings, numbers,
lists, dicts); the template engine escapes every value it prints, so a scenario name,
a title, a column or a warning that holds markup shows as text.  Only markup flexjoint
generates itself (Bokeh's figures and inlined library) is passed as :class:`Markup`.
A name the template uses but the data lacks is an error (``StrictUndefined``), never an
empty cell.  The templates are package data (loaded by :class:`jinja2.PackageLoader`),
so an installed wheel renders the same pages.
"""

from __future__ import annotations

from typing import Any

from markupsafe import Markup

__all__ = ["Markup", "html_env", "render_page"]

_ENV: Any = None


def html_env() -> Any:
    """The :class:`jinja2.Environment` of the HTML pages (built once)."""
    global _ENV
    if _ENV is None:
        import jinja2

        _ENV = jinja2.Environment(
            loader=jinja2.PackageLoader("flexjoint.report", "templates"),
            autoescape=True,
            undefined=jinja2.StrictUndefined,
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=True,
        )
    return _ENV


def render_page(template: str, **values: Any) -> str:
    """The text of the page ``templates/<template>`` filled with ``values``."""
    return html_env().get_template(template).render(**values)
