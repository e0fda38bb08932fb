"""Calling a Dash app's callbacks the way a browser does, through /_dash-update-component, without one.

A module of its own (not conftest.py): test files import it by bare name, and "conftest" names several
files of this suite.
"""

from __future__ import annotations

import json


def callback_body(app, output: str, values: dict, changed: list[str]) -> dict:
    """The JSON a browser posts to /_dash-update-component for the callback of ``app`` whose output id
    contains ``output``; ``values``: {"id.prop": value}; ``changed``: the triggering "id.prop"s."""
    matches = [c for c in app._callback_list if output in c["output"]]
    # "x-range.data" is one callback's whole output and part of another's (an allow_duplicate output).
    matches = [c for c in matches if c["output"] == output] or matches
    assert len(matches) == 1, f"{len(matches)} callbacks match {output!r}"
    cb = matches[0]

    def fill(specs):
        return [{**s, "value": values.get(f"{s['id']}.{s['property']}")} for s in specs]

    outputs = [
        {"id": part.rsplit(".", 1)[0], "property": part.rsplit(".", 1)[1].split("@")[0]}
        for part in cb["output"].strip(".").split("...")
    ]
    return {
        "output": cb["output"],
        "outputs": outputs if len(outputs) > 1 else outputs[0],
        "inputs": fill(cb["inputs"]),
        "state": fill(cb["state"]),
        "changedPropIds": changed,
    }


class CallbackCaller:
    """Calls a registered callback through Dash's own HTTP endpoint, without a browser."""

    def __init__(self, app) -> None:
        self.app = app
        self.client = app.server.test_client()

    def __call__(self, output: str, values: dict, changed: list[str]) -> dict:
        """Arguments as :func:`callback_body`'s. Returns {id: {prop: value}} of the response."""
        body = callback_body(self.app, output, values, changed)
        response = self.client.post("/_dash-update-component", json=body)
        if response.status_code == 204:
            return {}
        assert response.status_code == 200, response.get_data(as_text=True)[-2000:]
        return json.loads(response.get_data(as_text=True))["response"]
