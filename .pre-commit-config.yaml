# The same checks as .ci/run's maintainer's gate, run on commit: `pip install pre-commit
# && pre-commit install`. They use the tools of the active environment (pip install '.[test]').
repos:
  - repo: local
    hooks:
      - id: cargo-fmt
        name: cargo fmt --check
        entry: cargo fmt --all --check
        language: system
        types: [rust]
        pass_filenames: false
      - id: cargo-clippy
        name: cargo clippy -D warnings
        entry: cargo clippy --workspace --all-targets -- -D warnings
        language: system
        types: [rust]
        pass_filenames: false
      - id: ruff-check
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
        pass_filenames: false
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: system
        types: [python]
        pass_filenames: false
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        types_or: [python, pyi]
        pass_filenames: false
      - id: stubtest
        name: mypy.stubtest railcrash._core (the installed extension against its stub)
        entry: python -m mypy.stubtest railcrash._core
        language: system
        files: ^(python/railcrash/_core\.pyi|crates/railcrash-py/)
        pass_filenames: false
