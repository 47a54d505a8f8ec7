"""Safe YAML loading for every file the project reads (maps, calibrations, scenarios, parameters).

``yaml.safe_load`` is safe from code execution but not from size: a file of a few hundred bytes
whose anchors refer to anchors ("billion laughs") builds a graph with only a few hundred nodes
that every consumer then walks (or prints) as 10⁹ of them. Here the node graph is composed
first and checked before anything is constructed:

* the file is at most ``MAX_YAML_BYTES`` (read no further than that);
* aliases nest at most ``MAX_ALIAS_DEPTH`` deep (an anchored node that contains an alias of an
  anchored node that contains … counts one per level); ordinary ``<<: *defaults`` merges use 1;
* the document, with every alias expanded, has at most ``MAX_EXPANDED_NODES`` nodes;
* recursive aliases (a node containing itself) are refused.

The check visits each distinct node once, so refusing a bomb costs as little as parsing it.
"""

from __future__ import annotations

import os
from typing import Any

import yaml

from ..checks import check_readable_file, read_limited, show
from ..errors import ConfigError, VirtualBordersError

MAX_YAML_BYTES = 16 * 2**20
MAX_ALIAS_DEPTH = 3
MAX_EXPANDED_NODES = 1_000_000

_Loader: type[Any] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_yaml_file(
    path: str | os.PathLike[str], what: str = "a YAML file", error: type[VirtualBordersError] = ConfigError
) -> Any:
    """The parsed content of the YAML file ``path`` (any type; callers check the shape)."""
    p = check_readable_file(path, what, error)
    data = read_limited(p, what, MAX_YAML_BYTES, error)
    return load_yaml_bytes(data, str(p), error)


def load_yaml_bytes(data: bytes | str, where: str, error: type[VirtualBordersError] = ConfigError) -> Any:
    """Parse ``data`` under the limits above; ``where`` names the source in messages."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if len(raw) > MAX_YAML_BYTES:
        raise error(f"{where}: expected YAML of at most {MAX_YAML_BYTES // 2**20} MB, got {len(raw)} bytes")
    loader = _Loader(raw)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_graph(node, where, error)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise error(f"{where}: expected valid YAML, got {yaml_problem(exc)}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{where}: expected UTF-8 text, got an undecodable byte at offset {exc.start}") from None
    except RecursionError:
        raise error(f"{where}: expected YAML nested less deeply, got a document too deep to read") from None
    finally:
        loader.dispose()


def yaml_problem(exc: yaml.YAMLError) -> str:
    """A PyYAML error in one short line, with its position."""
    problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or type(exc).__name__
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return show(" ".join(f"{problem}{where}".split())).strip("'\"")


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check_graph(root: yaml.Node, where: str, error: type[VirtualBordersError]) -> None:
    """Refuse recursive aliases, alias nesting beyond MAX_ALIAS_DEPTH and documents that expand
    beyond MAX_EXPANDED_NODES. Iterative (no recursion limit), each node visited once."""
    refs: dict[int, int] = {}
    order: list[yaml.Node] = []  # post-order: children before parents
    state: dict[int, int] = {}  # 1 = on the stack, 2 = done
    stack: list[tuple[yaml.Node, int]] = [(root, 0)]
    while stack:
        node, i = stack.pop()
        nid = id(node)
        if i == 0:
            refs[nid] = refs.get(nid, 0) + 1
            if state.get(nid) == 2:
                continue
            if state.get(nid) == 1:
                raise error(f"{where}: expected YAML without recursive aliases, got a node that contains itself")
            state[nid] = 1
        kids = _children(node)
        if i < len(kids):
            stack.append((node, i + 1))
            stack.append((kids[i], 0))
        else:
            state[nid] = 2
            order.append(node)
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    for node in order:
        kids = _children(node)
        n = 1 + sum(size[id(k)] for k in kids)
        d = max((depth[id(k)] for k in kids), default=0) + (1 if refs[id(node)] > 1 else 0)
        if d > MAX_ALIAS_DEPTH:
            raise error(
                f"{where}: expected YAML aliases nested at most {MAX_ALIAS_DEPTH} deep, got deeper nesting "
                f"(line {node.start_mark.line + 1}); refusing it (alias bombs expand exponentially)"
            )
        if n > MAX_EXPANDED_NODES:
            raise error(
                f"{where}: expected a YAML document of at most {MAX_EXPANDED_NODES} values with aliases "
                f"expanded, got more (line {node.start_mark.line + 1}); refusing it"
            )
        size[id(node)] = n
        depth[id(node)] = d

