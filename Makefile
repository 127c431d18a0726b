# racket_impact_ros: the two commands of a fresh machine are `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
PY := $(VENV)/bin/python

.PHONY: setup system-deps run test bench clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py setup.cfg package.xml
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 10), "Python 3.10 or newer is required"'
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation --use-pep517 -e .
	$(PY) -m racket_impact_ros.compile_kernels
	@touch $(STAMP)

run: setup
	$(VENV)/bin/racket-impact live --strokes 24 --rate-factor 2 --out sessions/latest

# the two-host reliability tests need network namespaces, veth and iptables: as root,
# install what is missing (Debian); otherwise those tests say why they skip
system-deps:
	@if [ "$$(id -u)" = "0" ] && { ! command -v iptables >/dev/null 2>&1 || ! command -v ip >/dev/null 2>&1; }; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq iptables iproute2 >/dev/null) \
	    || echo "note: iptables/iproute2 not installed; the two-host tests will skip"; \
	fi

# two pytest-xdist workers (most tests wait on node processes; test/domains.py keeps the
# workers' ROS domains apart); TEST_JOBS=0 runs the suite in this process, without xdist
TEST_JOBS ?= 2

test: setup system-deps
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadscope test

bench: setup
	$(PY) bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info
