# firmware/: bare-metal images for qemu-m3 (mps2-an385), qemu-m0 (microbit) and stm32f411 (Black Pill), their
# on-device tests under QEMU, sizes and the per-sample instruction benchmark.
FW_BUILD := $(BUILD)/fw
FW_GEN := $(FW_BUILD)/gen
FW_PROFILES_H := $(FW_GEN)/sim_profiles.h
FW_BOARDS := qemu-m3 qemu-m0 stm32f411
FW_QEMU_BOARDS := qemu-m3 qemu-m0

FW_INC := -Ifirmware -Ifirmware/common -Ifirmware/boards/common -Ifirmware/drivers -Ifirmware/sim -Ifirmware/app \
          -I$(FW_GEN) -Ilib/include
FW_HDRS := $(wildcard firmware/*.h firmware/*/*.h firmware/boards/*/*.h) $(LIB_HDRS)
FW_LDS := firmware/boards/common/common.ld
FW_LDFLAGS := -nostartfiles -Lfirmware/boards/common -Wl,--gc-sections --specs=nano.specs -lm
FW_APP_SRCS := $(sort $(wildcard firmware/app/*.c)) firmware/common/ringbuf.c firmware/drivers/mpu6050.c \
               firmware/drivers/qmc5883l.c
FW_QEMU_SRCS := firmware/boards/common/qemu_sim.c firmware/boards/common/semihost.c firmware/sim/mpu6050_model.c \
                firmware/sim/qmc5883l_model.c
# The QEMU boards' magnetometer (firmware/sim/qmc5883l_model.c) is on the bus of the imuq-mag images; the demo
# (imuq) and the other test images are built without it (SIM_MAG=0: 6-axis, as before the magnetometer; the
# firmware finds no chip at 0x0D and says so in HELLO).
FW_NOMAG := -DSIM_MAG=0
# imuq-mag: the test profile with the magnetometer, and a magnet on the board from model ms 16000 to 20000
FW_MAG_DIST := -DSIM_MAG_DIST_ON_MS=16000u -DSIM_MAG_DIST_OFF_MS=20000u
# The firmware's magnetometer support (FW_MAG, firmware/app/app.h): on qemu-m3 in every image (the 6-axis test
# images find no chip on the bus: SIM_MAG=0); on qemu-m0 in the 9-axis images (imuq-mag, imuq-magsat), linked on the
# product's 32 KB / 6 KB memory map like every qemu-m0 image (the link fails beyond it; docs/FIRMWARE.md, Sizes),
# while its product and 6-axis images are built without it (FW_MAG=0: the 9-axis images have ~200 B to spare, the
# benchmark image's measuring code would not fit beside the heading).
FW_MAGDEF_qemu-m3 :=
FW_MAGDEF_qemu-m0 := -DFW_MAG=0
FW_BOARD_SRCS = $(sort $(wildcard firmware/boards/$(1)/*.c)) firmware/boards/common/startup_common.c \
                firmware/boards/common/uart_ring.c firmware/boards/common/data_ready.c \
                firmware/boards/common/hal_cortexm.c

FW_CPU_qemu-m3 := $(M3_FLAGS)
FW_CPU_qemu-m0 := $(M0_FLAGS)
FW_CPU_stm32f411 := $(M4F_FLAGS)
FW_LIB_qemu-m3 := $(BUILD)/m3/libimuq.a
FW_LIB_qemu-m0 := $(BUILD)/m0/libimuq.a
FW_LIB_stm32f411 := $(BUILD)/m4f/libimuq.a
FW_QEMU_MACHINE_qemu-m3 := mps2-an385
FW_QEMU_MACHINE_qemu-m0 := microbit
# Filter arithmetic per board (q16 or f32); Cortex-M0 has no FPU: q16 only. The QEMU streaming tests need q16.
FW_ARITH_stm32f411 ?= f32
FW_ARITH_DEF = $(if $(filter f32,$(FW_ARITH_$(1))),-DIMUQ_FW_ARITH_F32,)
# How the IMU is mounted on the real board (docs/FIRMWARE.md, Mounting): one of the 24 IMUQ_MOUNT_* names.
FW_MOUNT_stm32f411 ?= IMUQ_MOUNT_PXPYPZ
FW_DEFS_stm32f411 = $(call FW_ARITH_DEF,stm32f411) -DFW_MOUNT=$(FW_MOUNT_stm32f411)

$(FW_PROFILES_H): firmware/sim/profiles.json scripts/gen_sim_profile.py
	@mkdir -p $(@D)
	$(PYTHON) scripts/gen_sim_profile.py $< $@

# $(call fw_image,board,image-name,sources,defines[,linker script])
define fw_image
$(FW_BUILD)/$(1)/$(2).elf: $(3) $$(FW_HDRS) $$(FW_LIB_$(1)) $$(FW_PROFILES_H) $(or $(5),firmware/boards/$(1)/link.ld) $$(FW_LDS)
	@mkdir -p $$(@D)
	$$(ARM_CC) $$(FW_CPU_$(1)) $$(ARM_CFLAGS) $$(FW_INC) $(4) $(3) $$(FW_LIB_$(1)) \
	  -T $(or $(5),firmware/boards/$(1)/link.ld) $$(FW_LDFLAGS) -Wl,-Map=$$(@:.elf=.map) -o $$@
endef

# The application: qemu boards fly the drone-like profile (make demo), -test images the fixed test profile.
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_DRONE $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-test,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-mag,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST $(FW_MAG_DIST),$(FW_MAGLD_$(b)))))
# imuq-magsat: a magnet strong enough to drive the chip out of range (1.5 mT on body x: OVL) from 12 s to 14 s
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-magsat,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST -DSIM_MAG_DIST_ON_MS=12000u -DSIM_MAG_DIST_OFF_MS=14000u -DSIM_MAG_DIST_SAT=1,$(FW_MAGLD_$(b)))))
# Sensor fault images: a chip with the wrong WHO_AM_I, and no chip at all (every transfer NACKs).
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-wrongchip,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_WHOAMI=0x70 $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-nochip,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_ADDR=0 $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
# A sensor that answers late (from 2.5 s after power-up on): the retry path, with nothing periodic to wake the app.
# The sensor answers, but its INT pin is not wired.
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-noint,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_NO_INT=1 $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
# A main loop that hangs in flight (tests/e2e/test_fw_reboot.py): the drone profile, and the first bus transfer from
# model ms 14680 on never returns; the board's watchdog (qemu-m3 only) resets it, 1.5 s of model time later under
# QEMU (docs/FIRMWARE.md), at 1.3 s into a cycle of the profile.
$(eval $(call fw_image,qemu-m3,imuq-hang,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,qemu-m3) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_DRONE -DSIM_HANG_AT_MS=14680u $(FW_NOMAG)))
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-late,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST -DSIM_STARTUP_MS=2500u $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
# Mounting (tests/e2e/test_fw_mount.py): the simulated chip sits rotated on the body (SIM_MOUNT_X/Y/Z: the signed
# sensor axis along body x, y, z) and the firmware undoes it (FW_MOUNT, the same rotation as an IMUQ_MOUNT_* name);
# imuq-rotated leaves FW_MOUNT at the identity (RAW frames in the chip's axes).
FW_TEST_MOUNT_qemu-m3 := -DFW_MOUNT=IMUQ_MOUNT_PYPZPX
FW_TEST_SIM_MOUNT_qemu-m3 := -DSIM_MOUNT_X=2 -DSIM_MOUNT_Y=3 -DSIM_MOUNT_Z=1
FW_TEST_MOUNT_qemu-m0 := -DFW_MOUNT=IMUQ_MOUNT_NXNZNY
FW_TEST_SIM_MOUNT_qemu-m0 := -DSIM_MOUNT_X=-1 -DSIM_MOUNT_Y=-3 -DSIM_MOUNT_Z=-2
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-mount,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST $(FW_TEST_SIM_MOUNT_$(b)) $(FW_TEST_MOUNT_$(b)) $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-rotated,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST $(FW_TEST_SIM_MOUNT_$(b)) $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
# Benchmark: the test image that stops after FW_BENCH_N samples and prints its per-sample tick sums.
FW_BENCH_N := 4000
# (both on the product's memory map: on qemu-m0 the measuring code fits the 32 KB / 6 KB budget beside the app)
$(foreach b,$(FW_QEMU_BOARDS),$(eval $(call fw_image,$(b),imuq-bench,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,$(b)) $(FW_QEMU_SRCS),-DSIM_PROFILE=SIM_PROFILE_TEST -DFW_BENCH_SAMPLES=$(FW_BENCH_N)u $(FW_NOMAG) $(FW_MAGDEF_$(b)))))
# On-device golden vectors: tests/vectors (lead) replayed on the Cortex-M0 and -M3, exit status = mismatches.
FW_GOLDEN_SRCS := firmware/tests/golden_main.c tests/vectors/golden.c tests/vectors/golden_runner.c firmware/common/ringbuf.c
$(eval $(call fw_image,qemu-m3,golden,$(FW_GOLDEN_SRCS) $(call FW_BOARD_SRCS,qemu-m3) $(FW_QEMU_SRCS),-Itests/vectors))
$(eval $(call fw_image,qemu-m0,golden,$(FW_GOLDEN_SRCS) $(call FW_BOARD_SRCS,qemu-m0) $(FW_QEMU_SRCS),-Itests/vectors,firmware/boards/qemu-m0/link-test.ld))
$(eval $(call fw_image,stm32f411,imuq,$(FW_APP_SRCS) $(call FW_BOARD_SRCS,stm32f411),$(FW_DEFS_stm32f411)))
# its build-time settings in a file that changes only with them: a different FW_ARITH/FW_MOUNT rebuilds the image
$(FW_BUILD)/stm32f411/imuq.elf: $(FW_BUILD)/stm32f411/defines
$(FW_BUILD)/stm32f411/defines: fw-defines-check
	@mkdir -p $(@D)
	@echo '$(FW_DEFS_stm32f411)' | cmp -s - $@ || echo '$(FW_DEFS_stm32f411)' > $@
.PHONY: fw-defines-check

%.bin: %.elf
	arm-none-eabi-objcopy -O binary $< $@
%.hex: %.elf
	arm-none-eabi-objcopy -O ihex $< $@

FW_IMAGES := $(foreach b,$(FW_QEMU_BOARDS),$(FW_BUILD)/$(b)/imuq.elf $(FW_BUILD)/$(b)/imuq-test.elf) \
             $(FW_BUILD)/qemu-m0/imuq-mag.elf \
             $(FW_BUILD)/stm32f411/imuq.elf $(FW_BUILD)/stm32f411/imuq.bin $(FW_BUILD)/stm32f411/imuq.hex

.PHONY: fw fw-size test-fw-e2e bench-fw
fw: $(FW_IMAGES)
FIRMWARE_TARGETS += fw

# Flash = text + data (what is programmed), RAM = data + bss + stack (the stack is a NOLOAD section in .bss terms);
# then where it goes, by part of the project (bench/fw_parts.py).
fw-size: $(FW_IMAGES)
	@bash scripts/fw-size.sh $(FW_BUILD)/qemu-m0/imuq.elf:32768:6144 $(FW_BUILD)/qemu-m3/imuq.elf::: \
	  $(FW_BUILD)/stm32f411/imuq.elf::: $(FW_BUILD)/qemu-m0/imuq-mag.elf:32768:6144
	@$(PYTHON) bench/fw_parts.py $(FW_BUILD)/qemu-m0/imuq.elf $(FW_BUILD)/qemu-m3/imuq.elf $(FW_BUILD)/stm32f411/imuq.elf \
	  $(FW_BUILD)/qemu-m0/imuq-mag.elf
SIZE_TARGETS += fw-size

# End-to-end: the QEMU boards stream to pytest (tests/e2e), bit-exact replay through build/libimuq.so.
FW_E2E_IMAGES := $(foreach b,$(FW_QEMU_BOARDS),$(foreach n,imuq imuq-test imuq-mag imuq-magsat imuq-wrongchip imuq-nochip imuq-late imuq-noint imuq-mount imuq-rotated,$(FW_BUILD)/$(b)/$(n).elf))
FW_E2E_IMAGES += $(FW_BUILD)/qemu-m3/imuq-hang.elf
# (and the stm32f411 image: its start-up runs in Unicorn against a register model of the chip, tests/e2e/f411model.py)
FW_E2E_IMAGES += $(FW_BUILD)/stm32f411/imuq.elf
test-fw-e2e: $(FW_E2E_IMAGES) $(BUILD)/libimuq.so $(VENV_STAMP)
	$(VPY) -m pytest -q tests/e2e
TEST_TARGETS += test-fw-e2e

FW_QEMU_RUN = timeout 120 qemu-system-arm -M $$(case $(1) in qemu-m3) echo mps2-an385;; qemu-m0) echo microbit;; esac) -display none -monitor none -serial null \
  -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off -kernel $(2)
.PHONY: test-fw-golden
test-fw-golden: $(foreach b,$(FW_QEMU_BOARDS),$(FW_BUILD)/$(b)/golden.elf)
	@set -e; for b in $(FW_QEMU_BOARDS); do \
	  echo "== golden vectors on $$b (QEMU, exit status = mismatches)"; \
	  rc=0; $(call FW_QEMU_RUN,$$b,$(FW_BUILD)/$$b/golden.elf) || rc=$$?; \
	  if [ $$rc -ne 0 ]; then echo "golden vectors on $$b: FAILED (exit status $$rc)" >&2; exit 1; fi; done
TEST_TARGETS += test-fw-golden

bench-fw: $(foreach b,$(FW_QEMU_BOARDS),$(FW_BUILD)/$(b)/imuq-bench.elf)
	$(PYTHON) bench/fw_bench.py $(BUILD)
BENCH_TARGETS += bench-fw
