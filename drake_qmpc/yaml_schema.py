"""Checking parsed YAML against a schema's type hints, and reading YAML mapping files.

Drake's ``yaml_load_typed`` loads a file into a dataclass (or a bound config struct) but its
errors name neither the file nor the field's full path. Before loading, :func:`check_yaml`
walks the parsed YAML against the schema's type hints with the loader's own conversion rules,
so that a wrong key or value is one line such as ``mpc.horizon: expected an integer, got
'ten'``. The scenario (:mod:`drake_qmpc.scenario`), the robot YAML
(:mod:`drake_qmpc.robots.spec`) and the studies' grids all use it.
"""

import dataclasses
import re
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load

from drake_qmpc.errors import ConfigError

__all__ = ["check_yaml", "duplicate_key", "fields_of", "merged", "read_mapping_file",
           "read_text_file", "read_yaml_mapping", "show"]

_NONE = type(None)


def fields_of(schema: type) -> dict[str, object] | None:
    """Field name -> type of a dataclass, or of a bound Drake config struct (its
    ``__fields__``, as Drake's YAML loader reads it); None for other types."""
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if fields is not None and isinstance(schema, type):
        return {f.name: f.type for f in fields}
    return None


def show(value) -> str:
    """A YAML value as the user wrote it, short."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        tag = value.get("_tag")
        return f"a mapping tagged {tag}" if tag else "a mapping"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _describe(schema, plural: bool = False) -> str:
    """How a type reads in an error message: 'an integer', 'a list of numbers', ..."""
    names = {bool: ("true or false", "booleans"), int: ("an integer", "integers"),
             float: ("a number", "numbers"), str: ("a string", "strings")}
    if schema in names:
        return names[schema][plural]
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin in (list, typing.List):  # noqa: UP006
        return "lists" if plural else f"a list of {_describe(args[0], plural=True)}"
    if origin in (dict, typing.Dict):  # noqa: UP006
        return "mappings" if plural else f"a mapping of names to {_describe(args[1], True)}"
    if origin in (typing.Union, types.UnionType):
        options = [a for a in args if a is not _NONE]
        text = " or ".join(_describe(a, plural) for a in options)
        return text + (" or null" if _NONE in args else "")
    if fields_of(schema) is not None:
        return "mappings" if plural else f"a mapping (the fields of {schema.__name__})"
    return getattr(schema, "__name__", str(schema))


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _check_primitive(value, schema) -> bool:
    """Whether Drake's loader accepts ``value`` for a field of type ``schema`` (the rules of
    ``pydrake.common.yaml``: int -> float, an integral float -> int, a numeric string
    -> a number, 'true'/'false' -> bool; nothing else converts)."""
    kind = type(value)
    if kind is schema:
        return True
    if schema is float and kind is int:
        return True
    if schema is int and kind is float:
        return value.is_integer()
    if schema in (float, int) and kind is str:
        try:
            schema(value)
        except ValueError:
            return False
        return True
    if schema is bool and kind is str:
        return value in ("true", "false")
    return False


def check_yaml(value, schema, path: str = "") -> str | None:
    """The first place where parsed YAML does not fit a schema, or None if it fits.

    Args:
        value: the parsed YAML (``pydrake.common.yaml.yaml_load``: tags as ``_tag`` keys).
        schema: the type it is loaded into (a dataclass, a bound Drake config struct,
            ``list[T]``, ``dict[str, T]``, ``T | None``, a tagged union, a primitive).
        path: where ``value`` sits, e.g. ``mpc.qp`` (empty at the top level).

    Returns:
        A message ``PATH: what was expected, got what`` (or ``PATH: unknown key (known:
        ...)``), or None.
    """
    where = path or "the file"
    if schema in (bool, int, float, str):
        if _check_primitive(value, schema):
            return None
        return f"{where}: expected {_describe(schema)}, got {show(value)}"
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin in (typing.Union, types.UnionType):
        if value is None and _NONE in args:
            return None
        options = [a for a in args if a is not _NONE]
        if len(options) == 1:
            return check_yaml(value, options[0], path)
        return _check_tagged(value, options, path)
    if origin in (list, typing.List):  # noqa: UP006
        if not isinstance(value, list):
            return f"{where}: expected {_describe(schema)}, got {show(value)}"
        for i, item in enumerate(value):
            problem = check_yaml(item, args[0], f"{path}[{i}]")
            if problem:
                return problem
        return None
    if origin in (dict, typing.Dict):  # noqa: UP006
        if not isinstance(value, dict) or "_tag" in value:
            return f"{where}: expected {_describe(schema)}, got {show(value)}"
        for key, item in value.items():
            problem = check_yaml(item, args[1], _join(path, str(key)))
            if problem:
                return problem
        return None
    fields = fields_of(schema)
    if fields is None:
        return None  # a type Drake's loader handles on its own (Path, ndarray)
    if not isinstance(value, dict):
        return f"{where}: expected {_describe(schema)}, got {show(value)}"
    if "_tag" in value:
        return f"{where}: unexpected tag {value['_tag']} (this field is always a " \
               f"{schema.__name__}; write it without a tag)"
    for key, item in value.items():
        if key not in fields:
            return f"{_join(path, str(key))}: unknown key (known: {', '.join(fields)})"
        problem = check_yaml(item, fields[key], _join(path, key))
        if problem:
            return problem
    return None


def _check_tagged(value, options: list, path: str) -> str | None:
    """A tagged union of classes: the tag names the class; no tag means the first."""
    where = path or "the file"
    tags = ", ".join(f"!{getattr(o, '__name__', o)}" for o in options)
    if not isinstance(value, dict):
        if any(_check_primitive(value, o) for o in options if o in (bool, int, float, str)):
            return None
        return f"{where}: expected a mapping tagged with one of {tags}, got {show(value)}"
    if "_tag" not in value:
        return check_yaml(value, options[0], path)
    tag = value["_tag"].lstrip("!")
    for option in options:
        if getattr(option, "__name__", None) == tag:
            return check_yaml({k: v for k, v in value.items() if k != "_tag"}, option, path)
    return f"{where}: unknown tag !{tag} (known: {tags})"


def _yaml_syntax_message(err) -> str:
    """One line for a PyYAML error: the problem and where."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    if mark is not None:
        return f"invalid YAML at line {mark.line + 1}, column {mark.column + 1}: {problem}"
    return f"invalid YAML: {problem}"


def read_yaml_mapping(name_or_path: str | Path, known: dict[str, Path], what: str
                      ) -> tuple[Path, dict]:
    """The YAML mapping of a named file (a key of ``known``) or of a path.

    Args:
        name_or_path: a name (no suffix) or a file path.
        known: name -> file of the named ones.
        what: "scenario" or "robot", for the messages.

    Raises:
        ConfigError: unknown name (listing the known ones), missing or unreadable file,
            invalid YAML (with line and column), or a document that is not a mapping.
    """
    text = str(name_or_path)
    path = Path(name_or_path)
    if not path.suffix:
        if text not in known:
            raise ConfigError(f"unknown {what} {text!r}; known: {', '.join(known) or '(none)'}")
        path = known[text]
    return path, read_mapping_file(path, f"{what} file", what)


def read_mapping_file(path: Path, file_kind: str, what: str) -> dict:
    """The YAML mapping in ``path`` (messages: "<file_kind> not found", "expected a
    mapping of <what> fields").

    Raises:
        ConfigError: the file is missing or unreadable, is not UTF-8 text, is invalid YAML,
            repeats a key of a mapping (the YAML loader would keep the last silently), or
            is not a mapping; naming the file and, where there is one, the field.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{file_kind} not found: {path}")
    text = read_text_file(path)
    try:
        raw = yaml_load(data=text) if text else None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: {_yaml_syntax_message(err)}") from None
    problem = duplicate_key(text)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping of {what} fields, got {show(raw)}")
    return raw


def read_text_file(path: Path) -> str:
    """The text of a UTF-8 file (a scenario, a robot YAML, a URDF).

    Raises:
        ConfigError: the file cannot be read, or is not UTF-8: naming the file, the line
            and byte, and for YAML the field the bad byte is in.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the file ({err.strerror})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        bad = data[err.start:err.start + 1]
        field_ = _field_at(data, err.start) if Path(path).suffix in (".yaml", ".yml") else ""
        where = f"{field_}: " if field_ else ""
        raise ConfigError(f"{path}: {where}not UTF-8 text (line {line}, byte {err.start}: "
                          f"{bad!r})") from None


def _field_at(data: bytes, offset: int) -> str:
    """The dotted path of the YAML value holding byte ``offset`` of ``data`` (the bytes
    that are not UTF-8 read as U+FFFD), or "" (in a comment, or not valid YAML)."""
    text = data.decode("utf-8", "surrogateescape")
    index = len(data[:offset].decode("utf-8", "surrogateescape"))
    text = re.sub("[\udc80-\udcff]", "\ufffd", text)
    try:
        node = yaml.compose(text, Loader=_COMPOSER)
    except yaml.YAMLError:
        return ""
    path = ""
    while isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        pairs = node.value if isinstance(node, yaml.MappingNode) else \
            [(None, item) for item in node.value]
        for i, (key, value) in enumerate(pairs):
            if key is not None and key.start_mark.index <= index < key.end_mark.index:
                return _join(path, str(key.value))
            if value.start_mark.index <= index < value.end_mark.index:
                path = _join(path, str(key.value)) if key is not None else f"{path}[{i}]"
                node = value
                break
        else:
            return ""  # between the items: a comment (a block's end mark takes them in)
    return path


#: PyYAML's composer (the node tree, with line marks), in C where it is installed.
_COMPOSER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_MERGE = "tag:yaml.org,2002:merge"


def duplicate_key(text: str) -> str | None:
    """The first key that a YAML mapping of ``text`` repeats, at any depth, as ``PATH:
    duplicate key (lines A and B)``, or None (Drake's loader, as PyYAML's, keeps the
    last value silently). Keys merged in with ``<<`` may be overridden: not duplicates."""
    try:
        root = yaml.compose(text, Loader=_COMPOSER)
    except yaml.YAMLError:
        return None  # reported by the loader
    return _first_duplicate(root, "", set())


def _first_duplicate(node, path: str, visited: set[int]) -> str | None:
    """:func:`duplicate_key` of a composed node, in document order (an alias's node once)."""
    if node is None or id(node) in visited:
        return None
    visited.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        children = [(f"{path}[{i}]", item) for i, item in enumerate(node.value)]
    elif isinstance(node, yaml.MappingNode):
        children, lines = [], {}
        for key, value in node.value:
            if key.tag == _MERGE:
                children.append((path, value))
                continue
            name = str(key.value)
            if name in lines:
                return (f"{_join(path, name)}: duplicate key (lines {lines[name]} and "
                        f"{key.start_mark.line + 1})")
            lines[name] = key.start_mark.line + 1
            children.append((_join(path, name), value))
    else:
        return None
    for child_path, child in children:
        problem = _first_duplicate(child, child_path, visited)
        if problem:
            return problem
    return None


def merged(under: dict, over: dict) -> dict:
    """Parsed YAML ``over`` laid over ``under``: mappings merge key by key (a tagged
    mapping replaces one of another tag), anything else is replaced, as Drake's loader
    merges a file into defaults."""
    out = dict(under)
    for key, value in over.items():
        old = out.get(key)
        if isinstance(value, dict) and isinstance(old, dict) \
                and value.get("_tag", old.get("_tag")) == old.get("_tag"):
            out[key] = merged(old, value)
        else:
            out[key] = value
    return out
