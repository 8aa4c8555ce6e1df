# lib/: the portable C99 library, for the host (static + shared) and for Cortex-M0 / Cortex-M4F.
LIB_SRCS := $(sort $(wildcard lib/src/*.c))
LIB_HDRS := $(wildcard lib/include/imuq/*.h lib/src/*.h)
HOST_OBJS := $(patsubst lib/src/%.c,$(BUILD)/host/%.o,$(LIB_SRCS))
M0_OBJS := $(patsubst lib/src/%.c,$(BUILD)/m0/%.o,$(LIB_SRCS))
M4F_OBJS := $(patsubst lib/src/%.c,$(BUILD)/m4f/%.o,$(LIB_SRCS))
M3_OBJS := $(patsubst lib/src/%.c,$(BUILD)/m3/%.o,$(LIB_SRCS))
M7_OBJS := $(patsubst lib/src/%.c,$(BUILD)/m7/%.o,$(LIB_SRCS))
M33_OBJS := $(patsubst lib/src/%.c,$(BUILD)/m33/%.o,$(LIB_SRCS))

$(BUILD)/host/%.o: lib/src/%.c $(LIB_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -c $< -o $@
$(BUILD)/m0/%.o: lib/src/%.c $(LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(M0_FLAGS) $(ARM_CFLAGS) -c $< -o $@
$(BUILD)/m3/%.o: lib/src/%.c $(LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(M3_FLAGS) $(ARM_CFLAGS) -c $< -o $@
$(BUILD)/m4f/%.o: lib/src/%.c $(LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(M4F_FLAGS) $(ARM_CFLAGS) -c $< -o $@

$(BUILD)/m7/%.o: lib/src/%.c $(LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(M7_FLAGS) $(ARM_CFLAGS) -c $< -o $@
$(BUILD)/m33/%.o: lib/src/%.c $(LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(M33_FLAGS) $(ARM_CFLAGS) -c $< -o $@
$(BUILD)/m7/libimuq.a: $(M7_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^
$(BUILD)/m33/libimuq.a: $(M33_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^

$(BUILD)/libimuq.a: $(HOST_OBJS)
	rm -f $@ && ar rcs $@ $^
$(BUILD)/libimuq.so: $(HOST_OBJS)
	$(CC) -shared -o $@ $^ -lm
$(BUILD)/m0/libimuq.a: $(M0_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^
$(BUILD)/m3/libimuq.a: $(M3_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^
$(BUILD)/m4f/libimuq.a: $(M4F_OBJS)
	rm -f $@ && $(ARM_AR) rcs $@ $^

.PHONY: lib lib-arm check-freestanding
lib: $(BUILD)/libimuq.a $(BUILD)/libimuq.so
# The Cortex-M builds prove the library is freestanding (see scripts/check-freestanding.sh).
lib-arm: $(BUILD)/m0/libimuq.a $(BUILD)/m3/libimuq.a $(BUILD)/m4f/libimuq.a
	@bash scripts/check-freestanding.sh $(BUILD)/m0 $(BUILD)/m4f
check-freestanding: lib-arm

ALL_TARGETS += lib lib-arm
SIZE_TARGETS += lib-arm

# The checker itself must be able to fail: an integer-path object that uses soft-float is rejected.
.PHONY: test-freestanding-check
test-freestanding-check: $(DEPS_STAMP)
	@mkdir -p $(BUILD)/fscheck && rm -f $(BUILD)/fscheck/*.o
	@$(ARM_CC) $(M0_FLAGS) $(ARM_CFLAGS) -c tests/freestanding/uses_float.c -o $(BUILD)/fscheck/uses_float.o
	@if bash scripts/check-freestanding.sh $(BUILD)/fscheck >/dev/null 2>&1; then \
	  echo "check-freestanding.sh accepted a soft-float object" >&2; exit 1; \
	else echo "freestanding checker rejects soft-float in integer objects: OK"; fi
TEST_TARGETS += test-freestanding-check

# One prefix: every global symbol of the static libraries starts with imuq_ (scripts/check-symbols.sh).
.PHONY: test-symbols
test-symbols: $(BUILD)/libimuq.a $(BUILD)/m0/libimuq.a $(BUILD)/m4f/libimuq.a
	@bash scripts/check-symbols.sh nm $(BUILD)/libimuq.a $(ARM_NM) $(BUILD)/m0/libimuq.a $(ARM_NM) $(BUILD)/m4f/libimuq.a
TEST_TARGETS += test-symbols
