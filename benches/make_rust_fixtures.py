"""Write the scenarios the Rust benchmark and tests run (crates/railcrash-core/benches/fixtures/)
from the presets, so that the Rust side never repeats the schema's defaults:

    python benches/make_rust_fixtures.py
"""

from __future__ import annotations

import json
from pathlib import Path

import railcrash

FIXTURES = Path(__file__).resolve().parents[1] / "crates" / "railcrash-core" / "benches" / "fixtures"


def main() -> None:
    FIXTURES.mkdir(parents=True, exist_ok=True)
    for name in ("b1", "reference-1d", "reference-3d", "single-absorber"):
        spec = railcrash.presets.get(name).to_spec()
        (FIXTURES / f"{name}.json").write_text(json.dumps(spec, indent=None, sort_keys=True) + "\n")
        print("wrote", FIXTURES / f"{name}.json")


if __name__ == "__main__":
    main()
