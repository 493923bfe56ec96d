/* fuzz_rx.c: the frame decoder under a fuzzer: bytes in, every good SENSORS frame unpacked and
 * every good COMMAND frame checked and applied; counters and the overrides out.
 * As a library (ctypes): bl_fuzz_feed. As a program (AFL++ or a sanitizer run): stdin is one input. */
#include <stdio.h>
#include "bl_serial_layout.h"

#define ENC BL_SER_ENCODED_MAX(BL_PROG_MAX_FRAME)

/* Returns the SENSORS frames used; *cmds the COMMAND frames applied; mask_out the overrides'
 * mask (BL_PROG_SENSOR_MASK_BYTES), wire_out a sensors payload of zeros with the overrides put
 * in (BL_PROG_SENSORS_WIRE). Any of the outputs may be NULL. */
long bl_fuzz_feed(const uint8_t *p, size_t n, uint32_t *counts, uint8_t *mask_out, uint8_t *wire_out, long *cmds);
long bl_fuzz_feed(const uint8_t *p, size_t n, uint32_t *counts, uint8_t *mask_out, uint8_t *wire_out, long *cmds)
{
    uint8_t buf[ENC];
    bl_ser_rx rx;
    bl_ser_counters c = {0};
    bl_ser_frame f;
    BL_PROG_SENSORS s, ovr = {0}, z = {0};
    uint8_t mask[BL_PROG_SENSOR_MASK_BYTES] = {0};
    uint16_t last = 0, cmd_last = 0;
    uint8_t have = 0, cmd_have = 0;
    long used = 0, applied = 0;
    size_t i;
    bl_ser_rx_init(&rx, buf, (uint16_t)sizeof buf);
    for (i = 0; i < n; i++) {
        if (!bl_ser_rx_byte(&rx, p[i], &f, &c)) continue;
        if (f.type == BL_SER_COMMAND) {
            if (bl_ser_command_check(&bl_prog_sensors_layout, f.payload, f.len, &c) == 0
                && bl_ser_seq_accept(&cmd_last, &cmd_have, f.seq, &c)) {
                bl_ser_command_apply(&bl_prog_sensors_layout, f.payload, f.len, &ovr, mask);
                applied++;
            }
            continue;
        }
        if (f.type != BL_SER_SENSORS) { c.type++; continue; }
        if (bl_ser_take(&bl_prog_sensors_layout, &f, 0, &s, &last, &have, &c)) used++;
    }
    if (counts) {
        const uint32_t *q = &c.frames;
        for (i = 0; i < sizeof c / sizeof c.frames; i++) counts[i] = q[i];
    }
    if (mask_out)
        for (i = 0; i < sizeof mask; i++) mask_out[i] = mask[i];
    if (wire_out) {
        bl_ser_override(&bl_prog_sensors_layout, &ovr, mask, &z);
        bl_ser_pack(&bl_prog_sensors_layout, &z, wire_out);
    }
    if (cmds) *cmds = applied;
    return used;
}

/* STATUS both ways: counts (in bl_ser_counters' order) packed into out (BL_SER_STATUS_SIZE bytes),
 * then `in` (n bytes) unpacked into back; returns unpack's result. */
int bl_fuzz_status(const uint32_t *counts, uint8_t *out, const uint8_t *in, uint16_t n, uint32_t *back);
int bl_fuzz_status(const uint32_t *counts, uint8_t *out, const uint8_t *in, uint16_t n, uint32_t *back)
{
    bl_ser_counters c, d = {0};
    uint32_t *q = &c.frames;
    const uint32_t *r = &d.frames;
    size_t i;
    int rc;
    for (i = 0; i < sizeof c / sizeof c.frames; i++) q[i] = counts[i];
    bl_ser_status_pack(&c, out);
    rc = bl_ser_status_unpack(in, n, &d);
    for (i = 0; i < sizeof d / sizeof d.frames; i++) back[i] = r[i];
    return rc;
}

#ifdef BL_FUZZ_MAIN
int main(void)
{
    static uint8_t in[1 << 16];
    size_t n = fread(in, 1, sizeof in, stdin);
    return bl_fuzz_feed(in, n, NULL, NULL, NULL, NULL) < 0;
}
#endif
