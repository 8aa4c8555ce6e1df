#!/usr/bin/env bash
# Writes the Arduino library (the layout of the Arduino Library Manager and arduino-cli: library.properties, src/,
# examples/*/*.ino) into $1 (build/arduino/imuq) from the tree: lib/ (the C library), firmware/app + the MPU-6050
# driver + hal.h (the device application of ImuqStream) and arduino/ (the Arduino HAL, config, sketches).
# Usage: gen-arduino-lib.sh OUT_DIR (environment: ARDUINO_URL, the url= line of library.properties)
set -euo pipefail
out=$1
root=$(cd "$(dirname "$0")/.." && pwd)
v() { sed -n "s/^#define IMUQ_VERSION_$1 \\([0-9][0-9]*\\).*/\\1/p" "$root/lib/include/imuq/version.h"; }
version="$(v MAJOR).$(v MINOR).$(v PATCH)"
case $version in
  *[0-9].*[0-9].*[0-9]) ;;
  *) echo "gen-arduino-lib: no version in lib/include/imuq/version.h" >&2; exit 1 ;;
esac
tmp="$out.tmp"
rm -rf "$tmp"
mkdir -p "$tmp/src/imuq" "$tmp/src/lib" "$tmp/src/device" "$tmp/examples"
sed "s/@VERSION@/$version/" "$root/arduino/library.properties.in" > "$tmp/library.properties"
# the project page for the Library Manager's "More info" (ARDUINO_URL=https://... make arduino-lib); none by default
if [ -n "${ARDUINO_URL:-}" ]; then echo "url=$ARDUINO_URL" >> "$tmp/library.properties"; fi
cp "$root/LICENSE" "$tmp/LICENSE"
cp "$root"/lib/include/imuq/*.h "$tmp/src/imuq/"
cp "$root"/lib/src/*.c "$root"/lib/src/*.h "$tmp/src/lib/"
cp "$root/arduino/src/imuq.h" "$root/arduino/src/imuq_device.h" "$tmp/src/"
cp "$root"/firmware/app/app.c "$root"/firmware/app/app.h "$root"/firmware/app/link.c "$root"/firmware/app/link.h \
   "$root"/firmware/drivers/mpu6050.c "$root"/firmware/drivers/mpu6050.h "$root"/firmware/drivers/mpu6050_regs.h \
   "$root"/firmware/drivers/qmc5883l.c "$root"/firmware/drivers/qmc5883l.h "$root"/firmware/drivers/qmc5883l_regs.h \
   "$root"/firmware/hal.h "$root"/arduino/src/device/* "$tmp/src/device/"
# the Arduino build settings before the firmware's defaults, in every device C source (a sketch cannot pass -D)
for f in "$tmp"/src/device/*.c; do
  { echo '#include "imuq_arduino_config.h"'; cat "$f"; } > "$f.new" && mv "$f.new" "$f"
done
cp -r "$root"/arduino/examples/* "$tmp/examples/"
rm -rf "$out"
mv "$tmp" "$out"
echo "Arduino library imuq $version in $out"
