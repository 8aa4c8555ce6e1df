/* link: the device side of the wire protocol: numbered frames into the UART TX ring (a full ring drops the frame
 * and counts it, never waits), text mode lines, and the command decoder, which runs in the UART receive interrupt
 * and queues whole commands (a full queue drops the command and counts it: no command is lost unseen). */
#include "link.h"

#include "hal.h"

/* The compiler may not move the slot's bytes across the index that publishes them (one core: no fence needed). */
#define COMPILER_BARRIER() __asm__ volatile("" ::: "memory")

/* UART receive interrupt: one byte into the decoder; a completed command into the queue. */
static bool link_rx_byte(void *ctx, uint8_t byte)
{
    link_t *l = (link_t *)ctx;
    imuq_frame_t f;
    if (!imuq_decoder_push(&l->rx, byte, &f)) {
        return false;
    }
    uint8_t head = l->cmd_head;
    if ((uint8_t)(head - l->cmd_tail) >= LINK_CMD_QUEUE) {
        l->cmd_dropped = l->cmd_dropped + 1u;
        return false;
    }
    link_cmd_t *c = &l->cmds[head & (LINK_CMD_QUEUE - 1u)];
    c->type = f.type;
    c->seq = f.seq;
    c->len = (uint8_t)(f.len < LINK_CMD_PAYLOAD ? f.len : LINK_CMD_PAYLOAD);
    for (uint8_t i = 0; i < c->len; i++) {
        c->payload[i] = f.payload[i];
    }
    COMPILER_BARRIER();
    l->cmd_head = (uint8_t)(head + 1u);
    return true;
}

void link_init(link_t *l)
{
    l->seq = 0;
    l->dropped = 0;
    l->text_mode = false;
    l->need_delim = true; /* the host may hold the fragment of a frame cut by our reset */
    l->cmd_head = 0;
    l->cmd_tail = 0;
    l->cmd_dropped = 0;
    imuq_decoder_init(&l->rx, l->rxbuf, sizeof l->rxbuf);
    hal_uart_set_receiver(link_rx_byte, l);
}

static bool room_for(size_t n, link_class_t c)
{
    size_t keep = c == LINK_ANSWER ? 0u : (size_t)LINK_ANSWER_MAX;
    return hal_uart_tx_free() >= n + keep;
}

bool link_send(link_t *l, uint8_t type, const uint8_t *payload, size_t len, link_class_t c)
{
    uint8_t wire[1u + IMUQ_FRAME_WIRE_LEN(LINK_MAX_PAYLOAD)];
    uint16_t seq = l->seq;
    l->seq = (uint16_t)(seq + 1u);
    size_t at = l->need_delim ? 1u : 0u;
    wire[0] = 0u;
    size_t n = imuq_frame_encode(type, seq, payload, len, &wire[at], sizeof wire - at);
    if (n == 0u || !room_for(at + n, c) || !hal_uart_write(wire, at + n)) {
        l->dropped++;
        return false;
    }
    l->need_delim = false;
    return true;
}

bool link_send_line(link_t *l, const char *line, size_t len, link_class_t c)
{
    if (!room_for(len, c) || !hal_uart_write((const uint8_t *)line, len)) {
        l->dropped++;
        return false;
    }
    return true;
}

bool link_log(link_t *l, const char *msg, link_class_t c)
{
    size_t n = 0;
    while (msg[n] != '\0' && n < LINK_MAX_TEXT) {
        n++;
    }
    if (l->text_mode) {
        char line[LINK_MAX_TEXT + 4u];
        line[0] = '#';
        line[1] = ' ';
        for (size_t i = 0; i < n; i++) {
            line[2 + i] = msg[i];
        }
        line[2 + n] = '\r';
        line[3 + n] = '\n';
        return link_send_line(l, line, n + 4u, c);
    }
    return link_send(l, IMUQ_FT_TEXT, (const uint8_t *)msg, n, c);
}

void link_set_text_mode(link_t *l, bool on)
{
    if (l->text_mode && !on) {
        l->need_delim = true;
    }
    l->text_mode = on;
}

bool link_command_waiting(const link_t *l)
{
    return l->cmd_head != l->cmd_tail;
}

bool link_answer_room(void)
{
    return hal_uart_tx_free() >= LINK_ANSWER_MAX;
}

bool link_next_command(link_t *l, link_cmd_t *c)
{
    uint8_t tail = l->cmd_tail;
    if (tail == l->cmd_head) {
        return false;
    }
    COMPILER_BARRIER();
    { /* *c = the queued command, byte by byte (no memcpy linked for it) */
        const unsigned char *from = (const unsigned char *)&l->cmds[tail & (LINK_CMD_QUEUE - 1u)];
        unsigned char *to = (unsigned char *)c;
        for (size_t k = 0; k < sizeof *c; k++) {
            to[k] = from[k];
        }
    }
    COMPILER_BARRIER();
    l->cmd_tail = (uint8_t)(tail + 1u);
    return true;
}

/* Each counter is one aligned 32-bit word written only by the interrupt: read once, it is consistent. */
static uint32_t read_once(const uint32_t *p)
{
    return *(const volatile uint32_t *)p;
}

void link_rx_losses(const link_t *l, imuq_losses_t *out)
{
    const imuq_decoder_stats_t *s = &l->rx.stats;
    out->cmd_errors = read_once(&s->crc_errors) + read_once(&s->cobs_errors) + read_once(&s->short_frames);
    out->cmd_oversize = read_once(&s->oversize);
    out->cmd_received = read_once(&s->frames);
    out->cmd_dropped = l->cmd_dropped;
}
