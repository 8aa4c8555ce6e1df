# One sketch of the generated Arduino library built with Debian's arduino-mk and Arduino AVR core (run in the
# sketch's folder): make -f arduino/sketch.mk BOARD_TAG=uno|mega OBJDIR=... USER_LIB_PATH=<folder holding imuq/>
ARDUINO_DIR := /usr/share/arduino
ARDMK_DIR := /usr/share/arduino
AVR_TOOLS_DIR := /usr
ARDUINO_SKETCHBOOK := $(USER_LIB_PATH)/..
ARDUINO_LIBS := Wire imuq
ifeq ($(BOARD_TAG),mega)
BOARD_SUB := atmega2560
endif
# avr-libc 2.0's float.h lacks DECIMAL_DIG, which the core's WString.cpp uses (AVR's double: 32 bits)
CPPFLAGS += -DDECIMAL_DIG=9
# (make bench-avr: the sizes of a sketch too large for its chip, linked with larger memory regions)
LDFLAGS += $(IMUQ_EXTRA_LDFLAGS)
include /usr/share/arduino/Arduino.mk
