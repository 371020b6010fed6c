"""The surface in a browser and a notebook: the WebGL2 explorer page (:mod:`raymarch.web.page`,
``raymarch export-html``) and its anywidget twin (:mod:`raymarch.web.widget`, with the
``notebook`` extra)."""

from .page import page_config, render_html, write_html

__all__ = ["page_config", "render_html", "write_html"]
