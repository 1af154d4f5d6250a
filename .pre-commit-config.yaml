# ruff as CI runs it (.ci/run): `pip install pre-commit && pre-commit install`
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ["ruff>=0.5"]
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude --check
        language: python
        additional_dependencies: ["ruff>=0.5"]
        types_or: [python, pyi]
