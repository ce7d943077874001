"""Scenario files: reading (a size cap while reading, no aliases, a nesting
limit), composing, `base:` overlays, `--set` overrides and the error messages
that name a key and its line; LoadScenario validates what it loads
(validate.py)."""

import dataclasses
import os
import re
import stat
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from impact_drake.output_paths import shown_long_path
from impact_drake.scenario.schema import MAX_YAML_BYTES, Scenario, ScenarioError
from impact_drake.scenario.checks import shorten
from impact_drake.scenario.validate import ValidateScenario


#: yaml_load_typed's messages for a scalar that is not a number; they quote the
#: value but not its key.
_NOT_A_NUMBER = re.compile(
    r"(could not convert string to float|invalid literal for int\(\) with base 10): "
    r"'(?P<text>.*)'$")


def _key_of_scalar(root, text):
    """' (key dotted.path, line L)' of the first scalar of the YAML node tree
    `root` written as `text`, or '' when there is none."""
    stack = [(root, "")]
    while stack:
        node, path = stack.pop(0)
        if isinstance(node, yaml.MappingNode):
            stack += [(value, f"{path}.{key.value}" if path else str(key.value))
                      for key, value in node.value]
        elif isinstance(node, yaml.SequenceNode):
            stack += [(item, f"{path}[{i}]") for i, item in enumerate(node.value)]
        elif isinstance(node, yaml.ScalarNode) and node.value == text and path:
            return f" (key '{path}', line {node.start_mark.line + 1})"
    return ""


def yaml_error_message(error, root=None):
    """One line for an error of yaml_load_typed: a YAML syntax error as
    "YAML syntax error at line L, column C: <problem>", anything else as is;
    a value that is not a number also names its key and line in `root`, the
    loaded YAML node tree, when given."""
    if isinstance(error, yaml.MarkedYAMLError) and error.problem_mark is not None:
        mark = error.problem_mark
        context = ""
        if error.context and error.context_mark is not None:
            context = (f" ({error.context} that starts at line {error.context_mark.line + 1}, "
                       f"column {error.context_mark.column + 1})")
        return (f"YAML syntax error at line {mark.line + 1}, column {mark.column + 1}: "
                f"{error.problem}{context}")
    number = _NOT_A_NUMBER.search(str(error)) if root is not None else None
    return str(error) + (_key_of_scalar(root, number.group("text")) if number else "")


MAP_TAG = "tag:yaml.org,2002:map"
STR_TAG = "tag:yaml.org,2002:str"
NULL_TAG = "tag:yaml.org,2002:null"


def read_yaml_text(path: Path, where: str) -> str:
    """The text of YAML file `path`; ScenarioError naming `where` when it is
    larger than MAX_YAML_BYTES (counted while reading: procfs reports size 0),
    not a regular file (a FIFO would block) or not text."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise ScenarioError(f"{where} is not a regular file (a device, pipe or "
                                "directory)")
        with open(path, "rb") as file:
            data = file.read(MAX_YAML_BYTES + 1)
    except OSError as error:
        raise ScenarioError(f"{where}: cannot read it ({error.strerror})") from None
    if len(data) > MAX_YAML_BYTES:
        raise ScenarioError(f"{where} is over {MAX_YAML_BYTES} bytes, more than the "
                            f"{MAX_YAML_BYTES} a scenario or benchmark file may have")
    try:
        return data.decode()
    except UnicodeDecodeError as error:
        raise ScenarioError(f"{where} is not UTF-8 text ({error.reason} at byte "
                            f"{error.start})") from None


#: Nested mappings and sequences a YAML file may have (the scenarios use 4).
MAX_YAML_DEPTH = 50


def _check_yaml_events(text, where):
    """ScenarioError naming `where` on an alias or nesting over MAX_YAML_DEPTH."""
    depth = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, yaml.AliasEvent):
            raise ScenarioError(f"{where}: YAML alias '*{shorten(str(event.anchor))}' at line "
                                f"{event.start_mark.line + 1}: aliases are not supported; "
                                "write the value out")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_YAML_DEPTH:
                raise ScenarioError(f"{where}: more than {MAX_YAML_DEPTH} nested levels at "
                                    f"line {event.start_mark.line + 1}")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def compose_yaml(text, where):
    """The YAML node tree of `text` (None when empty); ScenarioError naming
    `where` on a syntax error or on a key written twice in one mapping; on an
    alias (`*name`: a 1 kB alias bomb expands to 1e9 nodes for whatever walks
    the tree) or more than MAX_YAML_DEPTH nested collections (the composer
    recurses), checked on the event stream before any tree exists."""
    try:
        _check_yaml_events(text, where)
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as error:
        raise ScenarioError(f"{where}: {yaml_error_message(error)}") from None
    stack, seen = [root], set()
    while stack:
        node = stack.pop()
        if node is None or id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            first_line = {}
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    line = key.start_mark.line + 1
                    if key.value in first_line:
                        raise ScenarioError(
                            f"{where}: duplicate key '{shorten(key.value)}' at line {line} "
                            f"(first at line {first_line[key.value]})")
                    first_line[key.value] = line
                stack += [key, value]
        elif isinstance(node, yaml.SequenceNode):
            stack += node.value
    return root


def LoadTypedYamlFile(path: Path, schema: type, where: str, hints: dict | None = None):
    """`schema()` with YAML file `path` loaded over it by yaml_load_typed,
    after the size cap and the duplicate-key check (which yaml_load_typed lets
    pass). ScenarioError naming `where` (and, for a value that is not a number,
    its key and line); `hints` maps a word of yaml_load_typed's message to a
    sentence appended to it."""
    text = read_yaml_text(path, where)
    return _load_typed(schema, text, schema(), compose_yaml(text, where), where, hints)


def _field_types(schema) -> dict:
    """{field name: type} of dataclass `schema` ({} for anything else)."""
    if not dataclasses.is_dataclass(schema):
        return {}
    return typing.get_type_hints(schema)


def _check_collections(node, schema, key_path, where):
    """ScenarioError naming the key when a field typed as a list (or a
    mapping) is given a scalar: yaml_load_typed would read the string "5"
    as the list of its characters, and an int as an error about iteration."""
    if not isinstance(node, yaml.MappingNode):
        return
    types = _field_types(schema)
    for key, value in node.value:
        if not isinstance(key, yaml.ScalarNode) or key.value not in types:
            continue
        kind, name = types[key.value], f"{key_path}{key.value}"
        origin, args = typing.get_origin(kind), typing.get_args(kind)
        if origin is typing.Union:  # Optional[X] or a tagged variant
            variants = [a for a in args if a is not type(None)]
            if isinstance(value, yaml.ScalarNode) and value.tag == NULL_TAG:
                continue
            tagged = [a for a in variants if value.tag == f"!{getattr(a, '__name__', '')}"]
            kind = (tagged or variants)[0]
            origin = typing.get_origin(kind)
        if origin is list and not isinstance(value, yaml.SequenceNode):
            raise ScenarioError(f"{where}: '{name}' must be a list, got "
                                f"{_scalar_words(value)}")
        if (origin is dict or dataclasses.is_dataclass(kind)) and \
                not isinstance(value, yaml.MappingNode):
            raise ScenarioError(f"{where}: '{name}' must be a mapping, got "
                                f"{_scalar_words(value)}")
        if dataclasses.is_dataclass(kind):
            _check_collections(value, kind, f"{name}.", where)


def _scalar_words(node) -> str:
    """How a node that is not a collection reads in an error."""
    if isinstance(node, yaml.ScalarNode):
        return f"'{shorten(node.value)}'"
    return "a list" if isinstance(node, yaml.SequenceNode) else "a mapping"


def _load_typed(schema, data, defaults, root, where, hints):
    """yaml_load_typed of `data` (YAML text of the node tree `root`) over
    `defaults`; its errors as one ScenarioError naming `where`, with the first
    sentence of `hints` ({word: sentence}) whose word is in the message."""
    _check_collections(root, schema, "", where)
    try:
        return yaml_load_typed(schema=schema, data=data, defaults=defaults)
    except (RuntimeError, TypeError, ValueError, yaml.YAMLError) as error:  # yaml_load_typed's own
        hint = next((sentence for word, sentence in (hints or {}).items()
                     if word in str(error)), "")
        raise ScenarioError(f"{where}: {yaml_error_message(error, root)}{hint}") from None


def _pop_base(root, where):
    """Removes the top-level `base: FILE` entry of `root`; returns FILE or None."""
    if not isinstance(root, yaml.MappingNode):
        return None
    for i, (key, value) in enumerate(root.value):
        if isinstance(key, yaml.ScalarNode) and key.value == "base":
            if not (isinstance(value, yaml.ScalarNode) and value.tag == STR_TAG
                    and value.value):
                raise ScenarioError(f"{where}: 'base' must be a scenario file name, "
                                    f"got '{shorten(str(value.value))}'")
            del root.value[i]
            return value.value
    return None


def _overlay(root, defaults, where):
    """`defaults` (a Scenario, or another schema's dataclass) with the YAML node
    tree `root` loaded over it by yaml_load_typed. An untagged `controller`
    mapping keeps the variant of `defaults.controller`; a tagged one
    (`!ImpactAwareQpConfig`) may switch."""
    if isinstance(root, yaml.MappingNode) and hasattr(defaults, "controller"):
        for key, value in root.value:
            if (isinstance(key, yaml.ScalarNode) and key.value == "controller"
                    and isinstance(value, yaml.MappingNode) and value.tag == MAP_TAG):
                value.tag = f"!{type(defaults.controller).__name__}"
    return _load_typed(type(defaults), yaml.serialize(root) if root else "{}", defaults, root,
                       where, {"'configurations'": "; it looks like a sweep benchmark "
                                                   "(impact-drake sweep), not a scenario"})


def LoadOverlaidFile(path: str | Path, schema: type = None, chain: tuple = ()):
    """The `schema` dataclass (default Scenario) of YAML file `path` over its
    `base:` files, not validated: one size cap, duplicate-key check and cycle
    check for every scenario schema. `chain` holds the resolved files that
    overlay it, to detect a cycle of bases."""
    schema = Scenario if schema is None else schema
    path = Path(path)
    try:
        os.stat(path)  # what the checks below would meet, raised here
    except (FileNotFoundError, NotADirectoryError):
        raise ScenarioError(f"scenario file '{shown_long_path(path)}' not found") from None
    except OSError as error:  # a name over NAME_MAX, a path over PATH_MAX, a loop
        raise ScenarioError(f"scenario file '{shown_long_path(path)}': "
                            f"{error.strerror}") from None
    if path.is_dir():
        raise ScenarioError(f"scenario '{path}' is a directory, not a YAML file")
    resolved = path.resolve()
    if resolved in chain:
        cycle = " -> ".join(p.name for p in (*chain[chain.index(resolved):], resolved))
        raise ScenarioError(f"'{path}': the bases form a cycle: {cycle}")
    where = f"'{path}'"
    root = compose_yaml(read_yaml_text(path, where), where)
    return _overlay(root, _load_base(root, resolved.parent, (*chain, resolved), where, schema),
                    where)


def _load_base(root, directory, chain, where, schema=Scenario):
    """The `schema` dataclass named by the `base:` of `root` (relative to
    `directory`), removed from `root`; the default one when there is none."""
    base = _pop_base(root, where)
    if base is None:
        return schema()
    path = directory / base
    if not path.exists():  # a FIFO or device: read_yaml_text refuses it
        raise ScenarioError(f"{where}: base '{base}' not found (looked at {path})")
    return LoadOverlaidFile(path, schema, chain)


def ApplyOverrides(scenario, overrides: typing.Iterable[str], validate=ValidateScenario):
    """`scenario` (a Scenario, or another schema's dataclass such as the
    dual-arm one) with each "dotted.key=VALUE" of `overrides` applied in turn
    (VALUE is YAML, loaded like a one-key overlay) and checked by `validate`
    after each; ScenarioError "dotted.key=VALUE: why" for an unknown key or a
    bad value."""
    for override in overrides:
        where = shorten(override)
        if len(override) > MAX_YAML_BYTES:
            raise ScenarioError(f"{where}: {len(override)} characters, more than "
                                f"{MAX_YAML_BYTES}")
        key, equals, value = override.partition("=")
        names = key.strip().split(".")
        if not equals or not all(names):
            raise ScenarioError(f"{where}: expected dotted.key=VALUE, "
                                "e.g. controller.robust=false")
        node = compose_yaml(value, where) or yaml.ScalarNode(NULL_TAG, "")
        for name in reversed(names):
            node = yaml.MappingNode(MAP_TAG, [(yaml.ScalarNode(STR_TAG, name), node)])
        scenario = _overlay(node, scenario, where)
        try:
            validate(scenario)
        except ScenarioError as error:
            raise ScenarioError(f"{where}: {str(error).removeprefix(': ')}") from None
    return scenario


def LoadScenario(filename: str | Path | None = None, data: str | None = None) -> Scenario:
    """Loads and validates a scenario from a YAML file or string, over its
    `base:` (a file relative to the overlaying file's directory, or to the
    current directory for `data`). Overlays are loaded recursively."""
    if filename is not None:
        return ValidateScenario(LoadOverlaidFile(filename))
    root = compose_yaml(data, "the scenario")
    return ValidateScenario(_overlay(root, _load_base(root, Path.cwd(), (), "the scenario"),
                                     "the scenario"))


def SaveScenario(scenario, source: str) -> str:
    """The YAML text of `scenario` with every field written out (its bases,
    --set and --duration applied), as Drake's hardware_sim saves the scenario
    it ran: `impact-drake simulate` on the text runs the same scenario. Works
    for every kind's schema (a dataclass); `source` names where it came from
    (escaped: a newline in a file name cannot end the comment)."""
    source = str(source).encode("unicode_escape").decode("ascii")
    return (f"# The resolved scenario of a run of {source}: every field, its base: files, --set\n"
            "# and --duration applied. `impact-drake simulate` on this file runs it again.\n"
            + yaml_dump_typed(scenario))


def scenario_name(path):
    """The scenario's name for output files: the YAML file's stem."""
    return Path(path).stem


def ScenarioFiles(filename: str | Path) -> list[Path]:
    """The files scenario `filename` is read from: itself, then each `base:`
    in turn (resolved). For a file LoadScenario accepted."""
    files, path = [], Path(filename)
    while path is not None and path.is_file() and path.resolve() not in files:
        files.append(path.resolve())
        base = _pop_base(compose_yaml(read_yaml_text(path, f"'{path}'"), f"'{path}'"),
                         f"'{path}'")
        path = None if base is None else path.resolve().parent / base
    return files
