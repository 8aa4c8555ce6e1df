# filter: instruction counts of the 6-axis filter updates on Cortex-M0 / M4F (bench/filter_bench.c, Unicorn).
.PHONY: bench-filter
bench-filter: $(foreach t,m0 m4f m7 m33,$(BUILD)/bench/$(t)/filter_bench.elf) $(VENV_STAMP)
	$(VPY) bench/run_filter_bench.py $(BUILD)
BENCH_TARGETS += bench-filter

# accuracy error budget of the filter on the drone profile (one error source at a time), docs/FILTER.md
.PHONY: bench-filter-budget
bench-filter-budget: $(BUILD)/libimuq.so $(VENV_STAMP)
	$(VPY) bench/filter_budget.py
BENCH_TARGETS += bench-filter-budget

# heading: the 9-axis update (6-axis + a magnetometer sample every 10th) on the same targets (bench/heading_bench.c).
.PHONY: bench-heading
bench-heading: $(foreach t,m0 m4f m7 m33,$(BUILD)/bench/$(t)/heading_bench.elf) $(VENV_STAMP)
	$(VPY) bench/run_heading_bench.py $(BUILD)
BENCH_TARGETS += bench-heading
