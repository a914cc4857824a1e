"""Reading a YAML file of named scenarios: one parse, no Drake.

PyYAML's safe loader, with three changes: a key given twice in a mapping is refused (naming its
path and both lines) instead of the last one silently winning; ``1e9`` is read as a number, as
YAML 1.2 does (PyYAML's YAML 1.1 wants ``1.0e+9``); a ``!Tag {...}`` mapping is kept as a
:class:`Tagged` dict that remembers its tag (the scenario reader picks a class by it).
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import yaml

from pingpong.exceptions import ScenarioError

__all__ = ["Tagged", "read_scenario_file"]


class Tagged(dict):
    """A YAML mapping with a type tag (``!Launcher {...}``); ``tag`` without the ``!``."""

    tag: str = ""


class _Loader(yaml.SafeLoader):
    """Safe loading; ``!Tag`` mappings kept as :class:`Tagged`; ``1e9`` a float (YAML 1.2)."""


# PyYAML (YAML 1.1) reads a float only with a dot and a signed exponent: 1e9 would be text.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def _construct_tagged(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Tagged:
    out = Tagged(loader.construct_mapping(node, deep=True)
                 if isinstance(node, yaml.MappingNode) else {})
    out.tag = suffix
    return out


_Loader.add_multi_constructor("!", _construct_tagged)


def _repeated_key(node: yaml.Node, path: str, visited: set[int] | None = None) -> str:
    """The first key given twice in one mapping below ``node``, as a message (or empty).

    Each node is walked once (an alias repeats a node; a recursive one would never end).
    """
    visited = set() if visited is None else visited
    if id(node) in visited:
        return ""
    visited.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        return next(filter(None, (_repeated_key(n, f"{path}[{i}]", visited)
                                  for i, n in enumerate(node.value))), "")
    if not isinstance(node, yaml.MappingNode):
        return ""
    seen: dict[str, int] = {}
    for key_node, value_node in node.value:
        # A non-scalar key is refused by the constructor (unhashable); "<<" merges are allowed.
        key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
        where = f"{path}.{key}" if path else str(key)
        if key is not None and key != "<<" and key in seen:
            return (f"{where}: given twice (lines {seen[key] + 1} and "
                    f"{key_node.start_mark.line + 1}); give each field once")
        if key is not None:
            seen[key] = key_node.start_mark.line
        text = _repeated_key(value_node, where, visited)
        if text:
            return text
    return ""


@functools.lru_cache(maxsize=8)
def _parsed(file: str, stamp: float) -> object:
    """The file's data (cached while the file is unchanged: names and scenario, one parse)."""
    del stamp
    try:
        loader = _Loader(Path(file).read_text())
        try:
            node = loader.get_single_node()
            repeated = _repeated_key(node, "") if node is not None else ""
            if repeated:
                raise ScenarioError(f"{file}: {repeated}")
            return loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ScenarioError(f"cannot read scenario file {file}: {err}") from err


def read_scenario_file(file: str | Path) -> dict:
    """The named scenarios of a YAML file, ``{name: mapping or None}`` in file order.

    Parsed once while the file is unchanged (its names and then a scenario read it once).

    Raises:
        ScenarioError: The file cannot be read or parsed, a key is given twice (naming its
            path and lines), or the file is not a mapping of named scenarios.
    """
    path = Path(file)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError as err:
        raise ScenarioError(f"cannot read scenario file {file}: {err}") from err
    data = _parsed(str(path), stamp)
    if not isinstance(data, dict):
        raise ScenarioError(f"{file}: expected named scenarios (a mapping), got "
                            f"{type(data).__name__}")
    return data
