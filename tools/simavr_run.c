/* simavr_run.c: runs firmware in simavr, one serial exchange at a time, counting each tick's cycles.
 *
 * usage: simavr_run [-m MCU] [-f HZ] [-t CYCLES] FIRMWARE.elf INPUT OUTPUT
 * INPUT holds on-wire frames (each ending in its 0 delimiter). Each is fed to UART0 and the
 * simulation runs until the firmware has sent one whole frame back (or CYCLES pass, default
 * 4000000); then the next. Every byte the firmware sent goes to OUTPUT. On stdout, one line a
 * program tick: "tick CYCLES", the cycles between the firmware's GPIOR0 = 1 and GPIOR0 = 0.
 * Build: cc -O2 simavr_run.c $(pkg-config --cflags --libs simavr) -lelf
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>

#define GPIOR0_DATA 0x3E   /* GPIOR0's data-space address on the ATmega328P and 2560 */

static FILE *out;
static unsigned long frames_out;
static int xoff;
static avr_cycle_count_t tick_start;
static unsigned long ticks;

static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    fputc((int)(value & 0xFF), out);
    if ((value & 0xFF) == 0) frames_out++;
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    xoff = 0;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)value; (void)param;
    xoff = 1;
}

static void on_gpior0(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)param;
    if (v && !avr->data[addr]) tick_start = avr->cycle;
    if (!v && avr->data[addr]) {
        printf("tick %llu\n", (unsigned long long)(avr->cycle - tick_start));
        ticks++;
    }
    avr->data[addr] = v;
}

int main(int argc, char **argv)
{
    const char *mcu = "atmega328p";
    unsigned long freq = 16000000UL, limit = 4000000UL;
    elf_firmware_t fw;
    avr_t *avr;
    avr_irq_t *in_irq;
    FILE *in;
    unsigned char *buf;
    long n, pos = 0;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i += 2) {
        if (i + 1 >= argc) break;
        if (!strcmp(argv[i], "-m")) mcu = argv[i + 1];
        else if (!strcmp(argv[i], "-f")) freq = strtoul(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "-t")) limit = strtoul(argv[i + 1], NULL, 10);
        else break;
    }
    if (argc - i != 3) {
        fprintf(stderr, "usage: simavr_run [-m MCU] [-f HZ] [-t CYCLES] FIRMWARE.elf INPUT OUTPUT\n");
        return 2;
    }
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[i], &fw) != 0) {
        fprintf(stderr, "error: %s: cannot read the firmware\n", argv[i]);
        return 2;
    }
    avr = avr_make_mcu_by_name(mcu);
    if (!avr) {
        fprintf(stderr, "error: simavr knows no MCU `%s`\n", mcu);
        return 2;
    }
    avr_init(avr);
    avr->frequency = (uint32_t)freq;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    in = fopen(argv[i + 1], "rb");
    out = fopen(argv[i + 2], "wb");
    if (!in || !out) {
        fprintf(stderr, "error: cannot open %s or %s\n", argv[i + 1], argv[i + 2]);
        return 2;
    }
    fseek(in, 0, SEEK_END);
    n = ftell(in);
    fseek(in, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, in) != (size_t)n) {
        fprintf(stderr, "error: cannot read %s\n", argv[i + 1]);
        return 2;
    }
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
    in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_register_io_write(avr, GPIOR0_DATA, on_gpior0, NULL);

    /* let the firmware set up its UART before the first byte */
    while (avr->cycle < 50000) {
        int st = avr_run(avr);
        if (st == cpu_Done || st == cpu_Crashed) break;
    }
    while (pos < n) {
        unsigned long want = frames_out + 1;
        avr_cycle_count_t t0 = avr->cycle;
        int state = cpu_Running;
        /* one frame in, as fast as the UART's FIFO takes it */
        while (pos < n && state != cpu_Done && state != cpu_Crashed) {
            if (!xoff) {
                unsigned char b = buf[pos++];
                avr_raise_irq(in_irq, b);
                if (b == 0) break;
            } else {
                state = avr_run(avr);
            }
        }
        while (frames_out < want && avr->cycle - t0 < limit && state != cpu_Done && state != cpu_Crashed)
            state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "error: the firmware %s at cycle %llu\n", state == cpu_Done ? "stopped" : "crashed",
                    (unsigned long long)avr->cycle);
            return 1;
        }
    }
    fflush(out);
    fprintf(stderr, "simavr_run: %lu ticks, %lu frames out, %llu cycles\n", ticks, frames_out,
            (unsigned long long)avr->cycle);
    return 0;
}
