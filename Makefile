# Two commands do all the set-up on a fresh machine:
#   make run    runs the default scenario headless and offline, writes out/
#   make test   runs the test suite
# Both create .venv with a Python >= 3.12 (python3.13 / python3.12 on PATH,
# else one that pyenv has installed), `pip install -e .[test]` (its output goes
# to .venv/pip-install.log, shown when it fails), and convert the Panda meshes.
# A second call reuses .venv; it is rebuilt when pyproject.toml changes.

VENV      := .venv
STAMP     := $(VENV)/.impact_drake_installed
PIP_LOG   := $(VENV)/pip-install.log
SCENARIO  ?= diagrams/experiment1.yaml
MESHCAT_PORT ?= 7000
PYTEST_ARGS ?=

.PHONY: run test test-fast live setup clean

run: $(STAMP)
	$(VENV)/bin/impact-drake simulate $(SCENARIO) --out out

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -rs $(PYTEST_ARGS)

# The suite without the tests marked slow (closed loops, clusters, Chromium, installs).
test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q -rs -m "not slow" $(PYTEST_ARGS)

# Serves live Meshcat on MESHCAT_PORT (prints its URL), waits until a browser
# opens it (or Enter is pressed), runs SCENARIO, then keeps serving the replay.
live: $(STAMP)
	$(VENV)/bin/impact-drake simulate $(SCENARIO) --out out --meshcat --meshcat-port $(MESHCAT_PORT)

setup: $(STAMP)

$(STAMP): pyproject.toml
	@python="$$(sh -c '\
	  ok() { "$$1" -c "import sys; sys.exit(sys.version_info < (3, 12))" >/dev/null 2>&1; }; \
	  for c in python3.13 python3.12 python3; do \
	    p=$$(command -v $$c 2>/dev/null) && ok "$$p" && { echo "$$p"; exit 0; }; \
	  done; \
	  root=$$(pyenv root 2>/dev/null || echo "$$HOME/.pyenv"); \
	  for p in $$(ls -d "$$root"/versions/3.1[2-9]* 2>/dev/null | sort -rV); do \
	    ok "$$p/bin/python" && { echo "$$p/bin/python"; exit 0; }; \
	  done; exit 1')" || { \
	  echo "error: impact_drake needs Python >= 3.12 (drake 1.58 has no wheel for 3.11)." >&2; \
	  echo "       Install python3.12 or python3.13 (e.g. 'pyenv install 3.12'), then re-run make." >&2; \
	  exit 1; }; \
	echo "Using $$python ($$($$python --version))"; \
	rm -rf $(VENV); \
	"$$python" -m venv $(VENV) && \
	echo "Installing drake and the other dependencies into $(VENV) (about a minute; log: $(PIP_LOG)) ..." && \
	{ $(VENV)/bin/python -m pip install --upgrade pip > $(PIP_LOG) 2>&1 && \
	  $(VENV)/bin/python -m pip install -e ".[test]" >> $(PIP_LOG) 2>&1 || \
	  { tail -n 40 $(PIP_LOG) >&2; echo "error: pip install failed; the whole log is $(PIP_LOG)" >&2; exit 1; }; } && \
	echo "Converting the Panda meshes ..." && \
	$(VENV)/bin/python -m impact_drake.meshes && \
	touch $(STAMP) && echo "Set-up done: run commands as $(VENV)/bin/impact-drake ... (or '. $(VENV)/bin/activate')"

clean:
	rm -rf $(VENV) out models/meshes
