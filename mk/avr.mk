# AVR (ATmega328P, the Arduino Uno's chip): the whole library with the house warnings for a CPU whose int has
# 16 bits, and the golden vectors and the filter run on it in simavr against the host build (tests/avr/).
AVR_CC := avr-gcc
AVR_AR := avr-ar
AVR_SIZE := avr-size
AVR_MCU := atmega328p
AVR_CFLAGS := $(WARN) -Os -g -mmcu=$(AVR_MCU) -ffunction-sections -fdata-sections -ffp-contract=off -Ilib/include
AVR_BUILD := $(BUILD)/avr
# (its own lists: this fragment is read before lib.mk)
AVR_LIB_SRCS := $(sort $(wildcard lib/src/*.c))
AVR_LIB_HDRS := $(wildcard lib/include/imuq/*.h lib/src/*.h)
AVR_OBJS := $(patsubst lib/src/%.c,$(AVR_BUILD)/lib/%.o,$(AVR_LIB_SRCS))
AVR_TEST_HDRS := $(wildcard tests/avr/*.h) tests/vectors/golden_runner.h

$(AVR_BUILD)/lib/%.o: lib/src/%.c $(AVR_LIB_HDRS) $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) -c $< -o $@
$(AVR_BUILD)/libimuq.a: $(AVR_OBJS)
	rm -f $@ && $(AVR_AR) rcs $@ $^

# the AVR side of the mailbox tests (the golden runner with every op, the magnetometer's included, is 33 KB:
# linked with the large text region and run on the ATmega1284P core, as the filter)
$(AVR_BUILD)/golden.elf: tests/avr/avr_golden.c tests/vectors/golden_runner.c $(AVR_TEST_HDRS) $(AVR_BUILD)/libimuq.a
	$(AVR_CC) $(AVR_CFLAGS) -Itests/vectors $< $(AVR_BUILD)/libimuq.a -Wl,--gc-sections $(AVR_BIG_TEXT) -o $@
# The filter alone is more AVR code than the Uno's 32 KB (docs/PERFORMANCE.md, AVR): the ATmega328P build is
# linked with a 128 KB text region and run on simavr's ATmega1284P (same core, same cycles per instruction).
AVR_BIG_TEXT := -Wl,--defsym=__TEXT_REGION_LENGTH__=128K
$(AVR_BUILD)/filter-q16.elf: tests/avr/avr_filter.c $(AVR_TEST_HDRS) $(AVR_BUILD)/libimuq.a
	$(AVR_CC) $(AVR_CFLAGS) $< $(AVR_BUILD)/libimuq.a -Wl,--gc-sections $(AVR_BIG_TEXT) -o $@
$(AVR_BUILD)/filter-f32.elf: tests/avr/avr_filter.c $(AVR_TEST_HDRS) $(AVR_BUILD)/libimuq.a
	$(AVR_CC) $(AVR_CFLAGS) -DAVR_FILTER_F32 $< $(AVR_BUILD)/libimuq.a -lm -Wl,--gc-sections $(AVR_BIG_TEXT) -o $@
# the host side: libsimavr + the host library
$(AVR_BUILD)/simavr_run: tests/avr/simavr_run.c tests/vectors/golden_runner.c tests/vectors/golden.c bench/motion_table.h \
  $(AVR_TEST_HDRS) $(BUILD)/libimuq.a $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(WARN) -O2 -g -isystem /usr/include/simavr -Ilib/include -Itests/vectors -Itests/avr -Ibench $< \
	  tests/vectors/golden.c $(BUILD)/libimuq.a -lsimavr -lm -o $@

.PHONY: test-avr-lib test-avr-golden test-avr-filter
# every library source for the ATmega328P with -Wall -Wextra -Wpedantic -Wconversion -Werror (16-bit int)
# (and every global symbol of the AVR library starts with imuq_, as on the host and Cortex-M: scripts/check-symbols.sh)
test-avr-lib: $(AVR_BUILD)/libimuq.a
	@bash scripts/check-symbols.sh avr-nm $(AVR_BUILD)/libimuq.a
	@$(AVR_SIZE) -t $(AVR_OBJS) | tail -1 | awk '{print "library for the ATmega328P: warning-free, " $$1 " B of text in all (before --gc-sections)"}'
test-avr-golden: $(AVR_BUILD)/simavr_run $(AVR_BUILD)/golden.elf
	$(AVR_BUILD)/simavr_run --core atmega1284p golden $(AVR_BUILD)/golden.elf
test-avr-filter: $(AVR_BUILD)/simavr_run $(AVR_BUILD)/filter-q16.elf $(AVR_BUILD)/filter-f32.elf
	$(AVR_BUILD)/simavr_run --core atmega1284p filter q16 $(AVR_BUILD)/filter-q16.elf
	$(AVR_BUILD)/simavr_run --core atmega1284p filter f32 $(AVR_BUILD)/filter-f32.elf
TEST_TARGETS += test-avr-lib test-avr-golden test-avr-filter
