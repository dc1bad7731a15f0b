"""Running the decoder tests with each hot loop: the C speed-up (where built) and pure Python."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import pytest

from creature_tui.protocol import decoder, speedups

IMPLS = ["c", "python"]


@contextlib.contextmanager
def using(name: str) -> Iterator[None]:
    """The Decoder's block loop set to `name` for the duration; skips "c" where it is not built."""
    if name == "c" and speedups.c_decode_block is None:
        pytest.skip("the C speed-up is not built here (test_speedups_built says why)")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(decoder, "c_decode_block", speedups.c_decode_block if name == "c" else None)
        yield
