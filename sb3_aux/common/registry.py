"""Registries of named classes (the aux tasks', the aux weightings'): a dict and its class decorator."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

ClassT = TypeVar("ClassT", bound=type)


def register_in(registry: dict[str, type], base: type, kind: str, decorator: str, name: str) -> Callable[[ClassT], ClassT]:
    """A class decorator that registers a subclass of ``base`` under ``name`` in ``registry`` and sets
    its ``name``; ``kind`` (e.g. "aux task") and ``decorator`` (its decorator's name) word the errors.

    :raises TypeError: it decorates something else than a subclass of ``base``
    :raises ValueError: ``name`` is registered to another class (one defined again, as on a module
        reload, replaces its earlier self)
    """

    def register(registered_class: ClassT) -> ClassT:
        if not (isinstance(registered_class, type) and issubclass(registered_class, base)):
            raise TypeError(f"{decorator}({name!r}) decorates {base.__name__} subclasses, got {registered_class!r}")
        registered = registry.get(name)
        if registered is not None and registered.__qualname__ != registered_class.__qualname__:
            raise ValueError(f"{kind} name {name!r} is already registered to {registered.__qualname__}")
        registered_class.name = name
        registry[name] = registered_class
        return registered_class

    return register
