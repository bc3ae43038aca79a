"""*Copy link*: a button that puts the link of the scenario shown on the clipboard and says so."""
from __future__ import annotations

import panel as pn
import param

from .style import FOCUS_CSS

COPY_LABEL, COPIED_LABEL = "Copy link", "Link copied \u2713"
COPY_CSS = """
:host { display: block; }
.ftc-copy { width: 100%; font: inherit; font-size: var(--bs-btn-font-size, 0.8rem); line-height: 1.5;
            padding: 0.25rem 0.5rem; border: 1px solid #6c757d; border-radius: 0.25rem; background: #f8f9fa;
            color: #212529; cursor: pointer; }
.ftc-copy:hover { background: #e2e6ea; }
.ftc-copied { display: block; font-size: 0.85em; overflow-wrap: anywhere; }
"""


class CopyLink(pn.custom.JSComponent):
    """The *Copy link* button: a click (or Enter, Space) copies this page's address with the query
    :attr:`link` to the clipboard; the button's label and a polite live region below it say
    "Link copied" (or, where the browser allows no copy, give the link to copy by hand).

    The browser's clipboard API needs a secure context (``https``, ``localhost``); a page served
    on the local network over ``http`` copies through a selected text instead.
    """

    link = param.String(default="", doc="The query string of the scenario shown (``Dashboard.link``).")

    _esm = f"""
    export function render({{ model, el }}) {{
      const button = document.createElement("button")
      button.type = "button"
      button.className = "ftc-copy"
      button.textContent = "{COPY_LABEL}"
      const said = document.createElement("span")
      said.className = "ftc-copied"
      said.setAttribute("role", "status")
      said.setAttribute("aria-live", "polite")
      let timer = null
      const copy = async (text) => {{
        try {{
          await navigator.clipboard.writeText(text)
          return true
        }} catch (error) {{}}                      // no clipboard API here (http on the network): a selection
        const area = document.createElement("textarea")
        area.value = text
        area.setAttribute("readonly", "")
        Object.assign(area.style, {{position: "fixed", opacity: "0"}})
        el.append(area)
        area.select()
        let done = false
        try {{ done = document.execCommand("copy") }} catch (error) {{}}
        area.remove()
        button.focus()
        return done
      }}
      button.addEventListener("click", async () => {{
        const url = window.location.origin + window.location.pathname + model.link
        const done = await copy(url)
        button.textContent = done ? "{COPIED_LABEL}" : "{COPY_LABEL}"
        said.textContent = done ? "Link copied to the clipboard" : `Copy this link by hand: ${{url}}`
        clearTimeout(timer)
        if (done) timer = setTimeout(() => {{ button.textContent = "{COPY_LABEL}"; said.textContent = "" }}, 4000)
      }})
      el.append(button, said)
    }}"""

    def __init__(self, **params):
        params.setdefault("stylesheets", [COPY_CSS, FOCUS_CSS])
        super().__init__(**params)
