# Checks run on `git commit` (and by `pre-commit run --all-files`) before review sees a change.
#
# pre-commit is a developer tool, not a dependency of the library or of its tests: it is not in
# environment.txt, and .ci/run does not need it (CI runs `ruff check .` itself and
# tests/test_notebooks_clean.py fails on a notebook committed with outputs). Set up once:
#     python -m pip install pre-commit==4.7.0 && pre-commit install
#
# Local hooks with pinned PyPI packages: pre-commit builds each hook's environment from PyPI
# alone (no hook repository to clone), and ruff is the exact version pinned in environment.txt,
# so the hook and CI judge the same code the same way (rules: [tool.ruff] in pyproject.toml).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check (pyproject.toml rules, notebooks included)
        language: python
        additional_dependencies: ["ruff==0.17.5"]
        entry: ruff check --force-exclude
        types_or: [python, pyi, jupyter]
        require_serial: true
      # Output stripping: ruff lints notebooks but never touches their outputs; nbstripout
      # removes outputs, execution counts and saved widget state (kernelspec and language_info
      # stay), which is what tests/test_notebooks_clean.py checks. --keep-id: the cells keep
      # their ids (by default nbstripout renumbers them 0, 1, 2, …, rewriting every cell of a
      # notebook in the diff whenever one cell is inserted).
      - id: nbstripout
        name: nbstripout (commit notebooks without outputs)
        language: python
        additional_dependencies: ["nbstripout==0.9.1"]
        entry: nbstripout --keep-id
        types: [jupyter]
