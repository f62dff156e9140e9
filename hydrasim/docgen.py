"""Generate docs/components.md from the component registry.

    python -m hydrasim.docgen > docs/components.md

A test checks that the committed file matches, so the reference never
drifts from the code.
"""
from __future__ import annotations

import inspect
import math

from hydrasim.components import REGISTRY

FAMILY = {
    "boundaries": "Boundaries", "pumps": "Pumps and motors", "valves": "Valves",
    "cylinders": "Cylinders", "lines": "Volumes and hoses", "loads": "Mechanical loads",
    "control": "Control and signal blocks", "sources": "Signal sources", "sensors": "Sensors",
    "linkages": "Excavator linkage", "soil": "Soil", "autodig": "Digging control",
}


def _default(p) -> str:
    d = p.default
    if d is None:
        return "**required**"
    if isinstance(d, float) and math.isnan(d):
        return "unset"
    if isinstance(d, float) and math.isinf(d):
        return "inf" if d > 0 else "-inf"
    return f"`{d}`"


def component_markdown(cls) -> str:
    out = [f"### `{cls.type_name}`", ""]
    out.append(inspect.cleandoc(cls.__doc__ or "").replace("\n::\n", "\n"))
    out.append("")
    out.append("| port | kind | |")
    out.append("|---|---|---|")
    for p in cls.ports:
        note = p.doc + (f" (optional: parameter `{p.default_param}` when free)" if p.optional else "")
        if p.name in cls.free_to_ground:
            note += " (ground when free)"
        out.append(f"| `{p.name}` | {p.kind} | {note} |")
    out.append("")
    if cls.params:
        out.append("| parameter | unit | default | meaning |")
        out.append("|---|---|---|---|")
        for p in cls.params:
            unit = {"": "-", "1": "1", "any": "any (SI)"}.get(p.unit, p.unit)
            if p.kind == "table":
                unit += " (list)"
            if p.choices:
                unit = " / ".join(p.choices)
            out.append(f"| `{p.name}` | {unit} | {_default(p)} | {p.doc} |")
        out.append("")
    if cls.states:
        out.append("States: " + ", ".join(f"`{s.name}` [{s.unit}] ({s.doc})" for s in cls.states))
        out.append("")
    outs = [o for o in cls.outputs]
    if outs:
        out.append("Outputs: " + ", ".join(f"`{o.name}` [{o.unit}]" for o in outs))
        out.append("")
    return "\n".join(out)


def components_markdown() -> str:
    head = ["# Component reference", "",
            "Generated from the library by `python -m hydrasim.docgen` (a test keeps it "
            "current). Every parameter takes a number in SI or a quantity with units "
            "(`120 mm`, `34.3 MPa`, `210 L/min`, `100 cm^3/rev`, `1800 rpm`). Pressures are "
            "absolute. Traces are named `component.output` and, for every port, "
            "`component.port.p` (hydraulic) or `component.port.x` / `.v` (mechanical).", ""]
    groups: dict[str, list] = {}
    for name in sorted(REGISTRY):
        cls = REGISTRY[name]
        fam = cls.__module__.rsplit(".", 1)[-1]
        groups.setdefault(fam, []).append(cls)
    body = []
    titles = dict(FAMILY)
    titles.update({fam: fam.capitalize() for fam in groups if fam not in FAMILY})  # none dropped
    for fam, title in titles.items():
        if fam not in groups:
            continue
        body.append(f"## {title}\n")
        for cls in groups[fam]:
            body.append(component_markdown(cls))
    return "\n".join(head + body).rstrip() + "\n"


if __name__ == "__main__":
    print(components_markdown(), end="")
