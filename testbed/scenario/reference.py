"""The scenario reference, generated from the schema (so the docs cannot drift from it)."""

from __future__ import annotations

import typing

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from .schema import Scenario


def reference_markdown() -> str:
    lines = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    _walk(Scenario, "", lines, seen=set())
    # The built-in plug-ins' parameters, from their classes' Params as any plug-in's are.
    from ..plugin import Controller, load_class
    for name in ("waypoint", "coverage"):
        lines += ["", f"{name.capitalize()} controller parameters (`robots[].agent.params` with `controller: {name}`):", ""]
        lines += plugin_table(load_class(name, Controller))
    return "\n".join(lines)


def plugin_markdown(name: str, kind, python_path=()) -> str:
    """`testbed schema --plugin NAME`: a plug-in's parameters and what it declares."""
    from ..plugin import Controller
    from ..plugin.loading import load_class, reference
    cls = load_class(name, kind, python_path)
    what = "controller" if kind is Controller else "estimator"
    lines = [f"{what} `{name}` (`{reference(name, kind)}`), plug-in API version {cls.api_version}", ""]
    import inspect
    doc = inspect.cleandoc(cls.__doc__ or "")
    if doc:
        lines += [" ".join(doc.split("\n\n")[0].split()), ""]
    if kind is Controller:
        lines += [f"- reads its peers' shared estimates (`uses_peers`): {'yes' if cls.uses_peers else 'no'}",
                  f"- scalar series it records (`series.robots.<id>.<name>`): {', '.join(cls.scalars) or 'none'}", ""]
    lines += plugin_table(cls) if cls.Params is not None else ["It takes no parameters."]
    return "\n".join(lines)


def plugin_table(cls) -> list[str]:
    """The Markdown table of a plug-in's Params (a pydantic model or a dataclass)."""
    import dataclasses
    lines = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    params = cls.Params
    if dataclasses.is_dataclass(params):
        for f in dataclasses.fields(params):
            if f.default is not dataclasses.MISSING:
                default = f"`{_fmt(f.default)}`"
            elif f.default_factory is not dataclasses.MISSING:
                default = f"`{_fmt(f.default_factory())}`"
            else:
                default = "required"
            tname = f.type if isinstance(f.type, str) else _type_name(f.type)
            lines.append(f"| `{f.name}` | {tname} | {default} | {f.metadata.get('description', '')} |")
        return lines
    _walk(params, "", lines, seen=set())
    return lines


def _model_of(annotation):
    for t in (annotation, *typing.get_args(annotation)):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
    return None


def _walk(model, prefix, lines, seen):
    for name, f in model.model_fields.items():
        key = prefix + name
        sub = None if typing.get_origin(f.annotation) is dict else _model_of(f.annotation)
        is_list = typing.get_origin(f.annotation) is tuple and sub is not None
        if sub is not None:
            doc = (f.description or (sub.__doc__ or "").strip().split("\n")[0]).replace("|", "\\|")
            lines.append(f"| `{key}{'[]' if is_list else ''}` | {'list of ' if is_list else ''}mapping | | {doc} |")
            if (key, sub) not in seen:
                seen.add((key, sub))
                _walk(sub, key + ("[]." if is_list else "."), lines, seen)
            continue
        if f.default_factory is not None:
            default = f"`{_fmt(f.default_factory())}`"
        else:
            default = "required" if f.default is PydanticUndefined else f"`{_fmt(f.default)}`"
        tname = _type_name(f.annotation)
        lines.append(f"| `{key}` | {tname} | {default} | {(f.description or '').replace('|', chr(92) + '|')} |")


def _type_name(annotation) -> str:
    if typing.get_origin(annotation) is typing.Literal:
        return "one of " + ", ".join(f"`{a}`" for a in typing.get_args(annotation))
    if typing.get_origin(annotation) is dict:
        return "mapping"
    if typing.get_origin(annotation) is tuple:
        return "list"
    if typing.get_origin(annotation) is typing.Annotated:
        return _type_name(typing.get_args(annotation)[0])
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if args and typing.get_origin(annotation) in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        nullable = " or null" if len(args) < len(typing.get_args(annotation)) else ""
        return ", ".join(_type_name(a) for a in args) + nullable
    return getattr(annotation, "__name__", str(annotation)).replace("typing.", "")


def _fmt(v):
    if isinstance(v, tuple):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)
