# Set-up and the two everyday commands:
#   make episode   set up .venv if needed, then run one episode on the embedded simulator
#   make test      set up .venv if needed, then run the whole test suite
# Set-up steps run only when their inputs changed, and stay quiet otherwise.

PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMPS := $(VENV)/.amslam
LOG := $(VENV)/setup.log
ABS_VENV := $(abspath $(VENV))

PY_PACKAGES := $(sort $(dir $(wildcard src/amslam_*/setup.py)))
PY_PACKAGE_FILES := $(wildcard src/amslam_*/setup.py src/amslam_*/setup.cfg src/amslam_*/package.xml)
MSG_FILES := $(wildcard src/amslam_msgs/msg/*.msg src/amslam_msgs/srv/*.srv) \
	src/amslam_msgs/CMakeLists.txt src/amslam_msgs/package.xml cmake/wheel_include_fixup.cmake

# Runs a set-up step with its output in $(LOG); on failure shows the end of the log.
define quietly
	@echo "[setup] $(1)"
	@{ $(2); } >>$(LOG) 2>&1 || { echo "[setup] failed: $(1); the end of $(LOG):"; tail -n 40 $(LOG); exit 1; }
endef

.PHONY: venv episode test test-fast check lint typecheck bench clean-build

venv: $(STAMPS)/packages
	@:

$(STAMPS)/deps: requirements.txt
	@mkdir -p $(STAMPS)
	$(call quietly,creating $(VENV) and installing requirements.txt,\
		test -x $(BIN)/python || $(PYTHON) -m venv $(VENV); \
		$(BIN)/python -m pip install --disable-pip-version-check -q -r requirements.txt)
	@touch $@

# amslam_msgs: an ament_cmake interface package built by the real rosidl generators, installed
# into the venv prefix (where the wheels' own ROS packages live).
$(STAMPS)/msgs: $(STAMPS)/deps $(MSG_FILES)
	$(call quietly,building amslam_msgs with rosidl into $(VENV),\
		export PATH="$(ABS_VENV)/bin:$$PATH" AMENT_PREFIX_PATH="$(ABS_VENV)" \
			CMAKE_PREFIX_PATH="$(ABS_VENV)"; \
		cmake -S src/amslam_msgs -B build/amslam_msgs -DCMAKE_INSTALL_PREFIX="$(ABS_VENV)" \
			-DPython3_EXECUTABLE="$(ABS_VENV)/bin/python" -DBUILD_TESTING=OFF \
			-DCMAKE_PROJECT_INCLUDE="$(abspath cmake/wheel_include_fixup.cmake)" && \
		cmake --build build/amslam_msgs -j2 && cmake --install build/amslam_msgs && \
		$(BIN)/python -c "import amslam_msgs.msg; import amslam_msgs.srv")
	@touch $@

# The ament_python packages, installed editable (code changes need no reinstall).
$(STAMPS)/packages: $(STAMPS)/msgs $(PY_PACKAGE_FILES)
	$(call quietly,installing the amslam Python packages (editable),\
		for pkg in $(PY_PACKAGES); do \
			$(BIN)/python -m pip install --disable-pip-version-check -q --no-deps \
				--no-build-isolation -e $$pkg || exit 1; \
		done)
	@touch $@

episode: venv
	@$(BIN)/python orchestrate.py episode

test: venv
	@$(BIN)/python -m pytest -q

# Unit tests of the cores: no node processes, no ALFRED data, no slow ones (under a minute).
test-fast: venv
	@$(BIN)/python -m pytest -q -m "not graph and not data and not slow"

# What CI checks before the tests: lint, types, the fast tests.
check: lint typecheck test-fast

lint: venv
	@$(BIN)/ruff check .

typecheck: venv
	@$(BIN)/mypy

bench: venv
	@$(BIN)/python bench/transport.py

clean-build:
	rm -rf build $(STAMPS)
