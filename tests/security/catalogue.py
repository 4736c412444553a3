"""Every route of the app, read from its OpenAPI schema (and its websocket routes from the
router), each turned into one well-formed request aimed at a victim's ids: the request the
victim's own page would send, so that a refusal is the access check's and not a 422 of a
malformed body. A route added later is covered without a line here."""

from __future__ import annotations

from dataclasses import dataclass
from urllib.parse import quote

from fastapi.routing import APIRoute
from starlette.routing import WebSocketRoute

METHODS = ("get", "post", "put", "patch", "delete")
SESSION_FIELDS = ("session_id", "reuse_from")
"""Path parameters and body fields that name a session."""


@dataclass
class Call:
    method: str          # GET, POST, ..., or WS
    template: str        # /api/sessions/{session_id}
    url: str
    kwargs: dict
    aims: bool
    """It names one of the victim's ids (in its path or its body)."""
    protected: bool
    """The schema says it needs a credential (an OpenAPI security requirement)."""

    @property
    def name(self) -> str:
        return f"{self.method} {self.template}"

    @property
    def changes(self) -> bool:
        return self.method not in ("GET", "HEAD")


@dataclass
class Victim:
    name: str
    session: dict
    word: bytes
    archive: bytes

    def path_value(self, param: str) -> str:
        if param == "session_id":
            return self.session["id"]
        if param in ("n", "step"):
            return "0"  # the step with a recording
        return "1"      # e.g. a link id: the first one made


def calls(app, victim: Victim) -> list[Call]:
    spec = app.openapi()
    found = []
    for template, item in spec["paths"].items():
        for method in METHODS:
            if method not in item:
                continue
            op = item[method]
            params = [p for p in op.get("parameters", []) if p.get("in") == "path"]
            url = template
            for p in params:
                url = url.replace("{" + p["name"] + "}", quote(victim.path_value(p["name"]), safe=""))
            kwargs, body_aims = _body(spec, op, victim)
            query = {p["name"]: _value(spec, p["name"], p.get("schema", {}), victim)[0]
                     for p in op.get("parameters", []) if p.get("in") == "query" and p.get("required")}
            if query:
                kwargs["params"] = query
            found.append(Call(method.upper(), template, url, kwargs,
                              aims=bool(params) or body_aims, protected=bool(op.get("security"))))
    for path, route in routes(app):  # what the schema does not show: websockets, the scene page
        if isinstance(route, WebSocketRoute):
            methods = ["WS"]
        elif isinstance(route, APIRoute) and not route.include_in_schema:
            methods = sorted(route.methods - {"HEAD"})
        else:
            continue
        url = path
        for param in route.param_convertors:
            url = url.replace("{" + param + "}", quote(victim.path_value(param), safe=""))
        found += [Call(m, path, url, {}, aims="{" in path, protected=True) for m in methods]
    return found


def routes(app):
    """(path, route) of every route of the app, through FastAPI's included routers."""
    def walk(items):
        for r in items:
            if hasattr(r, "effective_candidates"):
                more = r.effective_candidates
                yield from walk(more() if callable(more) else more)
            elif hasattr(r, "original_route"):
                yield (r.path or r.frontend_prefix + r.original_route.path), r.original_route
            else:
                yield getattr(r, "path", ""), r
    return list(walk(app.routes))


def _deref(spec: dict, schema: dict) -> dict:
    while "$ref" in schema:
        node = spec
        for part in schema["$ref"].lstrip("#/").split("/"):
            node = node[part]
        schema = node
    return schema


def _value(spec: dict, name: str, schema: dict, victim: Victim) -> tuple[object, bool]:
    """(a value the victim's page would send for this field, whether it names the victim)."""
    schema = _deref(spec, schema)
    if name in SESSION_FIELDS:
        return victim.session["id"], True
    known = {"step": victim.session["step"], "frame": "feedback", "modality": "both",
             "button": "correct", "name": "renamed by an attacker", "label": "an attacker's", "password": "not the password",
             "username": victim.name, "token": "a-forged-token-" + "x" * 28, "keep_audio": False}
    if name in known:
        return known[name], False
    for choice in schema.get("anyOf", []) + schema.get("oneOf", []):
        choice = _deref(spec, choice)
        if choice.get("type") != "null":
            return _value(spec, name, choice, victim)
    if "default" in schema and schema["default"] is not None:
        return schema["default"], False
    if "enum" in schema:
        return schema["enum"][0], False
    kind = schema.get("type")
    if kind == "integer":
        return int(schema.get("minimum", 0)), False
    if kind == "number":
        return float(schema.get("minimum", 0)), False
    if kind == "boolean":
        return False, False
    if kind == "array":
        return [], False
    if kind == "object":
        return {}, False
    return "x", False


def _body(spec: dict, op: dict, victim: Victim) -> tuple[dict, bool]:
    content = op.get("requestBody", {}).get("content", {})
    for media in ("application/json", "multipart/form-data", "application/x-www-form-urlencoded"):
        if media not in content:
            continue
        schema = _deref(spec, content[media].get("schema", {}))
        fields, aims, files = {}, False, {}
        required = set(schema.get("required", []))
        for name, prop in schema.get("properties", {}).items():
            prop = _deref(spec, prop)
            if prop.get("format") == "binary" or prop.get("contentMediaType"):
                data = victim.archive if name == "archive" else victim.word
                files[name] = (f"{name}.bin", data, "application/octet-stream")
                continue
            if name not in required and name not in SESSION_FIELDS and name not in ("button", "name"):
                continue
            fields[name], named = _value(spec, name, prop, victim)
            aims = aims or named
        if media == "application/json":
            return {"json": fields}, aims
        kwargs = {"data": {k: str(v) for k, v in fields.items()}}
        if files:
            kwargs["files"] = files
        return kwargs, aims
    return {}, False
