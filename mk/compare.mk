# bench (host side): side-by-side accuracy against Fusion/Madgwick/Mahony, and host throughput of the C replay.
# The competitor libraries are the bench extra of host/pyproject.toml, installed into .venv on first use.
BENCH_PY_STAMP := $(BUILD)/.bench-extra-installed
$(BENCH_PY_STAMP): host/pyproject.toml $(VENV_STAMP)
	@bash scripts/ensure-extra.sh $(VENV) bench
	@mkdir -p $(@D) && touch $@

.PHONY: bench-compare bench-host
bench-compare: $(BUILD)/libimuq.so $(BENCH_PY_STAMP)
	$(VPY) bench/compare_filters.py --out $(BUILD)/bench/compare.md
BENCH_TARGETS += bench-compare

# host driver for callgrind: the library as the host links it (build/libimuq.a, -O2)
$(BUILD)/bench/host/host_replay: bench/host_replay.c $(BUILD)/libimuq.a
	@mkdir -p $(@D)
	$(CC) $(WARN) -O2 -g -Ilib/include $< $(BUILD)/libimuq.a -lm -o $@
bench-host: $(BUILD)/bench/host/host_replay $(BUILD)/libimuq.so $(VENV_STAMP) $(DEPS_STAMP)
	$(VPY) bench/host_throughput.py $(BUILD)
BENCH_TARGETS += bench-host
