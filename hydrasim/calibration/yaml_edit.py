"""Write a calibrated copy of a circuit file that keeps the user's text.

Only the fitted values change: each is replaced where it stands in the file
(its exact character span, found with the YAML composer), or inserted into
its component's mapping (flow ``{...}`` or block style) when the file left
it at its default. A drive's delay or gain and a compared channel's lag,
offset or gain go into its ``channels`` entry (a scalar entry becomes a flow
mapping that keeps what it named). Comments, order, anchors and formatting stay as written.
A comment block at the top records what was fitted, from which logs, with
the 95 % intervals. The source file itself is never written.
"""
from __future__ import annotations

import yaml

from hydrasim.errors import HydrasimError


def _fmt(value: float, unit: str) -> str:
    v = f"{value:.6g}"
    return v if unit in ("", "1", "-", "any") else f"{v} {unit}"


def _find(mapping: yaml.MappingNode, key: str):
    for k, v in mapping.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return k, v
    return None, None


def _channel_edits(text, root, owner: str, items: list[tuple[str, str]]):
    """Edits for ``drive:COL`` / ``channel:COL`` settings: into the entry's
    mapping, or the entry's scalar (the source / trace it names) rewritten
    as a flow mapping that keeps it."""
    kind, _, col = owner.partition(":")
    sub, first = ("drive", "source") if kind == "drive" else ("compare", "trace")
    _, ch = _find(root, "channels")
    node = _find(ch, sub)[1] if isinstance(ch, yaml.MappingNode) else None
    entry = _find(node, col)[1] if isinstance(node, yaml.MappingNode) else None
    if entry is None and _extends(root):
        # the channel is the base's: its options go in as an override of that entry
        line = f"{col}: {{{', '.join(f'{k}: {v}' for k, v in items)}}}"
        if not isinstance(ch, yaml.MappingNode):
            return [_append_section(text, root, "channels", f"  {sub}:\n    {line}\n")]
        if not isinstance(node, yaml.MappingNode):
            return [_into_mapping(text, ch, "channels", sub, "{" + line + "}")]
        return [_into_mapping(text, node, f"channels.{sub}", col,
                              "{" + ", ".join(f"{k}: {v}" for k, v in items) + "}")]
    if entry is None:
        raise HydrasimError(f"cannot place {owner}: no channels.{sub}.{col} in the file")
    if isinstance(entry, yaml.ScalarNode):
        body = ", ".join([f"{first}: {text[entry.start_mark.index:entry.end_mark.index]}"] +
                         [f"{k}: {v}" for k, v in items])
        return [(entry.start_mark.index, entry.end_mark.index, "{" + body + "}")]
    return [_into_mapping(text, entry, owner, k, v) for k, v in items]


def _into_mapping(text, node, owner, name, new):
    """(start, end, replacement) setting ``name`` in a mapping node."""
    if not isinstance(node, yaml.MappingNode):
        raise HydrasimError(f"cannot place {owner}.{name}: {owner!r} is not a mapping in the file")
    _, val = _find(node, name)
    if val is not None:
        if not isinstance(val, yaml.ScalarNode):
            raise HydrasimError(f"cannot replace {owner}.{name}: its value is not a scalar")
        return (val.start_mark.index, val.end_mark.index, new)
    if node.flow_style:
        close = text.rindex("}", 0, node.end_mark.index)
        return (close, close, f", {name}: {new}")
    return _after_last(text, node, [f"{name}: {new}"])


def _after_last(text, node: yaml.MappingNode, lines: list[str]):
    """(start, end, replacement) putting ``lines`` (relative indents kept)
    after the last entry of the block mapping ``node``, at its indent."""
    last_k, last_v = node.value[-1]
    indent = " " * last_k.start_mark.column
    body = "\n".join(indent + ln for ln in lines)
    end = last_v.end_mark.index
    if end > 0 and text[end - 1] == "\n":      # a block collection ends at the next line
        return (end, end, body + "\n")
    eol = text.find("\n", end)
    eol = len(text) if eol < 0 else eol
    return (eol, eol, "\n" + body)


def _extends(root) -> bool:
    return _find(root, "extends")[1] is not None


def _append_section(text, root, section, body: str):
    """(start, end, replacement) adding ``body`` (lines indented under it) to the
    top-level mapping ``section``, which is made at the end of the file when
    it is not there (a file that extends another sets only what it changes)."""
    _, sec = _find(root, section)
    if sec is None:
        end = len(text)
        pre = "" if text.endswith("\n") or not text else "\n"
        return (end, end, f"{pre}{section}:\n{body}")
    if not isinstance(sec, yaml.MappingNode) or sec.flow_style or not sec.value:
        raise HydrasimError(f"cannot add to '{section}' in the file: write it as a block mapping")
    return _after_last(text, sec, [ln[2:] for ln in body.rstrip("\n").split("\n")])


def _edits_for(text: str, root: yaml.MappingNode, owner: str, name: str, new: str):
    """(start, end, replacement) for one value."""
    section = "fluid" if owner == "fluid" else "components"
    _, sec = _find(root, section)
    if sec is None and owner == "fluid":
        end = len(text)
        pre = "" if text.endswith("\n") else "\n"
        return (end, end, f"{pre}fluid:\n  {name}: {new}\n")
    if not isinstance(sec, yaml.MappingNode):
        raise HydrasimError(f"cannot place {owner}.{name}: no '{section}' mapping in the file")
    node = sec if owner == "fluid" else _find(sec, owner)[1]
    return _into_mapping(text, node, owner, name, new)


def _inherited(root, owner: str) -> bool:
    """Whether ``owner`` is a component this file does not declare but the
    circuit it extends does (its change then goes in as an override)."""
    if owner == "fluid" or not _extends(root):
        return False
    _, sec = _find(root, "components")
    return not isinstance(sec, yaml.MappingNode) or _find(sec, owner)[1] is None


def calibrated_text(text: str, values: list[tuple[str, float, str]], header: list[str]) -> str:
    """``text`` with each (key 'owner.name', value [SI], unit) written in and
    the ``header`` lines prepended as comments."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise HydrasimError(f"cannot edit the circuit file: {exc}") from None
    if not isinstance(root, yaml.MappingNode):
        raise HydrasimError("cannot edit the circuit file: the top level is not a mapping")
    edits = []
    channel: dict[str, list] = {}
    inherited: dict[str, list] = {}
    for key, value, unit in values:
        owner, _, name = key.rpartition(".")
        if owner.startswith(("drive:", "channel:")):
            channel.setdefault(owner, []).append((name, _fmt(value, unit)))
        elif _inherited(root, owner):
            inherited.setdefault(owner, []).append((name, _fmt(value, unit)))
        else:
            edits.append(_edits_for(text, root, owner, name, _fmt(value, unit)))
    if inherited:          # overrides of the base's components, one entry each
        body = "".join(f"  {owner}: {{{', '.join(f'{k}: {v}' for k, v in items)}}}\n"
                       for owner, items in inherited.items())
        edits.append(_append_section(text, root, "components", body))
    for owner, items in channel.items():
        edits += _channel_edits(text, root, owner, items)
    for start, end, new in sorted(edits, key=lambda e: e[0], reverse=True):
        text = text[:start] + new + text[end:]
    return "".join(f"# {h}\n" for h in header) + text
