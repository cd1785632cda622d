"""The ctypes side of the C helpers' structs is built from the helpers' own description, and checked."""

from __future__ import annotations

import ctypes

import pytest

from orchestrator import batch, cstructs, csloop, native


def test_every_helper_describes_its_structs() -> None:
    described = {name for text in (batch.module().describe(), csloop._module.describe())
                 for name, _, _ in cstructs.parse(text)}
    assert {"Call", "Gather", "Cell", "Stage", "Chain", "Source", "Controller", "Input", "Schedule",
            "Program"} <= described
    assert {"Context", "Pass", "Reduced"} <= set(native._structs)
    assert ctypes.sizeof(csloop.Program) > 0 and csloop.Program.seconds.size == 6 * 8


def test_a_nested_struct_and_an_array_are_laid_out_as_c_says() -> None:
    text = "Inner 16\n a 0 l 1 long\n b 8 d 1 double\nOuter 48\n x 0 i 1 int\n inner 8 S 1 Inner\n f 24 p 3 void *\n"
    built = cstructs.structures(text)
    assert built["Outer"].inner.offset == 8 and built["Outer"].f.size == 24


@pytest.mark.parametrize("text, where", [
    ("S 16\n a 0 l 1 long\n b 4 d 1 double\n", "S.b"),   # a field where ctypes would not put it
    ("S 24\n a 0 l 1 long\n b 8 d 1 double\n", "S:"),    # a size ctypes would not give
])
def test_a_layout_ctypes_would_not_make_is_an_error(text: str, where: str) -> None:
    with pytest.raises(cstructs.LayoutError, match=where):
        cstructs.structures(text)
