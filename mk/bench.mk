# bench/: instruction counts of compiled Cortex-M code, run in Unicorn (bench/armcount.py); never asserted in tests.
BENCH_COMMON := bench/bench_mark.c
BENCH_LDFLAGS := -T bench/bench.ld -nostartfiles -Wl,--gc-sections --specs=nano.specs --specs=nosys.specs
$(BUILD)/bench/m0/%.elf: bench/%.c $(BENCH_COMMON) $(BUILD)/m0/libimuq.a
	@mkdir -p $(@D)
	$(ARM_CC) $(M0_FLAGS) $(ARM_CFLAGS) -Ibench $< $(BENCH_COMMON) $(BUILD)/m0/libimuq.a $(BENCH_LDFLAGS) -lm -o $@
$(BUILD)/bench/m4f/%.elf: bench/%.c $(BENCH_COMMON) $(BUILD)/m4f/libimuq.a
	@mkdir -p $(@D)
	$(ARM_CC) $(M4F_FLAGS) $(ARM_CFLAGS) -Ibench $< $(BENCH_COMMON) $(BUILD)/m4f/libimuq.a $(BENCH_LDFLAGS) -lm -o $@
$(BUILD)/bench/m7/%.elf: bench/%.c $(BENCH_COMMON) $(BUILD)/m7/libimuq.a
	@mkdir -p $(@D)
	$(ARM_CC) $(M7_FLAGS) $(ARM_CFLAGS) -Ibench $< $(BENCH_COMMON) $(BUILD)/m7/libimuq.a $(BENCH_LDFLAGS) -lm -o $@
$(BUILD)/bench/m33/%.elf: bench/%.c $(BENCH_COMMON) $(BUILD)/m33/libimuq.a
	@mkdir -p $(@D)
	$(ARM_CC) $(M33_FLAGS) $(ARM_CFLAGS) -Ibench $< $(BENCH_COMMON) $(BUILD)/m33/libimuq.a $(BENCH_LDFLAGS) -lm -o $@

.PHONY: bench-quat
bench-quat: $(BUILD)/bench/m0/quat_bench.elf $(BUILD)/bench/m4f/quat_bench.elf $(VENV_STAMP)
	$(VPY) bench/run_quat_bench.py $(BUILD)
BENCH_TARGETS += bench-quat
