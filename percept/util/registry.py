"""Name -> object registries with one error style: an unknown name lists the valid ones.

>>> shapes = Registry("shape")
>>> @shapes.register("box")
... def box(): return "a box"
>>> shapes.get("box")()
'a box'
>>> shapes.names()
['box']
>>> shapes.get("ball")
Traceback (most recent call last):
...
KeyError: "unknown shape 'ball'; valid shape names: box"
"""
from __future__ import annotations

from typing import Callable, Generic, Iterator, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """A named table of factories or classes. ``what``: the word used in error messages."""

    def __init__(self, what: str):
        self.what = what
        self._items: dict[str, T] = {}

    def register(self, name: str, replace: bool = False) -> Callable[[T], T]:
        """Decorator: ``@reg.register("name")``. Registering a taken name is an error unless
        ``replace`` (re-importing a plug-in module registers the same object again: allowed)."""
        def deco(obj: T) -> T:
            self.add(name, obj, replace)
            return obj
        return deco

    def add(self, name: str, obj: T, replace: bool = False) -> None:
        old = self._items.get(name)
        if old is not None and old is not obj and not replace and _qualname(old) != _qualname(obj):
            raise ValueError(f"{self.what} {name!r} is already registered ({_qualname(old)})")
        self._items[name] = obj

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            raise KeyError(f"unknown {self.what} {name!r}; valid {self.what} names: {', '.join(self.names())}") from None

    def remove(self, name: str) -> T:
        """Take ``name`` out and return what was registered (tests that register temporary
        entries clean up with this); an unknown name raises like :meth:`get`."""
        obj = self.get(name)
        del self._items[name]
        return obj

    def names(self) -> list[str]:
        return sorted(self._items)

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._items)


def _qualname(obj: object) -> str:
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"
