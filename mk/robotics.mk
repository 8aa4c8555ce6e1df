# bench (robotics data): imuq Q16 / float and VQF on real PX4 flight logs (../shared/data/px4-ulog beside the
# repository; skipped when absent) against the autopilot's own EKF2 attitude; the table goes to build/bench/px4.md
.PHONY: bench-px4
bench-px4: $(BUILD)/libimuq.so $(BENCH_PY_STAMP)
	$(VPY) bench/px4.py --out $(BUILD)/bench/px4.md
BENCH_TARGETS += bench-px4
