"""Reading a creature file from disk: pick the format by extension, parse, validate."""

from __future__ import annotations

import json
from collections.abc import Hashable, Mapping
from pathlib import Path
from typing import Literal

import yaml

from creature_tui.config._fields import show
from creature_tui.config._formats import parse_json_creature, parse_yaml_creature
from creature_tui.config._workshop import build_yaml_creature, split_workshop
from creature_tui.config.model import Creature
from creature_tui.errors import ConfigError

Format = Literal["yaml", "json"]
_SUFFIXES: dict[str, Format] = {".yaml": "yaml", ".yml": "yaml", ".json": "json"}
# Guards taken before parsing, so a hostile file costs neither memory nor a RecursionError:
# a real creature file is a few kB and nests a handful of levels.
MAX_FILE_BYTES = 1 << 20  # 1 MiB
MAX_DEPTH = 32


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice (PyYAML would keep the last silently)."""


# libyaml's parser where PyYAML has it (its wheels do): a seventh of the time of a load, which
# every console start and test pays. Its syntax errors say less, so a file that fails is
# parsed again by the pure-Python loader for the message.
class _FastStrictLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """The same loader over libyaml."""


def _mapping_without_duplicates(loader: _StrictLoader, node: yaml.MappingNode) -> object:
    loader.flatten_mapping(node)
    seen: dict[object, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        if isinstance(key, Hashable):
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"{key!s} is given twice (first on line {seen[key]})",
                    key_node.start_mark,
                )
            seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=True)


for _loader in (_StrictLoader, _FastStrictLoader):
    _loader.add_constructor(
        yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
        _mapping_without_duplicates,
    )


def _read_text(path: Path, source: str) -> str:
    try:
        with path.open("rb") as f:
            # Read one byte past the bound: a pipe or /proc file has no size to stat.
            data = f.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise ConfigError([_too_big(source)])
        return data.decode("utf-8")
    except FileNotFoundError:
        raise ConfigError([f"{source}: no such file"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{source}: is a directory, not a creature file"]) from None
    except PermissionError:
        raise ConfigError([f"{source}: permission denied"]) from None
    except UnicodeDecodeError as err:
        raise ConfigError([f"{source}: not UTF-8 text (bad byte at offset {err.start})"]) from None
    except OSError as err:
        raise ConfigError([f"{source}: cannot read: {err.strerror or err}"]) from None


def _too_big(source: str) -> str:
    return (f"{source}: larger than 1 MiB ({MAX_FILE_BYTES:,} bytes), more than any "
            "creature needs (a real file is a few kB); not read")  # fmt: skip


def _too_deep(source: str, line: int) -> ConfigError:
    where = f"line {line}: " if line else ""
    return ConfigError([f"{source}: {where}nested more than {MAX_DEPTH} levels deep "
                        "(a creature file needs a handful); not parsed"])  # fmt: skip


def _check_yaml_depth(text: str, source: str) -> None:
    # PyYAML's parsers keep their own stacks; only building the objects recurses. libyaml
    # scans a flow collection ahead and stops at its own bound (1000 levels) with a syntax
    # error, before the event past ours arrives: count again with the pure-Python parser,
    # which has no bound, so that the pure-Python loader never meets such a file.
    try:
        _count_yaml_depth(text, source, _FastStrictLoader)
    except yaml.YAMLError:
        try:
            _count_yaml_depth(text, source, _StrictLoader)
        except yaml.YAMLError:
            return  # the full parse reports it, with its line and column


def _count_yaml_depth(text: str, source: str, loader: type[yaml.SafeLoader]) -> None:
    depth = 0
    for event in yaml.parse(text, Loader=loader):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                mark = event.start_mark
                raise _too_deep(source, mark.line + 1 if mark is not None else 0)
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _parse_json(text: str, source: str) -> object:
    # Duplicate keys are allowed here: real reference-host files have them (last wins).
    try:
        data = json.loads(text)
    except RecursionError:  # the C decoder counts its depth and stops cleanly
        raise _too_deep(source, 0) from None
    except json.JSONDecodeError as err:
        where = f"line {err.lineno}, column {err.colno}"
        raise ConfigError([f"{source}: {where}: not valid JSON: {err.msg}"]) from None
    if _depth(data) > MAX_DEPTH:
        raise _too_deep(source, 0)
    return data


def _depth(data: object) -> int:
    """How deep lists and mappings nest in parsed JSON (iterative: no recursion to exhaust)."""
    deepest, stack = 0, [(data, 1)]
    while stack and deepest <= MAX_DEPTH:
        node, level = stack.pop()
        if isinstance(node, dict):
            node = list(node.values())
        if isinstance(node, list):
            deepest = max(deepest, level)
            stack.extend((child, level + 1) for child in node)
    return deepest


def _parse_yaml(text: str, source: str) -> object:
    _check_yaml_depth(text, source)
    try:
        return yaml.load(text, Loader=_FastStrictLoader)  # safe: builds no Python objects
    except yaml.YAMLError:
        pass
    try:
        return yaml.load(text, Loader=_StrictLoader)  # for its clearer message
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        what = err.problem or err.context or "syntax error"
        raise ConfigError([f"{source}: {where}not valid YAML: {what}"]) from None
    except yaml.YAMLError as err:
        raise ConfigError([f"{source}: not valid YAML: {err}"]) from None


def format_of(path: str | Path) -> Format | None:
    """ "json" or "yaml" by file extension, or None for any other extension."""
    return _SUFFIXES.get(Path(path).suffix.lower())


def load_creature(path: str | Path) -> Creature:
    """Read, parse and validate one creature file (.yaml/.yml ours, .json the reference's).

    Raises ConfigError listing every problem, one message each, naming the file (as
    given), the motor and the field.
    """
    source = str(path)
    fmt = format_of(path)
    if fmt is None:
        raise ConfigError(
            [f"{source}: unknown file type: creature files end in .yaml, .yml or .json"]
        )
    text = _read_text(Path(path), source)
    data = _parse_json(text, source) if fmt == "json" else _parse_yaml(text, source)
    return parse_creature(data, source, fmt)


def parse_creature(data: object, source: str, fmt: Format | None = None) -> Creature:
    """Validate already-parsed data (a dict, as json.load or yaml.safe_load give it).

    `fmt` defaults to the format `source`'s extension names, else our YAML shape.
    Raises ConfigError listing every problem.
    """
    shape = fmt or format_of(source) or "yaml"
    if data is None:
        raise ConfigError([f"{source}: the file is empty"])
    if not isinstance(data, Mapping):
        raise ConfigError(
            [f"{source}: the top level must be a mapping of fields, not {show(data)}"]
        )
    if shape == "json":
        return parse_json_creature(data, source)
    own, workshop = split_workshop(data)  # poses, animations, controls: config/_workshop.py
    return build_yaml_creature(own, workshop, source, parse_yaml_creature)
