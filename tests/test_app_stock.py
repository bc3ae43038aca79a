"""Stock mode (``FTC_STOCK=1``, app/stock.py): the page with none of app.compat's performance patches and no
pool; the fences that the page's behaviour needs stay. The browser suite's ``stock`` tests (``pytest --stock``)
check the features in that mode."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.stock import STOCK_ENV, stock_mode

ROOT = Path(__file__).resolve().parents[1]

UPSTREAM_UNTOUCHED = """
import runpy
from bokeh.core.has_props import HasProps
from bokeh.core.property.descriptors import PropertyDescriptor
from bokeh.server.session import ServerSession
from bokeh.settings import settings
import panel.io.resources, panel.io.server
from panel.io.application import Application
from panel.io.server import DocHandler
from panel.theme.base import Design
import importlib
patch_doc = importlib.import_module("bokeh.protocol.messages.patch_doc")
upstream = {"get": DocHandler.get, "pull": ServerSession.pull, "init": Application.initialize_document,
            "default": PropertyDescriptor._get_default, "query": HasProps.query_properties_with_values,
            "modifiers": Design._get_modifiers, "css": panel.io.server.patch_model_css,
            "mathjax": panel.io.resources._panel_use_mathjax, "refs": patch_doc.Serializer}
runpy.run_path("app/main.py", run_name="__main__")
now = {"get": DocHandler.get, "pull": ServerSession.pull, "init": Application.initialize_document,
       "default": PropertyDescriptor._get_default, "query": HasProps.query_properties_with_values,
       "modifiers": Design._get_modifiers, "css": panel.io.server.patch_model_css,
       "mathjax": panel.io.resources._panel_use_mathjax, "refs": patch_doc.Serializer}
patched = sorted(k for k in upstream if now[k] != upstream[k])
import panel as pn
from app.compat import KeptStyleSheets, NoDebounce
from app.widgets import HTML, ReleaseSlider
print("patched:", ",".join(patched), "validated:", settings.perform_document_validation(),
      "diagnosed:", settings.perform_error_diagnostics(),
      "slider:", issubclass(ReleaseSlider, NoDebounce), "text:", issubclass(HTML, KeptStyleSheets))
"""


def main_py(stock: str) -> str:
    """What running app/main.py, in a process of its own with ``FTC_STOCK=stock``, patched."""
    done = subprocess.run([sys.executable, "-c", UPSTREAM_UNTOUCHED], capture_output=True, text=True,
                          timeout=300, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT), STOCK_ENV: stock})
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().splitlines()[-1]


def test_stock_mode_installs_no_performance_patch_and_the_default_installs_each():
    assert main_py("1") == ("patched:  validated: True diagnosed: True slider: False "
                            "text: True")                    # text: not only performance
    assert main_py("0") == ("patched: css,default,get,init,mathjax,modifiers,pull,query,refs validated: False "
                            "diagnosed: False slider: True text: True")


@pytest.mark.parametrize("value, stock", [("", False), ("0", False), ("1", True), (" 1 ", True)])
def test_stock_mode_is_read_from_ftc_stock(value, stock):
    assert stock_mode({STOCK_ENV: value}) is stock
    assert stock_mode({}) is False


@pytest.mark.parametrize("value", ["yes", "2", "true"])
def test_any_other_ftc_stock_is_refused_by_name_with_the_allowed_values(value):
    with pytest.raises(ValueError, match=r"FTC_STOCK = .* is not allowed: it must be 0 .* or 1"):
        stock_mode({STOCK_ENV: value})
