# One set of commands for people and CI. Warnings are errors.
PYTHON ?= python3

.PHONY: install test lint rust-test py-test

install:
	$(PYTHON) -m pip install -e '.[test]'

lint:
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(PYTHON) -m ruff check python tests benchmarks
	$(PYTHON) -m ruff format --check python tests benchmarks

rust-test:
	cargo test --workspace --exclude mrsfd-py

py-test:
	$(PYTHON) -m pytest -q tests

test: install lint rust-test py-test
