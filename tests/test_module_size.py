"""Small modules (the developers' guide): no module of legocli is over 400 lines."""

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"
MAX_LINES = 400


def test_no_module_is_over_400_lines():
    long = {
        str(p.relative_to(PACKAGE.parent)): n
        for p in sorted(PACKAGE.rglob("*.py"))
        if (n := len(p.read_text().splitlines())) > MAX_LINES
    }
    assert not long, f"modules over {MAX_LINES} lines (split them): {long}"
