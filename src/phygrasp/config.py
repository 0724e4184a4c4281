"""Config loading and validation against the workflow's JSON schemas.

The schema is split by config section: ``workflow/schemas/config.schema.yaml`` describes the top
level and names, for each section, the file holding that section's schema (``$section``). Every
key has a ``default``; validation fills the defaults in place, so the config a job sees is complete.
An unknown key, a wrong type or an out-of-range value raises :class:`ConfigError` naming the key.
"""

from __future__ import annotations

import copy
from pathlib import Path

import jsonschema
import yaml

SCHEMA_DIR = Path(__file__).resolve().parents[2] / "workflow" / "schemas"


class ConfigError(ValueError):
    """A config value the schema refuses; the message names the key path."""


def load_schema(schema_dir: Path = SCHEMA_DIR) -> dict:
    """The full schema, with each section's file inlined in place of its ``$section`` marker."""
    schema_dir = Path(schema_dir)
    schema = yaml.safe_load((schema_dir / "config.schema.yaml").read_text())
    for key, prop in schema["properties"].items():
        if "$section" in prop:
            schema["properties"][key] = yaml.safe_load((schema_dir / prop["$section"]).read_text())
    return schema


def _fill_defaults(validator_class):
    """A validator that writes schema defaults into the instance before validating it."""
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, sub in properties.items():
                if "default" in sub and name not in instance:
                    instance[name] = copy.deepcopy(sub["default"])
                elif sub.get("type") == "object" and name not in instance:
                    instance[name] = {}  # so nested defaults fill in too
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


_Validator = _fill_defaults(jsonschema.Draft202012Validator)


def _key_path(error: jsonschema.ValidationError) -> str:
    path = ".".join(str(p) for p in error.absolute_path)
    if error.validator == "additionalProperties":
        extra = sorted(set(error.instance) - set(error.schema.get("properties", {})))
        path = ".".join(filter(None, [path, *extra]))
        return f"unknown key '{path}'"
    if error.validator == "required":
        return f"missing key in '{path or '<top>'}'"
    return f"key '{path or '<top>'}'"


def validate(config: dict, schema_dir: Path = SCHEMA_DIR) -> dict:
    """Fill defaults into ``config`` (in place) and check it; returns it, or raises ConfigError."""
    validator = _Validator(load_schema(schema_dir))
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        lines = [f"{_key_path(e)}: {e.message}" for e in errors]
        raise ConfigError("invalid config:\n  " + "\n  ".join(lines))
    return config


def load(path: Path, *overrides: Path, schema_dir: Path = SCHEMA_DIR) -> dict:
    """Read ``path`` (then each override file, merged on top, as Snakemake does) and validate."""
    config = yaml.safe_load(Path(path).read_text()) or {}
    for extra in overrides:
        merge(config, yaml.safe_load(Path(extra).read_text()) or {})
    return validate(config, schema_dir)


def merge(base: dict, update: dict) -> dict:
    """Recursively merge ``update`` into ``base`` (dicts merge, everything else replaces)."""
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = value
    return base
