"""Reading a JSON or YAML document a user points GBC at, with one-line errors that name the file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from .errors import GBCError


def read_document(
    path: str | Path, what: str, error: type[GBCError] = GBCError, json_format: bool | None = None
) -> Any:
    """The parsed content of a JSON or YAML (read safely) file: JSON when ``json_format``, or by
    default when the name ends in ``.json``; ``what`` names the document in the messages."""
    p = Path(path)
    is_json = p.suffix.lower() == ".json" if json_format is None else json_format
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise error(f"{p}: the {what} is not UTF-8 text") from None
    try:
        return json.loads(text) if is_json else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise error(f"{p}: the {what} is not valid {'JSON' if is_json else 'YAML'}: {exc}") from None
