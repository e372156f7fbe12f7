# make demo | make test | make bench | make setup | make figures | make bag
# make docker-base | make docker | make test-docker (docs/docker.md)
# Everything installs into .venv from the repository's own files; Debian's cmake and g++ are
# installed only when missing (they build the custom ROS 2 messages).

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
VBI := $(VENV)/bin/vbi
SETUP_STAMP := $(VENV)/.vbi-setup
IFACE_STAMP := $(VENV)/.vbi-interfaces
IFACE_DIR := ros2_pkgs/vbi_interfaces
IFACE_SRC := $(wildcard $(IFACE_DIR)/msg/*.msg) $(IFACE_DIR)/CMakeLists.txt \
             $(IFACE_DIR)/package.xml $(IFACE_DIR)/pyproject.toml
# tf2_msgs/msg/TFMessage (/tf, /tf_static), vendored from ros2/geometry2: there is no wheel.
TF2_STAMP := $(VENV)/.vbi-tf2-msgs
TF2_DIR := ros2_pkgs/tf2_msgs
TF2_SRC := $(wildcard $(TF2_DIR)/msg/*.msg) $(TF2_DIR)/CMakeLists.txt \
           $(TF2_DIR)/package.xml $(TF2_DIR)/pyproject.toml
# The worked example of docs/your_estimator.md: a plug-in package of its own, installed
# editable (pure Python, offline: no dependencies fetched, no build isolation).
EXAMPLE_STAMP := $(VENV)/.vbi-example-estimator
EXAMPLE_DIR := examples/external_estimator
OUT ?= out
RTF ?= 0
PYTEST_ARGS ?=
# Test processes (pytest-xdist): the ROS tests spend most of their time waiting on the graph,
# so two share the CI's two cores well; PYTEST_JOBS=0 runs the suite in one process.
PYTEST_JOBS ?= 2

# A flag of the ROS wheels' bootstrapper, set in every Python process of a venv that has them:
# inherited by our venv's interpreter it would skip setting the library path.
unexport _ROS_WHEELS_BOOTSTRAP_COMPLETE
unexport AMENT_PREFIX_PATH

.PHONY: setup test test-fast lint demo figures bag bench clean js browser docker-base docker \
        docker-wheels test-docker

setup: $(SETUP_STAMP) $(IFACE_STAMP) $(TF2_STAMP) $(EXAMPLE_STAMP)

$(VPY):
	$(PYTHON) -m venv $(VENV)

$(SETUP_STAMP): pyproject.toml | $(VPY)
	$(VPY) -m pip install --quiet --disable-pip-version-check pip==25.3
	$(VPY) -m pip install --quiet --disable-pip-version-check -e '.[dev,interfaces-build]'
	touch $@

$(IFACE_STAMP): $(SETUP_STAMP) $(IFACE_SRC)
	@command -v cmake >/dev/null && command -v g++ >/dev/null || { \
	  echo "installing Debian's cmake and g++ (needed to build $(IFACE_DIR))"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq cmake g++; }
	@echo "building $(IFACE_DIR) (about 30 s)"
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VPY) -m pip install --quiet \
	  --disable-pip-version-check --no-build-isolation ./$(IFACE_DIR)
	touch $@

# Built after vbi_interfaces, which installs cmake and g++ when they are missing.
$(TF2_STAMP): $(IFACE_STAMP) $(TF2_SRC)
	@echo "building $(TF2_DIR) (about 30 s)"
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VPY) -m pip install --quiet \
	  --disable-pip-version-check --no-build-isolation ./$(TF2_DIR)
	touch $@

$(EXAMPLE_STAMP): $(SETUP_STAMP) $(EXAMPLE_DIR)/pyproject.toml
	$(VPY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
	  -e ./$(EXAMPLE_DIR)
	touch $@

# Foxglove's own decoding libraries (pinned in tests/js/package-lock.json), for the tests that
# decode bags with them (tests/ros/test_tf.py). Needs node and npm; without npm the tests say
# so and skip that check.
JS_STAMP := tests/js/node_modules/.vbi-js

js: $(JS_STAMP)

$(JS_STAMP): tests/js/package.json tests/js/package-lock.json
	@if command -v npm >/dev/null; then \
	  cd tests/js && npm ci --no-audit --no-fund --loglevel=error && touch node_modules/.vbi-js; \
	else echo "npm not found: the Foxglove decoding check of tests/ros/test_tf.py is skipped"; fi

# Debian's Chromium, for the test that renders a campaign's report.html headless
# (tests/test_campaign_report.py); installed only when missing, and where apt cannot install
# it that test checks the page with a parser and skips the rendering, saying so.
browser:
	@command -v chromium >/dev/null || { \
	  echo "installing Debian's chromium (renders report.html in the tests)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  { $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq chromium; } || \
	  echo "chromium not installed: the report's rendering test is skipped"; }

lint: setup
	$(VENV)/bin/ruff check sim_core ros2_pkgs/vbi_ros tests benchmarks
	$(VENV)/bin/ruff format --check sim_core ros2_pkgs/vbi_ros tests benchmarks
	$(VENV)/bin/mypy

test: setup lint js browser
	$(VPY) -m pytest -n $(PYTEST_JOBS) $(PYTEST_ARGS)

test-fast: setup
	$(VPY) -m pytest -n $(PYTEST_JOBS) -m "not slow" $(PYTEST_ARGS)

# The demo's graph hears only this host unless the caller says otherwise.
demo figures bag: export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

# Ten KPH crossings there and back: the passes after which the estimator confirms L1 in 90 %
# of seeds on field sensors (docs/estimator.md); about 100 s at RTF 0 here.
DEMO_SCENARIO ?= scenarios/kph_ten_passes.toml

demo: setup
	$(VBI) modes --preset kph --count 12
	rm -rf $(OUT)/demo && mkdir -p $(OUT)/demo
	$(VBI) launch --scenario $(DEMO_SCENARIO) --real-time-factor $(RTF) --vertical --record $(OUT)/demo/bag
	$(VBI) info $(OUT)/demo/bag
	$(VBI) identify $(OUT)/demo/bag --scenario $(DEMO_SCENARIO)
	$(VBI) identify --channel vertical $(OUT)/demo/bag --scenario $(DEMO_SCENARIO)
	$(VBI) plot simulate --preset kph --out $(OUT)/demo/crossing.png
	$(VBI) plot modes --preset kph --out $(OUT)/demo/modes.png
	@echo "demo outputs in $(OUT)/demo: bag/, crossing.png, modes.png"

# The sample bag: one KPH crossing at 72 km/h in a 20 m/s cross wind, recorded from the live
# graph, then copied canonically (stamps as log times, sorted; /diagnostics, which holds
# wall-clock figures, left out) so that the same scenario and seed give the same bytes.
SAMPLE_BAG := bags/kph_72kmh_crosswind
bag: setup
	rm -rf $(OUT)/bag-raw $(SAMPLE_BAG)
	mkdir -p $(OUT) bags
	$(VBI) launch --preset kph --real-time-factor 0 --record $(OUT)/bag-raw
	$(VBI) bag canonical $(OUT)/bag-raw -o $(SAMPLE_BAG) --exclude-topics /diagnostics
	$(VBI) info $(SAMPLE_BAG)

# The README's figures, computed from the built-in scenarios.
figures: setup
	mkdir -p docs/figures
	$(VBI) plot modes --preset kph --out docs/figures/kph_modes.png
	$(VBI) plot wind --preset kph --out docs/figures/kph_wind.png
	$(VBI) plot simulate --preset kph --out docs/figures/kph_crossing.png
	$(VBI) plot simulate --preset yang2004 --out docs/figures/yang2004_crossing.png
	for grade in bmi088 adxl355 mti300; do \
		$(VBI) plot allan --grade $$grade --out docs/figures/allan_$$grade.png; done

bench: setup
	$(VPY) benchmarks/run_all.py

clean:
	rm -rf $(OUT) $(IFACE_DIR)/build $(TF2_DIR)/build tests/js/node_modules .pytest_cache .ruff_cache

# The Docker image (docs/docker.md), built with no registry and no network inside the build:
# the wheels of the venv's exact versions (pip freeze: constraints.txt) are fetched here into
# DOCKER_WHEELS, with the messages built as wheels by the venv's build dependencies; the
# Dockerfile installs from them with --no-index. The base image: vbi-base:bookworm if `make
# docker-base` has made it, else python:3.11-slim (from a registry); BASE_IMAGE=... chooses.
DOCKER_IMAGE ?= vbi:latest
DOCKER_BASE_IMAGE ?= vbi-base:bookworm
DOCKER_WHEELS := out/docker/wheels
DOCKER_WHEELS_STAMP := $(DOCKER_WHEELS)/.complete
# The apt sources of the base image: this host's own (a bookworm host's deb822 file, as
# mmdebstrap takes it); set BOOKWORM_SOURCES to a sources file of bookworm elsewhere.
BOOKWORM_SOURCES ?= $(firstword $(wildcard /etc/apt/sources.list.d/debian.sources \
                      /etc/apt/sources.list))

docker-wheels: $(DOCKER_WHEELS_STAMP)

$(DOCKER_WHEELS_STAMP): pyproject.toml $(SETUP_STAMP) $(IFACE_STAMP) $(TF2_STAMP)
	rm -rf $(DOCKER_WHEELS) && mkdir -p $(DOCKER_WHEELS)
	$(VPY) -m pip freeze --exclude-editable --all | grep -v -e ' @ ' -e '^setuptools==' > $(DOCKER_WHEELS)/constraints.txt
	$(VPY) -c 'import tomllib; d = tomllib.load(open("pyproject.toml", "rb")); print("\n".join(d["project"]["dependencies"] + d["build-system"]["requires"]))' \
	  > $(DOCKER_WHEELS)/requirements.txt
	@echo "fetching the image's wheels into $(DOCKER_WHEELS) (the venv's versions)"
	$(VPY) -m pip wheel --quiet --disable-pip-version-check -w $(DOCKER_WHEELS) \
	  -c $(DOCKER_WHEELS)/constraints.txt -r $(DOCKER_WHEELS)/requirements.txt pip
	@echo "building the messages as wheels (about a minute)"
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VPY) -m pip wheel --quiet --disable-pip-version-check \
	  --no-deps --no-build-isolation -w $(DOCKER_WHEELS) ./$(IFACE_DIR) ./$(TF2_DIR)
	touch $@

# Debian bookworm with python3.11 as a local base image, from Debian's mirror (no registry).
docker-base:
	@[ -n "$(BOOKWORM_SOURCES)" ] || { echo "no apt sources file of bookworm on this host: set BOOKWORM_SOURCES"; exit 2; }
	@command -v mmdebstrap >/dev/null || { \
	  echo "installing Debian's mmdebstrap (needed to make the base image)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq mmdebstrap; }
	sh docker/engine.sh
	mkdir -p out/docker
	@echo "making $(DOCKER_BASE_IMAGE) with mmdebstrap (about a minute)"
	nice -n 10 mmdebstrap --quiet --variant=minbase --include=python3,passwd --components=main \
	  --dpkgopt='path-exclude=/usr/share/man/*' --dpkgopt='path-exclude=/usr/share/doc/*' \
	  --dpkgopt='path-exclude=/usr/share/locale/*' --dpkgopt='path-exclude=/usr/share/info/*' \
	  bookworm out/docker/base.tar $(BOOKWORM_SOURCES)
	docker import --change 'ENV LANG=C.UTF-8' --change 'CMD ["python3"]' \
	  out/docker/base.tar $(DOCKER_BASE_IMAGE)
	rm -f out/docker/base.tar
	@docker image inspect $(DOCKER_BASE_IMAGE) --format \
	  '$(DOCKER_BASE_IMAGE): {{.Size}} bytes ({{ .Architecture }})'

docker: $(DOCKER_WHEELS_STAMP)
	@sh docker/engine.sh
	@base="$(BASE_IMAGE)"; \
	if [ -z "$$base" ]; then \
	  if docker image inspect $(DOCKER_BASE_IMAGE) >/dev/null 2>&1; then base=$(DOCKER_BASE_IMAGE); \
	  else base=python:3.11-slim; fi; \
	fi; \
	echo "building $(DOCKER_IMAGE) on $$base"; \
	start=$$(date +%s); \
	nice -n 10 docker build --build-arg BASE_IMAGE=$$base -f docker/Dockerfile \
	  -t $(DOCKER_IMAGE) . || exit 1; \
	echo "$(DOCKER_IMAGE): built in $$(( $$(date +%s) - start )) s, $$(docker image inspect \
	  $(DOCKER_IMAGE) --format '{{.Size}}') bytes"

# The docker tests (tests/test_docker_image.py, marker docker): the image from a clean checkout,
# the compose graph and the campaign profile. Not part of `make test` (pyproject's addopts
# deselect the marker there).
test-docker: setup $(DOCKER_WHEELS_STAMP)
	$(VPY) -m pytest -p no:xdist -m docker -v $(PYTEST_ARGS) tests/test_docker_image.py
