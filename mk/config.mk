# Toolchains, flags and the dependency check shared by every area.
CC ?= cc
ARM_CC := arm-none-eabi-gcc
ARM_AR := arm-none-eabi-ar
ARM_NM := arm-none-eabi-nm
ARM_SIZE := arm-none-eabi-size
PYTHON ?= python3
VENV := $(ROOT)/.venv
VPY := $(VENV)/bin/python
# defined here (not in host.mk) so every fragment can depend on it whatever the include order
VENV_STAMP := $(VENV)/.imuq-installed

WARN := -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror
HOST_CFLAGS := $(WARN) -O2 -g -fPIC -Ilib/include
SAN_CFLAGS := $(WARN) -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all -Ilib/include
M0_FLAGS := -mcpu=cortex-m0 -mthumb -mfloat-abi=soft
M3_FLAGS := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
M4F_FLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
# bench only (instruction counts): the Cortex-M7 (double-precision FPU) and the Cortex-M33 (RP2350, STM32U5 class)
M7_FLAGS := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
M33_FLAGS := -mcpu=cortex-m33 -mthumb -mfloat-abi=hard -mfpu=fpv5-sp-d16
ARM_CFLAGS := $(WARN) -Os -g -ffreestanding -ffunction-sections -fdata-sections -Ilib/include

# Installs what is missing (apt-get as root); prints what to do otherwise. Stamp = checked once per build dir.
DEPS_STAMP := $(BUILD)/.deps-ok
$(DEPS_STAMP): scripts/ensure-deps.sh
	@bash scripts/ensure-deps.sh
	@mkdir -p $(BUILD) && touch $@
deps: $(DEPS_STAMP)
