#!/usr/bin/env bash
# Installs the Debian packages imuq builds with, when missing (apt-get, as root); otherwise says what to run.
# `ensure-deps.sh browser`: the headless browser of the `imuq view` test instead (make test-view).
set -euo pipefail
need=()
if [ "${1:-}" = browser ]; then
  command -v chromium >/dev/null 2>&1 || need+=(chromium)
  command -v chromedriver >/dev/null 2>&1 || need+=(chromium-driver)
else
  command -v arm-none-eabi-gcc >/dev/null 2>&1 || need+=(gcc-arm-none-eabi)
  [ -f /usr/lib/arm-none-eabi/newlib/libc.a ] || need+=(libnewlib-arm-none-eabi)
  command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
  [ -f /usr/include/cmocka.h ] || need+=(libcmocka-dev)
  command -v cc >/dev/null 2>&1 || need+=(gcc)
  command -v make >/dev/null 2>&1 || need+=(make)
  # packaging tests: the CMake consumer builds, imuq.pc, the C++ include; the host wheel is built by CMake too
  command -v cmake >/dev/null 2>&1 || need+=(cmake)
  command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
  command -v g++ >/dev/null 2>&1 || need+=(g++)
  command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
  python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need+=(python3-venv)
  # the ATmega328P / Arduino builds and their simavr runs (make test-avr, test-arduino; mk/avr.mk)
  command -v avr-gcc >/dev/null 2>&1 || need+=(gcc-avr)
  [ -f /usr/lib/avr/include/avr/io.h ] || need+=(avr-libc)
  [ -f /usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h ] || need+=(arduino-core-avr)
  [ -f /usr/share/arduino/Arduino.mk ] || need+=(arduino-mk)
  command -v arduino-builder >/dev/null 2>&1 || need+=(arduino-builder)
  command -v simavr >/dev/null 2>&1 || need+=(simavr)
  [ -f /usr/include/simavr/sim_avr.h ] || need+=(libsimavr-dev)
fi
if [ ${#need[@]} -eq 0 ]; then exit 0; fi
echo "imuq: missing Debian packages: ${need[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "imuq: not root, so not installing them. Run as root, or:" >&2
  echo "  sudo apt-get update && sudo apt-get install -y --no-install-recommends ${need[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
echo "imuq: installing with apt-get (--no-install-recommends) ..."
apt-get update -q >/dev/null
apt-get install -y -q --no-install-recommends "${need[@]}" >/dev/null
echo "imuq: installed ${need[*]}"
