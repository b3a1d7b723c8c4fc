"""Find a plug-in class by name and check it, its parameters and its constructor.

A scenario names a plug-in in one of two ways, resolved the same way for the built-in ones and
the user's:

- ``module:Attribute``, an import path (``my_lab.laws:Voronoi``), imported with the scenario's
  ``python_path`` folders in front of ``sys.path``;
- a name from an entry-point group, ``testbed.controllers`` or ``testbed.estimators``, which
  installed packages declare in their ``pyproject.toml`` (the built-ins are this project's own:
  ``waypoint``, ``idle``, ``coverage``, ``slam``; ``thesis_kalman``).

Every failure is a ``PluginError`` whose message a scenario author can act on; where the
user's own code raised (an import, a constructor), it names the user's file and line.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import importlib.metadata
import sys
import traceback
from collections.abc import Iterator, Sequence
from functools import lru_cache
from pathlib import Path

from pydantic import BaseModel, TypeAdapter, ValidationError

from .interfaces import API_VERSION, Controller, Estimator

GROUPS = {Controller: "testbed.controllers", Estimator: "testbed.estimators"}
_PACKAGE_DIR = Path(__file__).resolve().parents[1]


class PluginError(ValueError):
    """A plug-in that cannot be used: not found, not a plug-in, bad parameters, or its own code raised."""


@lru_cache(maxsize=None)
def _entry_points(group: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for ep in importlib.metadata.entry_points(group=group):
        out.setdefault(ep.name, ep.value)  # the same distribution seen twice on sys.path: the first wins
    return out


def available(kind: type = Controller) -> list[str]:
    """The names installed packages (this one included) register for ``kind``, sorted."""
    return sorted(_entry_points(GROUPS[kind]))


def reference(name: str, kind: type = Controller) -> str:
    """The ``module:Attribute`` a name stands for (an import path is itself)."""
    if ":" in name:
        return name
    eps = _entry_points(GROUPS[kind])
    if name not in eps:
        what = "controller" if kind is Controller else "estimator"
        raise PluginError(f"unknown {what} {name!r}: not an installed name ({', '.join(sorted(eps)) or 'none'}) and not "
                          f"an import path module:Class")
    return eps[name]


def installed_name(name: str, kind: type = Controller) -> str:
    """The installed name an import path is registered under (itself when none is)."""
    if ":" not in name:
        return name
    return next((n for n, ref in sorted(_entry_points(GROUPS[kind]).items()) if ref == name), name)


@contextlib.contextmanager
def search_path(dirs: Sequence[str]) -> Iterator[None]:
    """``dirs`` in front of ``sys.path`` while importing (a no-op for an empty list)."""
    added = [str(d) for d in dirs if str(d) not in sys.path]
    sys.path[:0] = added
    try:
        yield
    finally:
        for d in added:
            with contextlib.suppress(ValueError):
                sys.path.remove(d)


def load_class(name: str, kind: type = Controller, python_path: Sequence[str] = ()) -> type:
    """The plug-in class ``name`` stands for, checked to be a ``kind`` of this API version."""
    ref = reference(name, kind)
    module_name, _, attr = ref.partition(":")
    if not module_name or not attr:
        raise PluginError(f"{name!r}: an import path is module:Class (e.g. my_lab.laws:Voronoi)")
    with search_path(python_path):
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and module_name.startswith(exc.name.split(".")[0]) and exc.name in module_name:
                raise PluginError(f"{name!r}: no module named {exc.name!r} on the scenario's python_path or sys.path "
                                  f"(see python_path in the scenario reference)") from None
            raise PluginError(f"{name!r}: importing {module_name!r} raised {_describe(exc)}") from None
        except Exception as exc:  # the user's module raised at import (SyntaxError included)
            raise PluginError(f"{name!r}: importing {module_name!r} raised {_describe(exc)}") from None
    obj = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise PluginError(f"{name!r}: module {module_name!r} has no attribute {attr!r}") from None
    what = kind.__name__
    if not (isinstance(obj, type) and issubclass(obj, kind)):
        got = type(obj).__name__ if not isinstance(obj, type) else f"class {obj.__name__}"
        raise PluginError(f"{name!r} is a {got}, not a subclass of testbed.plugin.{what}")
    if getattr(obj, "__abstractmethods__", None):
        raise PluginError(f"{name!r} does not implement {', '.join(sorted(obj.__abstractmethods__))} of testbed.plugin.{what}")
    if obj.api_version != API_VERSION:
        raise PluginError(f"{name!r} is written for plug-in API version {obj.api_version!r}; this testbed speaks version "
                          f"{API_VERSION}")
    params = obj.Params
    if params is not None and not (isinstance(params, type) and (issubclass(params, BaseModel) or dataclasses.is_dataclass(params))):
        raise PluginError(f"{name!r}: Params must be a pydantic model or a dataclass, got {params!r}")
    if kind is Controller:
        scalars = getattr(obj, "scalars", ())
        from .outputs import NAME
        bad = [s for s in scalars if not isinstance(s, str) or not NAME.fullmatch(s)]
        if not isinstance(scalars, tuple) or bad:
            raise PluginError(f"{name!r}: scalars must be a tuple of names (a letter, then letters, digits or '_'), got {scalars!r}")
    return obj


def validate_params(cls: type, data: dict) -> tuple[object, list[tuple[str, str]]]:
    """(the Params instance, problems): each problem a (path below the params, message)."""
    params = cls.Params
    if params is None:
        if data:
            return None, [(k, f"unknown key ({cls.__name__} takes no parameters)") for k in sorted(data)]
        return None, []
    if dataclasses.is_dataclass(params):
        known = {f.name for f in dataclasses.fields(params)}
        unknown = [(k, "unknown key") for k in sorted(set(data) - known)]
        value, problems = _validate(TypeAdapter(params).validate_python, {k: v for k, v in data.items() if k in known})
        return (None if unknown else value), problems + unknown
    return _validate(params.model_validate, data)


def _validate(validate, data: dict) -> tuple[object, list[tuple[str, str]]]:
    try:
        return validate(data), []
    except ValidationError as exc:
        from ..scenario.schema import describe_error
        return None, [("".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in e["loc"]).lstrip("."), describe_error(e))
                      for e in exc.errors()]
    except Exception as exc:  # a Params validator of the user's that raised something else
        return None, [("", f"checking the parameters raised {_describe(exc)}")]


def construct(cls: type, params: object, setup) -> object:
    """``cls(params, setup)``; what its constructor raises becomes a PluginError naming the user's line."""
    try:
        return cls(params, setup)
    except Exception as exc:
        raise PluginError(f"{cls.__module__}.{cls.__qualname__}(...) raised {_describe(exc, package_root(cls))}") from None


def user_frame(exc: BaseException, root: str | None = None) -> str | None:
    """'file:line' of the innermost traceback frame in the user's code: outside this package, the
    standard library and installed libraries (numpy, ...), unless under ``root`` (the folder of
    the plug-in's own package, which may be installed)."""
    where = None
    stdlib = Path(traceback.__file__).resolve().parent
    mine = Path(root).resolve() if root else None
    for frame in traceback.extract_tb(exc.__traceback__):
        if frame.filename.startswith("<"):
            continue
        resolved = Path(frame.filename).resolve()
        if mine is None or mine not in resolved.parents:
            if (_PACKAGE_DIR in resolved.parents or stdlib in resolved.parents
                    or {"site-packages", "dist-packages"} & set(resolved.parts)):
                continue
        where = f"{frame.filename}:{frame.lineno}"
    if where is None and isinstance(exc, SyntaxError) and exc.filename:
        where = f"{exc.filename}:{exc.lineno}"
    return where


def package_root(cls: type) -> str | None:
    """The folder of the top-level package (or module) ``cls`` comes from."""
    mod = sys.modules.get(cls.__module__.split(".")[0])
    f = getattr(mod, "__file__", None)
    if not f:
        return None
    p = Path(f).resolve()
    return str(p.parent if p.name == "__init__.py" else p.parent)


def _describe(exc: BaseException, root: str | None = None) -> str:
    """'Type: message (file:line)'."""
    where = user_frame(exc, root)
    text = f"{type(exc).__name__}: {exc}"
    return f"{text} ({where})" if where else text
