"""A cheaper page: Bokeh's and Panel's rework of a page's build, pull and HTML done once (performance only:
:mod:`app.main` installs none of these in stock mode, ``FTC_STOCK=1``).

Private names: ``PropertyDescriptor._get_default``; ``Design._get_modifiers`` and ``state._is_pyodide``;
``HasProps.query_properties_with_values`` with ``HasProps._property_values``, ``._unstable_default_values``
and ``properties(_with_props=True)``; ``panel.io.server.patch_model_css``.
"""
from __future__ import annotations

from bokeh.document import Document


# -- Bokeh's property defaults: a stable default worked out once per model class (a page's build and pull) --
# Bokeh works out an unset property's default on every read (``PropertyDescriptor._get_default``:
# copy, theme lookup through the class's MRO, validation), and a page's build and its pull read
# some 37 000 of them (the walks of the model graph, the serialisation, which reads every
# property before it drops the defaults). A default Bokeh calls stable (``has_unstable_default``
# false: immutable, the same every time) depends only on the model's class unless the document's
# theme sets it, so it is kept per (property, class) and the theme's values still go to Bokeh.

_UNSTABLE, _MISSING = object(), object()


def keep_stable_defaults() -> None:
    """Keep each stable, unthemed property default per model class (idempotent)."""
    from bokeh.core.property.descriptors import PropertyDescriptor

    if getattr(PropertyDescriptor, "_ftc_kept_defaults", None) is not None:
        return
    worked_out = PropertyDescriptor._get_default
    kept: dict[tuple, object] = {}

    def _get_default(self, obj):
        themed = obj.themed_values()
        if themed is None or self.name not in themed:
            key = (self, type(obj))
            value = kept.get(key, _MISSING)
            if value is _MISSING:
                value = worked_out(self, obj)
                kept[key] = _UNSTABLE if self.has_unstable_default(obj) else value
                return value
            if value is not _UNSTABLE:
                return value
        return worked_out(self, obj)

    PropertyDescriptor._get_default = _get_default
    PropertyDescriptor._ftc_kept_defaults = kept


# -- Panel's design modifiers: worked out once per class of viewable and theme (a page's build) ------
# ``Design._get_modifiers`` reads the theme's style sheets (``base_css``, ``css``: param Filename
# parameters, each read a search of the file system through a new ParameterizedFunction) for every
# pane rendered, 260 times a page; the answer depends on the design, the viewable's class, the theme
# (one instance per design and theme, ``Viewable._instantiate_design``) and whether it is served.

def keep_design_modifiers() -> None:
    """Keep ``Design._get_modifiers``'s answers; each caller gets its own copy (idempotent)."""
    from panel.io.state import state
    from panel.theme.base import Design

    if getattr(Design, "_ftc_kept_modifiers", None) is not None:
        return
    worked_out = Design._get_modifiers.__func__
    kept: dict[tuple, tuple[dict, dict]] = {}

    def _get_modifiers(cls, viewable, theme=None, isolated=True):
        served = bool(state.curdoc.session_context) if not state._is_pyodide and state.curdoc else False
        key = (cls, type(viewable), theme, isolated, served)
        if key not in kept:
            kept[key] = worked_out(cls, viewable, theme, isolated)
        modifiers, children = kept[key]
        modifiers = dict(modifiers)                     # callers replace its style sheets in place
        if "stylesheets" in modifiers:
            modifiers["stylesheets"] = list(modifiers["stylesheets"])
        return modifiers, children

    Design._get_modifiers = classmethod(_get_modifiers)
    Design._ftc_kept_modifiers = kept


# -- Bokeh's serialisation: only the values it sends are read (a page's pull, on the event loop) ------
# ``HasProps.query_properties_with_values(include_defaults=False)``, which serialises each model,
# reads every property's value and only then drops those left at their defaults (upstream's own
# TODO). This is upstream's loop with the drop first: the same values for a valid document (where
# no required property is unset) at half the cost of a page's pull.

def serialise_set_values_only() -> None:
    """Read only the values that serialisation keeps (idempotent)."""
    from bokeh.core.has_props import HasProps
    from bokeh.core.property.descriptors import UnsetValueError
    from bokeh.core.property.singletons import Undefined
    from bokeh.core.property.wrappers import PropertyValueContainer

    upstream = HasProps.query_properties_with_values
    if getattr(upstream, "_ftc_set_values_only", False):
        return

    def query_properties_with_values(self, query, *, include_defaults=True, include_undefined=False):
        if include_defaults:
            return upstream(self, query, include_defaults=include_defaults, include_undefined=include_undefined)
        themed = self.themed_values()
        themed_keys = set(themed) if themed is not None else set()
        selected = set(self._property_values) | set(self._unstable_default_values) | themed_keys
        result = {}
        for key in self.properties(_with_props=True):
            if key not in selected or not query(descriptor := self.lookup(key)):
                continue
            try:
                value = descriptor.get_value(self)
            except UnsetValueError:
                if not include_undefined:
                    raise
                value = Undefined
            else:
                if (key not in themed_keys and isinstance(value, PropertyValueContainer)
                        and key in self._unstable_default_values):
                    continue
            result[key] = value
        return result

    query_properties_with_values._ftc_set_values_only = True
    HasProps.query_properties_with_values = query_properties_with_values


# -- Panel's style sheet URLs in a served page: one pass over the document (its HTML, on the loop) ----
# ``server_html_page_for_session`` calls ``patch_model_css`` for each of a page's nine roots, and each
# call walks its root's model graph (``root.select``) to find the style sheets. Here each call is
# given the document's index of models instead (``doc.models``, already up to date); rewriting a URL
# twice leaves it as once.

class _WholeDocument:
    """Stands for a root in ``patch_model_css``: its document, and every model of it as ``select``."""

    def __init__(self, document: Document) -> None:
        self.document = document

    def select(self, selector: dict) -> list:
        return [m for m in self.document.models if isinstance(m, selector["type"])]


def patch_css_from_the_index() -> None:
    """Let Panel's served pages find their style sheets in the document's index (idempotent)."""
    import panel.io.server

    upstream = panel.io.server.patch_model_css
    if getattr(upstream, "_ftc_from_index", False):
        return

    def patch_model_css(root, dist_url: str) -> None:
        upstream(_WholeDocument(root.document) if root.document is not None else root, dist_url)

    patch_model_css._ftc_from_index = True
    panel.io.server.patch_model_css = patch_model_css
