# bench (host side): side-by-side accuracy against VQF/Fusion/Madgwick/Mahony (simulated and real recordings), and
# host throughput of the C replay.
# The competitor libraries are the bench extra of host/pyproject.toml, installed into .venv on first use.
BENCH_PY_STAMP := $(BUILD)/.bench-extra-installed
$(BENCH_PY_STAMP): host/pyproject.toml $(VENV_STAMP)
	@bash scripts/ensure-extra.sh $(VENV) bench
	@mkdir -p $(@D) && touch $@

.PHONY: bench-compare bench-host bench-broad
bench-compare: $(BUILD)/libimuq.so $(BENCH_PY_STAMP)
	$(VPY) bench/compare_filters.py --out $(BUILD)/bench/compare.md
BENCH_TARGETS += bench-compare

# real recordings: the nine BROAD trials (bench/data/broad), imuq Q16 and float beside VQF, Fusion and Madgwick,
# scored with the dataset's metrics; the table goes to build/bench/broad.md
bench-broad: $(BUILD)/libimuq.so $(BENCH_PY_STAMP)
	$(VPY) bench/broad.py --out $(BUILD)/bench/broad.md
	$(VPY) bench/broad.py --decimate 3 --filters q16,f32,vqf --out $(BUILD)/bench/broad-95hz.md
	$(VPY) bench/broad.py --gyro-bias-dps 3,-2,1.5 --filters q16,f32,vqf --out $(BUILD)/bench/broad-bias3.md
	$(VPY) bench/broad.py --decimate 7 --filters q16,f32,vqf --out $(BUILD)/bench/broad-41hz.md
	@# started in motion (issue 18): the initial rest cut away, every rest cut out; at 285.7 and 40.8 Hz
	$(VPY) bench/broad.py --start crop --filters q16,f32,vqf --out $(BUILD)/bench/broad-crop.md
	$(VPY) bench/broad.py --start crop --decimate 7 --filters q16,f32,vqf --out $(BUILD)/bench/broad-crop-41hz.md
	$(VPY) bench/broad.py --start splice --filters q16,f32,vqf --out $(BUILD)/bench/broad-splice.md
	$(VPY) bench/broad.py --start splice --decimate 7 --filters q16,f32,vqf --out $(BUILD)/bench/broad-splice-41hz.md
	@# all fourteen trials (../shared/data/broad-dev beside the checkout), cropped
	@if [ -d ../shared/data/broad-dev ]; then \
	  $(VPY) bench/broad.py --all14 --start crop --filters q16,f32,vqf --out $(BUILD)/bench/broad14-crop.md; \
	  $(VPY) bench/broad9.py --filters q16,f32,vqf9,vqf-offline,fusion9,fusion9-samples,madgwick-marg \
	    --out $(BUILD)/bench/broad14-9axis.md; \
	  $(VPY) bench/broad9.py --decimate 7 --filters q16,f32,vqf9 --out $(BUILD)/bench/broad14-9axis-41hz.md; \
	  $(VPY) bench/broad9.py --start splice --filters q16,f32,vqf9 --out $(BUILD)/bench/broad14-9axis-splice.md; \
	  $(VPY) bench/broad9.py --start splice --decimate 7 --filters q16,f32,vqf9 \
	    --out $(BUILD)/bench/broad14-9axis-splice-41hz.md; \
	else echo "bench-broad: no ../shared/data/broad-dev beside the checkout: the fourteen-trial tables skipped"; fi
BENCH_TARGETS += bench-broad

# host driver for callgrind: the library as the host links it (build/libimuq.a, -O2)
$(BUILD)/bench/host/host_replay: bench/host_replay.c $(BUILD)/libimuq.a
	@mkdir -p $(@D)
	$(CC) $(WARN) -O2 -g -Ilib/include $< $(BUILD)/libimuq.a -lm -o $@
bench-host: $(BUILD)/bench/host/host_replay $(BUILD)/libimuq.so $(VENV_STAMP) $(DEPS_STAMP)
	$(VPY) bench/host_throughput.py $(BUILD)
BENCH_TARGETS += bench-host
