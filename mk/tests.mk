# tests/: cmocka unit tests of lib/ (plain and under ASan+UBSan), and pytest (+hypothesis) through the binding.
C_TESTS := $(patsubst tests/c/%.c,%,$(sort $(wildcard tests/c/test_*.c)))
C_TEST_BINS := $(addprefix $(BUILD)/tests/,$(C_TESTS))
C_SAN_BINS := $(addprefix $(BUILD)/tests-san/,$(C_TESTS))
TEST_HDRS := $(wildcard tests/c/*.h) tests/vectors/golden_runner.h
# golden vectors (tests/vectors/golden.c, written by gen_golden.py) are linked into every C test binary
GOLDEN_SRCS := tests/vectors/golden.c tests/vectors/golden_runner.c

$(BUILD)/tests/%: tests/c/%.c $(LIB_SRCS) $(GOLDEN_SRCS) $(LIB_HDRS) $(TEST_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(WARN) -O2 -g -Ilib/include -Itests/c -Itests/vectors $< $(LIB_SRCS) $(GOLDEN_SRCS) -o $@ -lcmocka -lm
$(BUILD)/tests-san/%: tests/c/%.c $(LIB_SRCS) $(GOLDEN_SRCS) $(LIB_HDRS) $(TEST_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(SAN_CFLAGS) -Itests/c -Itests/vectors $< $(LIB_SRCS) $(GOLDEN_SRCS) -o $@ -lcmocka -lm

.PHONY: test-c test-c-san test-python
# cmocka tests run from the top folder (they read tests/vectors/).
test-c: $(C_TEST_BINS)
	@set -e; for t in $^; do echo "== $$(basename $$t)"; $$t; done
test-c-san: $(C_SAN_BINS)
	@set -e; for t in $^; do echo "== $$(basename $$t) (asan+ubsan)"; ASAN_OPTIONS=detect_leaks=1 $$t; done
# the bench extra too: the frame-convention tests check each competitor library itself (tests/python/test_compare_frames.py)
test-python: $(BUILD)/libimuq.so $(VENV_STAMP) $(BENCH_PY_STAMP)
	$(VPY) -m pytest -q tests/python

TEST_TARGETS += lib-arm test-c test-c-san test-python
