# The checks .ci/run makes besides the tests, run on each commit: `pre-commit install` once
# (pip install -e '.[dev]' brings pre-commit, ruff and mypy). Local hooks run the tools
# installed in this environment, so a commit needs no network and uses the same versions
# as CI. Run them all by hand with `pre-commit run --all-files`.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: system
        types: [python]
      - id: mypy
        name: mypy slipmj
        # The whole package at once (as CI checks it), not file by file.
        entry: mypy slipmj
        language: system
        pass_filenames: false
        types: [python]
