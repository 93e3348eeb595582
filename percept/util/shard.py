"""One sharding syntax for every stage: ``shard="i/n"`` takes the items ``k`` with
``k % n == i`` (eval: episodes in suite order; generate: dataset shards).

>>> parse_shard("1/4"), parse_shard(None)
((1, 4), (0, 1))
>>> parse_shard("4/4")
Traceback (most recent call last):
...
ValueError: shard='4/4': need 0 <= i < n in 'i/n'
"""
from __future__ import annotations


def parse_shard(shard: str | None, key: str = "shard") -> tuple[int, int]:
    """``"i/n"`` -> ``(i, n)``; None or ``""`` -> ``(0, 1)``. Errors name ``key``."""
    if shard in (None, ""):
        return 0, 1
    try:
        i, n = (int(x) for x in str(shard).split("/"))
    except ValueError:
        raise ValueError(f"{key} must look like 'i/n' (e.g. 0/2), got {shard!r}") from None
    if not (n >= 1 and 0 <= i < n):
        raise ValueError(f"{key}={shard!r}: need 0 <= i < n in 'i/n'")
    return i, n


def shard_label(shard: str | None) -> str:
    """``"1/4"`` -> ``"shard-1of4"`` (a folder name); ``""`` for no sharding."""
    i, n = parse_shard(shard)
    return "" if n == 1 else f"shard-{i}of{n}"
