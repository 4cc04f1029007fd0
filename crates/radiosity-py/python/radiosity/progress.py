"""Progress callbacks for long calls (``Scene.solve``, ``Solution.render``, ``view_factors``).

A callback is any callable ``callback(stage: str, done: int, total: int)``; it is called on the
calling thread, at most every 50 ms and at the start and end of each stage. An exception it
raises stops the computation and is raised by the call.
"""

from __future__ import annotations

from typing import Any, Optional


class TqdmProgress:
    """One tqdm bar per stage::

        from radiosity.progress import TqdmProgress
        with TqdmProgress() as bar:
            solution = scene.solve(progress=bar)
    """

    def __init__(self, **tqdm_kwargs: Any) -> None:
        from tqdm.auto import tqdm  # type: ignore[import-untyped,unused-ignore]  # optional

        self._tqdm = tqdm
        self._kwargs = tqdm_kwargs
        self._bar: Optional[Any] = None
        self._stage: Optional[str] = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        if stage != self._stage or self._bar is None:
            self.close()
            self._bar = self._tqdm(total=total, desc=stage, **self._kwargs)
            self._stage = stage
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        self._bar = None
        self._stage = None

    def __enter__(self) -> "TqdmProgress":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["TqdmProgress"]
