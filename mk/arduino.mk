# The Arduino library generated into build/arduino/imuq/ (scripts/gen-arduino-lib.sh) and its sketches built with
# Debian's arduino-mk against the real Arduino AVR core: ImuqRollPitchYaw for the Uno and the Mega 2560,
# ImuqStream (the device firmware: ~54 KB of AVR code with the Q16 filter) for the Mega 2560; and the same with
# arduino-builder, the Arduino IDE's builder.
ARDUINO_OUT := $(BUILD)/arduino
comma := ,
ARDUINO_LIB := $(ARDUINO_OUT)/imuq
ARDUINO_STAMP := $(ARDUINO_LIB)/library.properties
ARDUINO_INPUTS := $(wildcard arduino/*.in arduino/src/*.h arduino/src/device/* arduino/examples/*/*.ino) \
  $(wildcard lib/include/imuq/*.h lib/src/*.c lib/src/*.h) firmware/app/app.c firmware/app/app.h firmware/app/link.c \
  firmware/app/link.h firmware/drivers/mpu6050.c firmware/drivers/mpu6050.h firmware/drivers/mpu6050_regs.h \
  firmware/drivers/qmc5883l.c firmware/drivers/qmc5883l.h firmware/drivers/qmc5883l_regs.h \
  firmware/hal.h scripts/gen-arduino-lib.sh LICENSE
$(ARDUINO_STAMP): $(ARDUINO_INPUTS)
	@bash scripts/gen-arduino-lib.sh $(ARDUINO_LIB)

# $(call arduino_sketch,Sketch,board[,suffix,extra ldflags]): build/arduino/sketches/<Sketch>-<board><suffix>/<Sketch>_.elf
define arduino_sketch
$(ARDUINO_OUT)/sketches/$(1)-$(2)$(3)/$(1)_.elf: $(ARDUINO_STAMP) arduino/sketch.mk $(DEPS_STAMP)
	@rm -rf $$(@D) && mkdir -p $$(dir $$(@D))
	$$(MAKE) -s -C $(ARDUINO_LIB)/examples/$(1) -f $(ROOT)/arduino/sketch.mk BOARD_TAG=$(2) OBJDIR=$$(@D) \
	  USER_LIB_PATH=$(ARDUINO_OUT) IMUQ_EXTRA_LDFLAGS="$(4)" >$$(@D).log 2>&1 || { tail -30 $$(@D).log >&2; exit 1; }
endef
ARDUINO_SKETCHES := ImuqRollPitchYaw-uno ImuqRollPitchYaw-mega ImuqStream-mega
$(eval $(call arduino_sketch,ImuqRollPitchYaw,uno))
$(eval $(call arduino_sketch,ImuqRollPitchYaw,mega))
$(eval $(call arduino_sketch,ImuqStream,mega))
# what ImuqStream would need on the Uno (it does not fit: make bench-avr reports the sizes)
$(eval $(call arduino_sketch,ImuqStream,uno,-oversize,-Wl$(comma)--defsym=__TEXT_REGION_LENGTH__=128K$(comma)--defsym=__DATA_REGION_LENGTH__=0xFFA0))
ARDUINO_ELFS := $(foreach s,$(ARDUINO_SKETCHES),$(ARDUINO_OUT)/sketches/$(s)/$(firstword $(subst -, ,$(s)))_.elf)

# The same sketches with arduino-builder (the Arduino IDE's builder: its library discovery, src/ layout and
# flags), as a user's IDE builds them
ARDUINO_BUILDER_FLAGS := -hardware /usr/share/arduino/hardware -tools /usr/share/arduino/hardware/tools \
  -tools /usr/share/arduino/tools -libraries $(ARDUINO_OUT) -prefs=compiler.cpp.extra_flags=-DDECIMAL_DIG=9
FQBN_uno := arduino:avr:uno
FQBN_mega := arduino:avr:mega:cpu=atmega2560
define arduino_ide_sketch
$(ARDUINO_OUT)/ide/$(1)-$(2)/$(1).ino.elf: $(ARDUINO_STAMP) $(DEPS_STAMP)
	@rm -rf $$(@D) && mkdir -p $$(@D)
	arduino-builder -compile $(ARDUINO_BUILDER_FLAGS) -fqbn $(FQBN_$(2)) -build-path $$(@D) \
	  $(ARDUINO_LIB)/examples/$(1)/$(1).ino >$$(@D).log 2>&1 || { tail -30 $$(@D).log >&2; exit 1; }
	@tail -2 $$(@D).log | sed 's|^|$(1) on $(2) (arduino-builder): |'
endef
$(eval $(call arduino_ide_sketch,ImuqRollPitchYaw,uno))
$(eval $(call arduino_ide_sketch,ImuqStream,mega))
ARDUINO_IDE_ELFS := $(ARDUINO_OUT)/ide/ImuqRollPitchYaw-uno/ImuqRollPitchYaw.ino.elf \
  $(ARDUINO_OUT)/ide/ImuqStream-mega/ImuqStream.ino.elf

.PHONY: arduino-lib test-arduino
# (written anew each time: ARDUINO_URL in the environment changes library.properties)
arduino-lib:
	@bash scripts/gen-arduino-lib.sh $(ARDUINO_LIB)
# every sketch builds (a sketch that does not fit its chip fails to link); flash = text + data, RAM = data + bss
test-arduino: $(ARDUINO_ELFS) $(ARDUINO_IDE_ELFS)
	@for e in $(ARDUINO_ELFS); do \
	  avr-size $$e | awk -v n=$$(basename $$(dirname $$e)) 'NR==2 {printf "%-24s flash %6d B, static RAM %5d B\n", n, $$1+$$2, $$2+$$3}'; done
TEST_TARGETS += test-arduino
