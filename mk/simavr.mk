# The Arduino board in simavr (tests/avr/simavr_board.c): a sketch's ELF on the ATmega2560 / ATmega328P with the
# project's simulated MPU-6050 (firmware/sim) on TWI and UART0 on a pty; the e2e test streams from ImuqStream
# with imuq log / stream, replays the raw log and scores it (tests/arduino/test_arduino_simavr.py).
SIMAVR_BOARD := $(AVR_BUILD)/simavr_board
$(SIMAVR_BOARD): tests/avr/simavr_board.c firmware/sim/mpu6050_model.c firmware/sim/mpu6050_model.h $(FW_PROFILES_H) \
  $(BUILD)/libimuq.a $(DEPS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(WARN) -D_DEFAULT_SOURCE -O2 -g -isystem /usr/include/simavr -Ifirmware/sim -I$(FW_GEN) -Ilib/include \
	  $< firmware/sim/mpu6050_model.c $(BUILD)/libimuq.a -lsimavr -lsimavrparts -lpthread -lutil -lm -o $@

.PHONY: test-arduino-sim
test-arduino-sim: $(SIMAVR_BOARD) $(ARDUINO_OUT)/sketches/ImuqStream-mega/ImuqStream_.elf \
  $(ARDUINO_OUT)/sketches/ImuqRollPitchYaw-uno/ImuqRollPitchYaw_.elf $(VENV_STAMP)
	$(VPY) -m pytest -q tests/arduino/test_arduino_simavr.py
TEST_TARGETS += test-arduino-sim

# AVR figures for docs/PERFORMANCE.md: filter cycles on the ATmega328P core, sketch flash / RAM / stack
.PHONY: bench-avr
bench-avr: $(AVR_BUILD)/simavr_run $(AVR_BUILD)/filter-q16.elf $(AVR_BUILD)/filter-f32.elf $(SIMAVR_BOARD) \
  $(ARDUINO_ELFS) $(ARDUINO_OUT)/sketches/ImuqStream-uno-oversize/ImuqStream_.elf $(VENV_STAMP)
	$(VPY) bench/avr_bench.py $(BUILD)
BENCH_TARGETS += bench-avr
