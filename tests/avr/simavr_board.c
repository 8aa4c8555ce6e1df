/* simavr_board: an Arduino board in simavr (libsimavr): the ATmega328P (Uno) or ATmega2560 (Mega) at 16 MHz
 * running a sketch's ELF, with the project's simulated MPU-6050 (firmware/sim/mpu6050_model.c: the registers,
 * data-ready, start-up and settling times and the known motion of the QEMU boards) as a TWI slave at 0x68, its
 * INT on Arduino pin 2 (a 50 us high pulse per sample, as the chip's default INT), a 1 ms physics tick in
 * simulated time, and UART0 on a pty (simavr's uart_pty part).
 *   simavr_board [--mcu atmega328p|atmega2560] [--profile test|drone] [--ints FILE] [--seconds S] [--wait] ELF
 * Prints "pty PATH" on stdout once the UART is on the pty (with --wait it then waits for a line on stdin before
 * the board is powered, so that a host tool can open the port first and see the boot); --ints writes one line
 * per data-ready pulse, "avr_us model_ms" (the AVR's time and the model's step count of that sample: the
 * truth's index); --seconds ends the run after S seconds of simulated time; SIGTERM / SIGINT end it too. At the end: simulated time, cycles, pulses and
 * the stack's high-water mark (the SP the start-up code set less the lowest SP seen) on stdout. */
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <avr_ioport.h>
#include <avr_twi.h>
#include <parts/uart_pty.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

#include "mpu6050_model.h"
#include "sim_profiles.h"

#define AVR_HZ 16000000u
#define MPU_ADDR 0x68u
#define INT_PULSE_US 50u

static struct {
    avr_t *avr;
    mpu6050_model_t model;
    avr_irq_t *twi_irq; /* [TWI_IRQ_INPUT] to the AVR, [TWI_IRQ_OUTPUT] from it */
    avr_irq_t *int_pin;
    int selected, reading;
    uint8_t wbuf[40];
    size_t wlen;
    FILE *ints;
    uint64_t pulses;
    uint16_t sp_top, sp_min;
} B;

static volatile sig_atomic_t g_stop;
static void on_signal(int s) { (void)s; g_stop = 1; }

static void flush_write(void)
{
    if (B.wlen > 0) (void)mpu6050_model_write(&B.model, B.wbuf, B.wlen);
    B.wlen = 0;
}

/* the master's TWI conditions (simavr messages: START with the address byte, WRITE with a data byte, READ for the
 * next byte, STOP) on the model's byte interface */
static void twi_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    avr_twi_msg_irq_t v;
    (void)irq;
    (void)param;
    v.u.v = value;
    if (v.u.twi.msg & TWI_COND_STOP) {
        flush_write();
        B.selected = 0;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        flush_write();
        B.selected = 0;
        if ((v.u.twi.addr >> 1) == MPU_ADDR && mpu6050_model_ready(&B.model)) {
            B.selected = 1;
            B.reading = (v.u.twi.addr & 1u) != 0;
            avr_raise_irq(B.twi_irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        }
    }
    if (!B.selected) return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(B.twi_irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        if (B.wlen < sizeof B.wbuf) B.wbuf[B.wlen++] = v.u.twi.data;
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        uint8_t b = 0xFF;
        (void)mpu6050_model_read(&B.model, &b, 1);
        avr_raise_irq(B.twi_irq + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_READ, v.u.twi.addr, b));
    }
}

static avr_cycle_count_t int_low(avr_t *avr, avr_cycle_count_t when, void *param)
{
    (void)avr;
    (void)when;
    (void)param;
    avr_raise_irq(B.int_pin, 0);
    return 0;
}

static avr_cycle_count_t tick(avr_t *avr, avr_cycle_count_t when, void *param)
{
    (void)param;
    if (mpu6050_model_tick(&B.model)) {
        avr_raise_irq(B.int_pin, 1);
        avr_cycle_timer_register_usec(avr, INT_PULSE_US, int_low, NULL);
        B.pulses++;
        if (B.ints) fprintf(B.ints, "%" PRIu64 " %" PRIu32 "\n", (uint64_t)(when / (AVR_HZ / 1000000u)), B.model.steps);
    }
    return when + AVR_HZ / 1000u;
}

int main(int argc, char **argv)
{
    const char *mcu = "atmega2560", *profile = "test", *ints = NULL, *elf = NULL;
    double seconds = 0;
    int wait = 0;
    elf_firmware_t fw;
    uart_pty_t pty;
    int i;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--mcu") == 0 && i + 1 < argc) mcu = argv[++i];
        else if (strcmp(argv[i], "--profile") == 0 && i + 1 < argc) profile = argv[++i];
        else if (strcmp(argv[i], "--ints") == 0 && i + 1 < argc) ints = argv[++i];
        else if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) seconds = atof(argv[++i]);
        else if (strcmp(argv[i], "--wait") == 0) wait = 1;
        else if (argv[i][0] != '-' && !elf) elf = argv[i];
        else {
            fprintf(stderr, "usage: simavr_board [--mcu atmega328p|atmega2560] [--profile test|drone] [--ints FILE] "
                            "[--seconds S] [--wait] ELF\n");
            return 2;
        }
    }
    if (!elf) { fprintf(stderr, "simavr_board: no ELF given\n"); return 2; }
    if (strcmp(mcu, "atmega328p") != 0 && strcmp(mcu, "atmega2560") != 0) {
        fprintf(stderr, "simavr_board: --mcu is atmega328p or atmega2560, not %s\n", mcu);
        return 2;
    }
    if (strcmp(profile, "test") != 0 && strcmp(profile, "drone") != 0) {
        fprintf(stderr, "simavr_board: --profile is test or drone, not %s\n", profile);
        return 2;
    }
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) { fprintf(stderr, "simavr_board: cannot read %s\n", elf); return 2; }
    B.avr = avr_make_mcu_by_name(mcu);
    if (!B.avr) { fprintf(stderr, "simavr_board: simavr has no %s\n", mcu); return 2; }
    avr_init(B.avr);
    B.avr->log = LOG_ERROR;
    avr_load_firmware(B.avr, &fw);
    B.avr->frequency = AVR_HZ;
    if (ints && !(B.ints = fopen(ints, "w"))) { fprintf(stderr, "simavr_board: cannot write %s\n", ints); return 2; }

    /* the chip powers up with the board */
    mpu6050_model_init(&B.model, strcmp(profile, "test") == 0 ? &SIM_PROFILE_TEST : &SIM_PROFILE_DRONE, 0x68u,
                       MPU6050_MODEL_STARTUP_MS);
    {
        static const char *names[] = {"mpu6050.twi.in", "mpu6050.twi.out"};
        B.twi_irq = avr_alloc_irq(&B.avr->irq_pool, 0, 2, names);
        avr_connect_irq(B.twi_irq + TWI_IRQ_INPUT, avr_io_getirq(B.avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
        avr_connect_irq(avr_io_getirq(B.avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), B.twi_irq + TWI_IRQ_OUTPUT);
        avr_irq_register_notify(B.twi_irq + TWI_IRQ_OUTPUT, twi_hook, NULL);
    }
    /* Arduino pin 2: PD2 (INT0) on the Uno, PE4 (INT4) on the Mega */
    B.int_pin = strcmp(mcu, "atmega2560") == 0 ? avr_io_getirq(B.avr, AVR_IOCTL_IOPORT_GETIRQ('E'), 4)
                                               : avr_io_getirq(B.avr, AVR_IOCTL_IOPORT_GETIRQ('D'), 2);
    avr_raise_irq(B.int_pin, 0);
    avr_cycle_timer_register(B.avr, AVR_HZ / 1000u, tick, NULL);

    uart_pty_init(B.avr, &pty);
    uart_pty_connect(&pty, '0');
    printf("pty %s\n", pty.pty.slavename);
    fflush(stdout);
    if (wait) {
        char line[64];
        if (!fgets(line, sizeof line, stdin)) {
            uart_pty_stop(&pty);
            return 0;
        }
    }

    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    B.sp_min = 0xFFFFu;
    for (;;) {
        const int st = avr_run(B.avr);
        const uint16_t sp = (uint16_t)(B.avr->data[R_SPL] | (B.avr->data[R_SPH] << 8));
        if (B.avr->cycle < 32u) B.sp_top = sp;
        else if (sp < B.sp_min) B.sp_min = sp;
        if (st == cpu_Done || st == cpu_Crashed || g_stop) break;
        if (seconds > 0 && (double)B.avr->cycle >= seconds * AVR_HZ) break;
    }
    /* no uart_pty_stop: its thread may be blocked on a pty nobody reads; the process's end ends it */
    if (B.ints) fclose(B.ints);
    printf("end: %.3f s simulated, %" PRIu64 " cycles, %" PRIu64 " data-ready pulses, stack high-water mark %u B "
           "(SP from 0x%04x down to 0x%04x)%s\n",
           (double)B.avr->cycle / AVR_HZ, (uint64_t)B.avr->cycle, B.pulses, (unsigned)(B.sp_top - B.sp_min), B.sp_top,
           B.sp_min, B.avr->state == cpu_Crashed ? ", CRASHED" : "");
    fflush(stdout);
    _exit(B.avr->state == cpu_Crashed ? 1 : 0); /* at once: uart_pty's thread still runs (exit()'s teardown under
                                                  it aborts in glibc's fd_set check) */
}
