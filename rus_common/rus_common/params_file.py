"""ROS 2 parameter files and the start-up arguments that name them, ROS-free.

One place for reading a params file (:func:`load` for its values, :func:`sections` for the node
sections rcl finds in it), for which sections apply to a node (:func:`section_applies`, rclpy's
own matching), for the node's name after ``-r __node:=`` / ``-r __ns:=`` remaps
(:func:`node_fqn`), and for the start-up checks :mod:`rus_common.node_main` makes:
:func:`check_params_files` (every ``--params-file`` has a section for the node) and
:func:`explain_init_error` (a one-line reason when rcl refuses the arguments).

Every problem is a :class:`~rus_common.schema.ConfigError` with a one-line message that starts with
the file (or names the ``-p`` override) and names the parameter where there is one.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rus_common.schema import MAX_PARAMS_FILE_BYTES, ConfigError

__all__ = ['RosArguments', 'check_params_files', 'explain_init_error', 'load', 'node_fqn',
           'read_text', 'ros_arguments', 'section_applies', 'sections']

# rcl's flags that take the next argument (rcl/arguments.h); the others take none.
_VALUE_FLAGS = frozenset({'-p', '--param', '--params-file', '-r', '--remap', '-e', '--enclave',
                          '--log-level', '--log-config-file', '--log-file-name'})
_NODE_REMAP = re.compile(r'(?:(\w+):)?(__node|__name|__ns):=(.*)', re.ASCII)
_KEY = re.compile(r'^( *)(?:"([^"]*)"|\'([^\']*)\'|([^\s#:\'"][^#:]*?))\s*:(?:\s|$)')
_SHOWN_SECTIONS = 8


def _yaml():
    import yaml  # lazily: importing rus_common.schema must not need PyYAML
    return yaml, getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def _one_line(text: str, limit: int = 300) -> str:
    return ' '.join(str(text).split())[:limit]


# ================================================================== reading
def read_text(path: str | Path) -> str:
    """The file's text; a :class:`ConfigError` for one that cannot be read, is larger than
    :data:`~rus_common.schema.MAX_PARAMS_FILE_BYTES` or is not UTF-8."""
    try:
        with open(path, 'rb') as f:
            raw = f.read(MAX_PARAMS_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read: {exc}') from None
    if len(raw) > MAX_PARAMS_FILE_BYTES:
        raise ConfigError(f'{path}: larger than {MAX_PARAMS_FILE_BYTES} bytes')
    try:
        return raw.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ConfigError(f'{path}: not UTF-8 ({exc.reason} at byte {exc.start})') from None


def parameter_at(text: str, line: int) -> str | None:
    """The parameter whose key is on ``line`` (1-based) of a block-style params file, with its
    parameter namespaces (``gains.kp``); None when that line holds no key under
    ``ros__parameters``."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return None
    m = _KEY.match(lines[line - 1])
    if m is None:
        return None
    indent, chain = len(m.group(1)), [next(g for g in m.groups()[1:] if g is not None)]
    for above in reversed(lines[:line - 1]):
        k = _KEY.match(above)
        if k is None or len(k.group(1)) >= indent:
            continue
        key = next(g for g in k.groups()[1:] if g is not None)
        if key == 'ros__parameters':
            return '.'.join(reversed(chain)) if chain[0] != 'ros__parameters' else None
        indent = len(k.group(1))
        chain.append(key)
    return None


def _yaml_error(path: str | Path, text: str, exc: Exception) -> ConfigError:
    """One line: where libyaml stopped, what it expected, and the parameter it was reading."""
    problem = getattr(exc, 'problem', None)
    if problem is None:        # not a marked YAML error: an int of 4300 digits, a bad date
        return ConfigError(f'{path}: not valid YAML: {_one_line(exc)}')
    context = getattr(exc, 'context', None) or ''
    detail = ', '.join(_one_line(p) for p in (context, problem) if p)
    end = getattr(exc, 'problem_mark', None) or getattr(exc, 'context_mark', None)
    # A flow collection or a scalar's context mark is where the value began, on its
    # parameter's line (the problem mark is where the parser gave up, often the line after);
    # a block mapping's is its first key, which need not be the one in error.
    mark = getattr(exc, 'context_mark', None)
    if mark is None or 'block' in context:
        mark = end
    name = parameter_at(text, mark.line + 1) if mark is not None else None
    if name is not None:
        where = f" in parameter '{name}' (line {mark.line + 1})"
    elif end is not None:
        where = f' at line {end.line + 1}, column {end.column + 1}'
    else:
        where = ''
    return ConfigError(f'{path}: not valid YAML{where}: {detail}')


def load(path: str | Path) -> Any:
    """The file's YAML document (None for an empty file), parsed with libyaml where PyYAML has
    it: its pure-Python parser takes seconds on a few hundred nested brackets and recurses
    without a limit; libyaml caps nesting at 1000 levels."""
    yaml, loader = _yaml()
    text = read_text(path)
    try:
        return yaml.load(text, Loader=loader)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as exc:
        # ValueError: an int of more than 4300 digits, a bad timestamp
        raise _yaml_error(path, text, exc) from None


def sections(path: str | Path) -> list[str] | None:
    """The node sections of a params file as rcl reads them: each path of keys that leads to a
    ``ros__parameters`` key, joined with ``/`` (``ns: {node: {ros__parameters: ...}}`` is
    ``ns/node``), in file order. None for an empty file (nothing but comments).

    The document is composed, not constructed: only its structure matters here, and a value
    that PyYAML would refuse to build (a malformed date) is rcl's to judge."""
    yaml, loader = _yaml()
    text = read_text(path)
    try:
        root = yaml.compose(text, Loader=loader)
    except (yaml.YAMLError, RecursionError) as exc:
        raise _yaml_error(path, text, exc) from None
    if root is None:
        return None
    found: list[str] = []
    seen: set[int] = set()

    def walk(node: Any, keys: list[str]) -> None:
        if not isinstance(node, yaml.MappingNode) or id(node) in seen:
            return
        seen.add(id(node))          # an alias is walked once
        for key, value in node.value:
            name = str(key.value) if isinstance(key, yaml.ScalarNode) else None
            if name == 'ros__parameters':
                if keys:
                    found.append('/'.join(keys))
            elif name is not None:
                walk(value, [*keys, name])

    walk(root, [])
    return found


# ================================================================== matching, as rclpy does
def _section_regex(section: str) -> re.Pattern[str]:
    # rclpy (node.cpp): a leading '/' added, "/*" replaced by "(/\w+)", so "/**" becomes
    # "(/\w+)*"; the result must match the whole fully qualified name.
    name = section if section.startswith('/') else '/' + section
    first, *rest = name.split('/*')
    pattern = re.escape(first)
    for part in rest:
        star = part.startswith('*')
        pattern += r'(/\w+)' + ('*' if star else '') + re.escape(part[1:] if star else part)
    return re.compile(pattern, re.ASCII)


def section_applies(section: str, fqn: str) -> bool:
    """Whether the params of ``section`` reach the node ``fqn`` (``/ns/name``)."""
    return _section_regex(section).fullmatch(fqn) is not None


# ================================================================== arguments
@dataclass(frozen=True)
class RosArguments:
    """The ROS arguments of a command line, in order."""

    params_files: tuple[str, ...] = ()
    overrides: tuple[tuple[str, str], ...] = ()     # (flag, rule): ('-p', 'name:=value')
    remaps: tuple[str, ...] = ()


def ros_arguments(argv: Sequence[str]) -> RosArguments:
    """The ROS arguments of ``argv``: those after each ``--ros-args`` up to ``--``. A flag at
    the end without its value is left out (rcl refuses it before anyone asks)."""
    files, overrides, remaps = [], [], []
    inside, i = False, 0
    while i < len(argv):
        a = argv[i]
        if a == '--ros-args':
            inside = True
        elif a == '--' and inside:
            inside = False
        elif inside and a in _VALUE_FLAGS:
            if i + 1 < len(argv):
                value = argv[i + 1]
                if a == '--params-file':
                    files.append(value)
                elif a in ('-p', '--param'):
                    overrides.append((a, value))
                elif a in ('-r', '--remap'):
                    remaps.append(value)
            i += 1
        i += 1
    return RosArguments(tuple(files), tuple(overrides), tuple(remaps))


def node_fqn(argv: Sequence[str], name: str, namespace: str = '/') -> str:
    """The fully qualified name rcl gives a node created as ``name`` in ``namespace`` under the
    command line ``argv``: the first ``__node:=`` (or ``__name:=``) rule that applies to
    ``name`` renames it, then the first ``__ns:=`` rule that applies to the new name moves it
    (a rule ``node:__ns:=`` matches the name after renaming, as rcl does)."""
    rules = [m.groups() for m in map(_NODE_REMAP.fullmatch, ros_arguments(argv).remaps) if m]
    for only, key, value in rules:
        if key != '__ns' and only in (None, name):
            name = value
            break
    for only, key, value in rules:
        if key == '__ns' and only in (None, name):
            namespace = value
            break
    return namespace.rstrip('/') + '/' + name


def _hint(fqn: str) -> str:
    return (f"give it a section '{fqn.lstrip('/')}:', '{fqn}:' or '/**:' with "
            'ros__parameters')


def check_params_files(argv: Sequence[str], fqn: str) -> None:
    """A :class:`ConfigError` unless every ``--params-file`` of ``argv`` has a section that
    applies to the node ``fqn``: an empty file, or one written for other nodes, would
    otherwise start the node on its defaults without a word."""
    for path in ros_arguments(argv).params_files:
        found = sections(path)
        if found is None:
            raise ConfigError(f'{path}: the file is empty: no section applies to node {fqn}; '
                              f'{_hint(fqn)}')
        if any(section_applies(s, fqn) for s in found):
            continue
        shown = ', '.join(found[:_SHOWN_SECTIONS]) or 'none'
        if len(found) > _SHOWN_SECTIONS:
            shown += f' and {len(found) - _SHOWN_SECTIONS} more'
        raise ConfigError(f'{path}: no section applies to node {fqn} (sections in the file: '
                          f'{_one_line(shown)}); {_hint(fqn)}')


def _rcl_detail(message: str) -> str:
    """rcl's error text without its source locations (", at /project/src/parse.c:782")."""
    text = re.sub(r',? at /\S+?:\d+', '', _one_line(message, 2000))
    return text.removeprefix('failed to initialize rcl: ').strip().rstrip(',')[:300]


def _explain_override(flag: str, rule: str, detail: str) -> str:
    lhs, sep, value = rule.partition(':=')
    if not sep:
        return f"{flag} '{rule}': expected NAME:=VALUE (or NODE:NAME:=VALUE)"
    param = lhs.rpartition(':')[2]
    head = f"{flag} '{rule}': parameter '{param}'"
    if not value.strip():
        return f"{head}: no value after ':='"
    yaml, loader = _yaml()
    try:
        yaml.load(value, Loader=loader)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as exc:
        problem = getattr(exc, 'problem', None) or exc
        return f'{head}: not a valid YAML value: {_one_line(problem)}'
    return f'{head}: {detail.partition("Error: ")[2] or detail}'


def explain_init_error(argv: Sequence[str], message: str) -> str:
    """One line for rcl's refusal (``message``) of the command line ``argv``: the params file
    or the override it refused, read again here for the YAML problem and the parameter, else
    rcl's own text without its source locations."""
    detail = _rcl_detail(message)
    args = ros_arguments(argv)
    for path in args.params_files:
        if f"'--params-file {path}'" not in message:
            continue
        try:
            sections(path)
        except ConfigError as exc:
            return str(exc)
        reason = detail.partition('Error: ')[2] or detail
        line = re.search(r'\bline(?:_num)? (\d+)', reason)
        name = None
        if line:
            try:
                name = parameter_at(read_text(path), int(line.group(1)))
            except ConfigError:
                pass
        where = f" in parameter '{name}'" if name else ''
        return f'{path}: refused by rcl{where}: {reason}'
    for flag, rule in args.overrides:
        if f"'{flag} {rule}'" in message:
            return _explain_override(flag, rule, detail)
    return detail
