"""Config loading and validation against the workflow's JSON schemas.

The schema is split by config section: ``workflow/schemas/config.schema.yaml`` describes the top
level and names, for each section, the file holding that section's schema (``$section``). Every
key has a ``default``; validation fills the defaults in place, so the config a job sees is complete.
An unknown key, a wrong type or an out-of-range value raises :class:`ConfigError` naming the key.
"""

from __future__ import annotations

import copy
import functools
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
    grip = config.get("gripper", {})
    if grip.get("grip_force", 0.0) > grip.get("max_force", float("inf")):  # beyond what one schema can say
        raise ConfigError(
            f"invalid config:\n  key 'gripper.grip_force': {grip['grip_force']} exceeds gripper.max_force "
            f"{grip['max_force']} (N, the largest squeeze the gripper can apply)"
        )
    return config


@functools.cache
def _schema_defaults() -> dict:
    return validate({})


def defaults(*path: str) -> dict:
    """A fresh copy of the schemas' defaults (the validated empty config) at ``path``, e.g.
    ``defaults("vgn", "tsdf")``: the library's defaults are these, so the schemas are their only
    source and a key's default is written once."""
    node = _schema_defaults()
    for key in path:
        node = node[key]
    return copy.deepcopy(node)


# the network section's keys that are the workflow's (which variants, where, the scaling curve, the
# force head), not the bridge network's training
NETWORK_WORKFLOW_KEYS = ("variants", "device", "scaling", "force_head")

# simulation keys that shape the convex decomposition (the rest shape the trial); a changed trial
# setting must never decompose a mesh again
DECOMPOSITION_KEYS = (
    "coacd_threshold",
    "coacd_max_hulls",
    "coacd_resolution",
    "coacd_mcts_iterations",
    "coacd_mcts_nodes",
    "coacd_mcts_max_depth",
    "coacd_merge",
    "coacd_preprocess_mode",
    "convex_tolerance",
)


def stage_params(config: dict) -> dict:
    """The params several stages share, built once from a validated whole config: ``label`` (the
    labeller's, with gravity), ``simulation`` (the trials', with gravity), ``decomposition`` (its
    own keys only) and ``contact_graspnet`` (the network's settings, without the workflow's object
    cap)."""
    grasps, sim = config["grasps"], config["simulation"]
    return {
        "label": {k: v for k, v in grasps.items() if k not in ("n_points", "n_figures")}
        | {"gravity": config["gravity"]},
        "simulation": sim | {"gravity": config["gravity"]},
        "decomposition": {k: sim[k] for k in DECOMPOSITION_KEYS},
        "contact_graspnet": {k: v for k, v in config["evaluation"]["contact_graspnet"].items() if k != "max_objects"},
    }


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


def reference(schema: dict | None = None) -> str:
    """Markdown describing every key of the config (``config/README.md``): the top-level keys, then
    one table per section, each key with its type, default, allowed values and description, all
    read from the schemas, so the reference cannot drift from what validation accepts."""
    schema = load_schema() if schema is None else schema
    lines = [
        "# Configuration reference",
        "",
        "<!-- generated from workflow/schemas/ by `python scripts/config_reference.py`; do not edit -->",
        "",
        "The workflow reads `config.yaml` at the repository root (pass more files with `--configfile`; they",
        "merge over it key by key) and validates it against `workflow/schemas/` before any job runs: an",
        "unknown key, a wrong type or an out-of-range value stops the run naming the key, and every",
        "key left out takes the default below. Sizes of the default run and of the paper's scale are in",
        "`config.yaml` and `configs/`; `tests/ten_objects.yaml` is the CI subset.",
        "",
        " ".join((schema.get("description") or "").split()),
        "",
    ]
    sections = {k: v for k, v in schema["properties"].items() if v.get("type") == "object"}
    top = {k: v for k, v in schema["properties"].items() if k not in sections}
    lines += _key_table(top, "")
    for name, section in sections.items():
        lines += ["", f"## `{name}`", ""]
        if section.get("description"):
            lines += [" ".join(section["description"].split()), ""]
        lines += _key_table(section.get("properties", {}), f"{name}.")
    return "\n".join(lines) + "\n"


def _key_table(properties: dict, prefix: str) -> list[str]:
    rows = ["| key | type | default | allowed | description |", "|---|---|---|---|---|"]
    for key, node in _leaves(properties, prefix):
        rows.append(
            f"| `{key}` | {_type(node)} | {_default(node)} | {_allowed(node)} | "
            f"{' '.join((node.get('description') or '').split()).replace('|', '/')} |"
        )
    return rows


def _leaves(properties: dict, prefix: str):
    """(dotted key, schema) of every non-object key, objects' keys in place of the object."""
    for key, node in properties.items():
        if node.get("type") == "object" and node.get("properties"):
            yield from _leaves(node["properties"], f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", node


def _type(node: dict) -> str:
    kind = node.get("type", "any")
    kind = " or ".join(kind) if isinstance(kind, list) else kind
    if kind == "array" and isinstance(node.get("items"), dict) and "type" in node["items"]:
        kind = f"array of {node['items']['type']}"
    return kind


def _default(node: dict) -> str:
    if "default" not in node:
        return ""
    text = yaml.safe_dump(node["default"], default_flow_style=True, width=10_000).strip()
    text = text.removesuffix("...").strip()
    return f"`{text}`".replace("|", "/")


def _allowed(node: dict) -> str:
    enum = node.get("enum") or (node.get("items") or {}).get("enum")
    if enum:
        return ", ".join(f"`{v}`" for v in enum)
    bounds = []
    for word, sign in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<")):
        if word in node:
            bounds.append(f"{sign} {node[word]}")
    return ", ".join(bounds)
