"""One progress-bar factory: tqdm, silenced by ``enabled=False`` (no second code path)."""
from __future__ import annotations

from typing import Any


def progress(total: int, desc: str, unit: str = "it", enabled: bool = True, initial: int = 0, **kw: Any):
    """A tqdm bar (``update``, ``set_postfix_str``, ``close``) drawn on stderr only when
    ``enabled``; refreshed at most twice a second so it costs nothing in hot loops."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, disable=not enabled,
                dynamic_ncols=True, mininterval=0.5, **kw)
