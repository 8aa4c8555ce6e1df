/* link: the device side of the wire protocol: numbered frames into the UART TX ring (a full ring drops the frame
 * and counts it, never waits), text mode lines, and the command decoder, which runs in the UART receive interrupt
 * and queues whole commands (a full queue drops the command and counts it: no command is lost unseen). */
#ifndef IMUQ_FW_LINK_H
#define IMUQ_FW_LINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "imuq/frame.h"

#ifndef FW_MAG
#define FW_MAG 1 /* the magnetometer's support (app.h): its STATUS part is the longest answer */
#endif

/* Longest payload the device sends (STATUS with the magnetometer part; HELLO with a 32-byte board name and its
 * magnetometer part is 104). */
#define LINK_MAX_PAYLOAD IMUQ_STATUS_MAG_LEN
/* Longest log message (TEXT frames, "# " lines): longer ones are cut to it. */
#define LINK_MAX_TEXT (IMUQ_HELLO_LEN + IMUQ_BOARD_NAME_MAX + 48u)
/* TX bytes kept free for answers: an ACK, a HELLO and a STATUS (QUERY's answer). Periodic frames are queued only
 * while this much stays free after them, so a command is answered as soon as the UART has sent that much. */
#define LINK_ANSWER_MAX                                                                                    \
    (IMUQ_FRAME_WIRE_LEN(IMUQ_ACK_LEN) +                                                                  \
     IMUQ_FRAME_WIRE_LEN(IMUQ_HELLO_LEN + IMUQ_BOARD_NAME_MAX + IMUQ_HELLO_MAG_LEN) +                        \
     IMUQ_FRAME_WIRE_LEN(FW_MAG ? IMUQ_STATUS_MAG_LEN : IMUQ_STATUS_LEN) + 1u)
#define LINK_CMD_QUEUE 16u  /* commands waiting for the thread (a power of two): a burst of 16 is never dropped */
#define LINK_CMD_PAYLOAD IMUQ_SET_MAGCAL_LEN /* payload bytes kept per command (the longest, SET_MAGCAL, has 13; the
                                                rest is ignored) */

/* Which TX budget a frame uses: periodic frames (samples, orientation, periodic STATUS, log lines) leave
 * LINK_ANSWER_MAX free, answers to commands may use it. */
typedef enum {
    LINK_PERIODIC = 0,
    LINK_ANSWER = 1
} link_class_t;

/* A received command, copied out of the decoder. */
typedef struct {
    uint8_t type;
    uint8_t len; /* payload bytes kept, <= LINK_CMD_PAYLOAD */
    uint16_t seq;
    uint8_t payload[LINK_CMD_PAYLOAD];
} link_cmd_t;

typedef struct {
    uint16_t seq;           /* next sequence number (every frame takes one, dropped or not) */
    uint32_t dropped;       /* frames not queued because the TX ring was full */
    bool text_mode;         /* orientation/raw as text lines; other frames are not sent in text mode */
    bool need_delim;        /* the next binary frame starts with a 0x00 (after boot, after text mode) */
    /* receive side: written in the UART interrupt, read by the thread */
    imuq_decoder_t rx;
    uint8_t rxbuf[32];      /* commands are short: a longer frame is counted as oversize and skipped */
    link_cmd_t cmds[LINK_CMD_QUEUE];
    volatile uint8_t cmd_head; /* next slot the interrupt fills */
    volatile uint8_t cmd_tail; /* next slot the thread takes */
    volatile uint32_t cmd_dropped; /* valid commands dropped because the queue was full */
} link_t;

/* Initialises l and installs its receiver on the UART (hal_uart_set_receiver; may precede hal_init). */
void link_init(link_t *l);
/* Encodes and queues one frame; false when it was dropped (counted). */
bool link_send(link_t *l, uint8_t type, const uint8_t *payload, size_t len, link_class_t c);
/* Queues a text line as it is (text mode); false when dropped (counted). */
bool link_send_line(link_t *l, const char *line, size_t len, link_class_t c);
/* A TEXT frame (binary mode) or a "# ..." line (text mode) with the NUL-terminated message (cut to
 * LINK_MAX_TEXT bytes). */
bool link_log(link_t *l, const char *msg, link_class_t c);
/* Switches between text lines and binary frames; after text mode the first binary frame starts with a 0x00, so it
 * is not glued to the last line. */
void link_set_text_mode(link_t *l, bool on);
/* True when a command waits in the queue. */
bool link_command_waiting(const link_t *l);
/* True when the TX ring has room for the answer to any command (LINK_ANSWER_MAX bytes). */
bool link_answer_room(void);
/* Takes the next queued command into *c; false when none waits. */
bool link_next_command(link_t *l, link_cmd_t *c);
/* The receive side's counters, for STATUS (cmd_* of imuq_losses_t; rx_overruns comes from the HAL). */
void link_rx_losses(const link_t *l, imuq_losses_t *out);

#endif
