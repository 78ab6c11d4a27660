"""Write the scenarios the Rust benchmark and tests run (crates/railcrash-core/benches/fixtures/)
from the presets, so that the Rust side never repeats the schema's defaults:

    python benches/make_rust_fixtures.py          # write them
    python benches/make_rust_fixtures.py --check  # exit 1 if one is stale (CI runs it)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import railcrash

FIXTURES = Path(__file__).resolve().parents[1] / "crates" / "railcrash-core" / "benches" / "fixtures"


def main(check: bool = False) -> int:
    FIXTURES.mkdir(parents=True, exist_ok=True)
    stale = []
    for name in ("b1", "reference-1d", "reference-3d", "single-absorber"):
        spec = railcrash.presets.get(name).to_spec()
        path = FIXTURES / f"{name}.json"
        text = json.dumps(spec, indent=None, sort_keys=True) + "\n"
        if check:
            if not path.exists() or path.read_text() != text:
                stale.append(path.name)
        else:
            path.write_text(text)
            print("wrote", path)
    if stale:
        print(
            f"stale Rust fixtures (the presets changed): {', '.join(stale)}; run python benches/make_rust_fixtures.py",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(check="--check" in sys.argv[1:]))
