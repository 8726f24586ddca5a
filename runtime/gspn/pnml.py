"""PNML export (ISO/IEC 15909-2, P/T net), with the GSPN data that Storm reads.

Places and transitions carry their ISO `<name>` and `<initialMarking>`;
each transition also carries, as children that Storm's PNML parser reads:
`<rate><value>` (rate of a timed transition, weight of an immediate one),
`<timed><value>true|false</value>` and `<priority><text>`.  An arc's ISO
`<inscription><text>` is doubled by the `<value>` that Storm reads.  What PNML
cannot say — that a transition was deterministic, or a measured law, before
its Erlang expansion — goes into `<toolspecific tool="tal">`, with the sentence
of the thesis behind the element.

Export the expanded net (`phases.erlang_net`): PNML's GSPN reading has no
deterministic transitions.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from runtime.gspn.net import Exponential

PNML_NS = "http://www.pnml.org/version-2009/grammar/pnml"
PTNET = "http://www.pnml.org/version-2009/grammar/ptnet"
_ID = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")


def _text(parent, tag, value):
    el = ET.SubElement(parent, tag)
    ET.SubElement(el, "text").text = str(value)
    return el


def to_pnml(net, original=None) -> str:
    """The net as PNML text.  `original`: the unexpanded net, to record each timed transition's law."""
    for t in net.transitions:
        if t.timed and not isinstance(t.dist, Exponential):
            raise ValueError(f"{t.name} is not exponential: export the Erlang-expanded net")
    for name in net.place_names + [t.name for t in net.transitions]:
        if not _ID.match(name):
            raise ValueError(f"{name} is not a valid PNML id")
    laws = {t.name: t.dist for t in (original.transitions if original else []) if t.timed}
    root = ET.Element("pnml", xmlns=PNML_NS)
    netel = ET.SubElement(root, "net", id=net.name.replace(" ", "_"), type=PTNET)
    _text(netel, "name", net.name)
    page = ET.SubElement(netel, "page", id="page0")
    for p in net.places:
        el = ET.SubElement(page, "place", id=p.name)
        _text(el, "name", p.name)
        _text(el, "initialMarking", p.tokens)
        if p.cite:
            ET.SubElement(ET.SubElement(el, "toolspecific", tool="tal", version="1"), "cite").text = p.cite
    for t in net.transitions:
        el = ET.SubElement(page, "transition", id=t.name)
        _text(el, "name", t.name)
        ET.SubElement(ET.SubElement(el, "rate"), "value").text = repr(t.rate if t.timed else t.weight)
        ET.SubElement(ET.SubElement(el, "timed"), "value").text = "true" if t.timed else "false"
        _text(el, "priority", 0 if t.timed else t.priority)
        ts = ET.SubElement(el, "toolspecific", tool="tal", version="1")
        law = laws.get(t.of or t.name)
        if t.timed and law is not None:
            ET.SubElement(ts, "law", of=t.of or t.name).text = law.describe()
        if t.param:
            ET.SubElement(ts, "parameter").text = t.param
        if t.cite:
            ET.SubElement(ts, "cite").text = t.cite
    n = 0
    for t in net.transitions:
        for src, dst, mult in ([(p, t.name, m) for p, m in t.inputs.items()] +
                               [(t.name, p, m) for p, m in t.outputs.items()]):
            el = ET.SubElement(page, "arc", id=f"a{n}", source=src, target=dst)
            ins = _text(el, "inscription", mult)
            ET.SubElement(ins, "value").text = f"Default,{mult}"
            n += 1
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def read_pnml(text: str) -> dict:
    """What a PNML file says, read back with the standard library: places with their
    initial marking, transitions with rate/timed/priority, arcs (for tests and tools)."""
    root = ET.fromstring(text)
    ns = {"p": PNML_NS}

    def txt(el, tag):
        sub = el.find(f"p:{tag}/p:text", ns)
        return sub.text if sub is not None else None

    def value(el, path):
        sub = el.find(path, ns)
        if sub is None or sub.text is None:
            raise ValueError(f"PNML: {el.get('id')} has no {path.replace('p:', '')}")
        return sub.text

    places = {p.get("id"): int(txt(p, "initialMarking") or 0) for p in root.iter(f"{{{PNML_NS}}}place")}
    trans = {}
    for t in root.iter(f"{{{PNML_NS}}}transition"):
        trans[t.get("id")] = {"rate": float(value(t, "p:rate/p:value")),
                              "timed": value(t, "p:timed/p:value") == "true",
                              "priority": int(txt(t, "priority") or 0)}
    arcs = [(a.get("source"), a.get("target"), int(txt(a, "inscription") or 1)) for a in root.iter(f"{{{PNML_NS}}}arc")]
    return {"places": places, "transitions": trans, "arcs": arcs}
