"""The page -> server messages of `imuq view` (docs/VIEW.md), as JSON Schemas: a message is parsed as strict JSON
(no NaN, Infinity, duplicate keys or oversized text) and validated against the schema of the view's mode before
the source sees it; anything else is one error back to the page that sent it."""
from __future__ import annotations

import json
from typing import Any, Dict, List, Tuple

import jsonschema

MAX_MESSAGE_BYTES = 4096  # a command is a few dozen bytes; longer is refused (the WebSocket closes with 1009)


def _cmd(name: str, **props: Dict[str, Any]) -> Dict[str, Any]:
    return {"type": "object", "properties": {"cmd": {"const": name}, **props}, "required": ["cmd", *props],
            "additionalProperties": False}


_MS = {"type": "integer", "minimum": 0, "maximum": 65535}
_T = {"type": "number", "minimum": -1e12, "maximum": 1e12}  # seconds; a huge integer would not convert
_SPEED = {"type": "number", "exclusiveMinimum": 0, "maximum": 100}
LIVE: List[Dict[str, Any]] = [
    {"type": "object", "properties": {"cmd": {"const": "calibrate"}, "ms": _MS}, "required": ["cmd"],
     "additionalProperties": False}]
FILE: List[Dict[str, Any]] = [_cmd("seek", t=_T), _cmd("play"), _cmd("pause"), _cmd("speed", speed=_SPEED)]


class BadCommand(ValueError):
    """A message that is not a command of this view: str() is the one line the page gets back."""


def _no_constant(name: str) -> Any:
    raise BadCommand(f"{name} is not JSON")


def _no_duplicates(pairs: List[Tuple[str, Any]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise BadCommand(f"key {k!r} given twice")
        out[k] = v
    return out


def parse(text: str, mode: str) -> Dict[str, Any]:
    """The command in text for a view in mode 'live' or 'file'; BadCommand (one line) if it is none."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise BadCommand(f"message longer than {MAX_MESSAGE_BYTES} bytes")
    try:
        msg = json.loads(text, parse_constant=_no_constant, object_pairs_hook=_no_duplicates)
    except RecursionError:
        raise BadCommand("not a command: nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, BadCommand
        raise BadCommand(str(exc) if isinstance(exc, BadCommand) else f"not JSON: {exc.msg}") from None
    schemas = LIVE if mode == "live" else FILE
    names = [s["properties"]["cmd"]["const"] for s in schemas]
    if not isinstance(msg, dict):
        raise BadCommand(f"a command is a JSON object {{\"cmd\": ...}}, got {type(msg).__name__}")
    cmd = msg.get("cmd")
    if cmd not in names:
        shown = json.dumps(cmd)[:40] if isinstance(cmd, (str, int, float, bool)) or cmd is None else type(cmd).__name__
        raise BadCommand(f"unknown command {shown} (this view takes {', '.join(names)})")
    schema = schemas[names.index(cmd)]
    err = jsonschema.exceptions.best_match(jsonschema.Draft202012Validator(schema).iter_errors(msg))
    if err is not None:
        where = ".".join(str(p) for p in err.absolute_path)
        raise BadCommand(f"{cmd}: {where + ': ' if where else ''}{err.message[:120]}")
    return msg
