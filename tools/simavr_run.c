/* simavr_run.c: runs firmware in simavr: one serial exchange at a time, or in real time on a pty.
 *
 * usage: simavr_run [-m MCU] [-f HZ] [-t CYCLES] [-P PROFILE] FIRMWARE.elf INPUT OUTPUT
 * INPUT holds on-wire frames (each ending in its 0 delimiter). Each is fed to UART0 and the
 * simulation runs until the firmware has sent one whole frame back (or CYCLES pass, default
 * 4000000); then the next. Every byte the firmware sent goes to OUTPUT. On stdout, one line a
 * program tick: "tick CYCLES", the cycles between the firmware's GPIOR0 = 1 and GPIOR0 = 0.
 *
 * usage: simavr_run -p [-m MCU] [-f HZ] [-s SECONDS] [-a CH=COUNT]... [-l LOG] FIRMWARE.elf
 * The robot on a pseudo-terminal: UART0 is bridged to a pty whose path is the first line on
 * stdout, and the simulation is paced to the wall clock (simulated time never runs ahead of
 * real time; it falls behind when the machine is slower) for SECONDS of simulated time (default
 * 5), or until SIGTERM/SIGINT. -a puts COUNT (0..1023 of AVcc) on analog input CH. LOG gets one
 * line an event, each with its cycle: "rx CYCLE HEX" a frame fed to the UART (its bytes on the
 * wire, the 0 included; the cycle of its last byte), "tx CYCLE HEX" a frame the firmware sent,
 * "pin CYCLE PORT BIT VALUE" an I/O pin that changed, "tick CYCLE LEN" a program tick (GPIOR0),
 * "reset CYCLE" a reset. SIGUSR1 resets the chip (as a brown-out or the reset button does: the
 * program starts again at the reset vector; the pty stays), so that a host's recovery can be tested.
 *
 * usage: simavr_run -p -b BOOT.hex [-m MCU] [...] [FIRMWARE.elf]
 * A board with its bootloader: BOOT.hex (an Arduino bootloader, e.g. Debian's arduino-core-avr
 * optiboot_atmega328.hex or stk500boot_v2_mega2560.hex) goes into flash at its own address and
 * the chip starts there, as the BOOTRST fuse makes it; the rest of flash is erased (0xFF) or holds
 * FIRMWARE.elf. The chip is held in reset until the first byte comes from the pty, then starts
 * as after an external reset (MCUSR's EXTRF): what an Arduino's DTR line does when a program
 * opens its port, so that avrdude finds the bootloader listening. What the bootloader writes
 * with SPM stays in flash across its watchdog reset, so the program it flashed then runs.
 * -d FILE writes the whole flash to FILE (binary) at the end.
 *
 * usage: simavr_run -x [-m MCU] [-f HZ] FIRMWARE.elf
 * Hardware in the loop, driven by simulated time (not the wall clock): each line on stdin
 * "R CYCLES HEX" feeds the on-wire bytes HEX ("-": none) to UART0 from now, at the line's rate,
 * and runs CYCLES cycles; the answer on stdout is a line "t CYCLE HEX" for each frame the firmware
 * finished sending in that time (CYCLE: its last byte out), "k START LEN" for each program tick
 * (GPIOR0), then "d CYCLE" (the cycle now). First, once the firmware sent its hello at start,
 * "ready CYCLE CYCLES_PER_BYTE". The UART takes a byte in 10 bit times of the baud rate the
 * firmware set (UBRR, U2X: 320 cycles at 500000 baud and 16 MHz), as the datasheet's UART does:
 * simavr 1.6's own takes 715 there (it does not halve for U2X).
 *
 * Build: cc -O2 simavr_run.c $(pkg-config --cflags --libs simavr) -lelf
 */
#define _DEFAULT_SOURCE
#define _XOPEN_SOURCE 600
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <simavr/avr_adc.h>
#include <simavr/avr_ioport.h>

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

/* the pty mode's state */
static int pty_mode;
static FILE *event_log;
static avr_t *the_avr;
/* bytes from the firmware not yet written to the pty: at most a USB serial adapter's buffer, the
 * oldest dropped past it (nobody reads the port: what a board sent then is gone, as on a real
 * line, and not handed to the next program that opens it) */
#define TX_Q_MAX 4096
static unsigned char tx_q[TX_Q_MAX];
static size_t tx_q_len;
static unsigned long tx_dropped;
static unsigned char tx_frame[4096];        /* the frame the firmware is sending, for the log */
static size_t tx_frame_len;
static volatile sig_atomic_t stop_now, reset_now;
static FILE *path_out;
static int hold_reset;                      /* -b: held in reset until the first byte from the pty */
static const char *dump_path;               /* -d: the flash, at the end */
static int hil_mode;                        /* -x */
/* -P FILE: the cycles of each instruction address inside program ticks (GPIOR0 = 1), over the
 * whole run and in its longest tick: "pc CYCLES_ALL CYCLES_WORST" a line (bench/firmware.py
 * --profile names the functions) */
static const char *prof_path;
static uint64_t *prof_all, *prof_tick, *prof_worst;
static avr_cycle_count_t prof_worst_len;
static size_t prof_n;

static void log_frame(const char *dir, const unsigned char *p, size_t n)
{
    size_t k;
    if (!event_log) return;
    fprintf(event_log, "%s %llu ", dir, (unsigned long long)the_avr->cycle);
    for (k = 0; k < n; k++) fprintf(event_log, "%02x", p[k]);
    fputc('\n', event_log);
}

static void on_uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    unsigned char b = (unsigned char)(value & 0xFF);
    (void)irq;
    (void)param;
    if (b == 0) frames_out++;
    if (hil_mode) {
        if (tx_frame_len < sizeof tx_frame) tx_frame[tx_frame_len++] = b;
        if (b == 0) {
            size_t k;
            printf("t %llu ", (unsigned long long)the_avr->cycle);
            for (k = 0; k < tx_frame_len; k++) printf("%02x", tx_frame[k]);
            putchar('\n');
            tx_frame_len = 0;
        }
        return;
    }
    if (!pty_mode) {
        fputc(b, out);
        return;
    }
    if (tx_q_len == sizeof tx_q) {
        memmove(tx_q, tx_q + 1, tx_q_len - 1);
        tx_q_len--;
        tx_dropped++;
    }
    tx_q[tx_q_len++] = b;
    if (tx_frame_len < sizeof tx_frame) tx_frame[tx_frame_len++] = b;
    if (b == 0) {
        log_frame("tx", tx_frame, tx_frame_len);
        tx_frame_len = 0;
    }
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    static uint8_t last[16];
    intptr_t port = (intptr_t)param;
    uint8_t bit = (uint8_t)(irq->irq & 7u), m = (uint8_t)(1u << bit), v = (uint8_t)(value ? m : 0);
    if ((last[port] & m) == v) return;
    last[port] = (uint8_t)((last[port] & ~m) | v);
    if (event_log)
        fprintf(event_log, "pin %llu %c %u %u\n", (unsigned long long)the_avr->cycle, (char)('A' + port), bit,
                value ? 1u : 0u);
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
        if (prof_tick) {
            size_t k;
            if (avr->cycle - tick_start > prof_worst_len) {
                prof_worst_len = avr->cycle - tick_start;
                memcpy(prof_worst, prof_tick, prof_n * sizeof *prof_tick);
            }
            for (k = 0; k < prof_n; k++) {
                prof_all[k] += prof_tick[k];
                prof_tick[k] = 0;
            }
        }
        if (hil_mode) {
            printf("k %llu %llu\n", (unsigned long long)tick_start, (unsigned long long)(avr->cycle - tick_start));
        } else if (pty_mode) {
            if (event_log)
                fprintf(event_log, "tick %llu %llu\n", (unsigned long long)tick_start,
                        (unsigned long long)(avr->cycle - tick_start));
        } else {
            printf("tick %llu\n", (unsigned long long)(avr->cycle - tick_start));
        }
        ticks++;
    }
    avr->data[addr] = v;
}

/* one instruction (or an interrupt's entry), its cycles counted at its address inside a tick */
static int step(avr_t *avr)
{
    avr_flashaddr_t pc;
    avr_cycle_count_t c;
    int st;
    if (!prof_tick || !avr->data[GPIOR0_DATA]) return avr_run(avr);
    pc = avr->pc;
    c = avr->cycle;
    st = avr_run(avr);
    if (pc / 2 < prof_n) prof_tick[pc / 2] += avr->cycle - c;
    return st;
}

static int write_profile(void)
{
    FILE *f = fopen(prof_path, "w");
    size_t k;
    if (!f) {
        fprintf(stderr, "error: cannot write %s\n", prof_path);
        return 1;
    }
    for (k = 0; k < prof_n; k++)
        if (prof_all[k] || prof_worst[k])
            fprintf(f, "%zx %llu %llu\n", 2 * k, (unsigned long long)prof_all[k], (unsigned long long)prof_worst[k]);
    fclose(f);
    return 0;
}

static void on_stop(int sig)
{
    (void)sig;
    stop_now = 1;
}

static void on_reset(int sig)
{
    (void)sig;
    reset_now = 1;
}

/* simavr's own sleep would wait in real time; the pty loop paces the clock itself */
static void sleep_none(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long;
}

static long long wall_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int run_pty(avr_t *avr, unsigned long freq, double seconds, const char *log_path, int nadc,
                   const int *adc_ch, const int *adc_count)
{
    static unsigned char in_q[1 << 16], in_frame[4096];
    size_t in_len = 0, in_pos = 0, in_frame_len = 0;
    avr_irq_t *in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_cycle_count_t end = (avr_cycle_count_t)(seconds * (double)freq);
    struct termios tio;
    struct sigaction sa;
    long long t0;
    int master, slave, k, state = cpu_Running;
    intptr_t port;
    const char *name;

    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0 || !(name = ptsname(master))) {
        fprintf(stderr, "error: cannot make a pty: %s\n", strerror(errno));
        return 2;
    }
    /* hold the slave open so that a host closing it does not hang the master up */
    slave = open(name, O_RDWR | O_NOCTTY);
    if (slave < 0 || tcgetattr(slave, &tio) != 0) {
        fprintf(stderr, "error: %s: %s\n", name, strerror(errno));
        return 2;
    }
    cfmakeraw(&tio);
    tcsetattr(slave, TCSANOW, &tio);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    if (log_path) {
        event_log = fopen(log_path, "w");
        if (!event_log) {
            fprintf(stderr, "error: %s: %s\n", log_path, strerror(errno));
            return 2;
        }
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sa.sa_handler = on_reset;
    sigaction(SIGUSR1, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    avr->sleep = sleep_none;
    avr->vcc = avr->avcc = avr->aref = 5000;
    for (port = 0; port < 12; port++) {
        avr_irq_t *pins = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ((char)('A' + port)), 0);
        if (!pins) continue;
        for (k = 0; k < 8; k++) avr_irq_register_notify(pins + k, on_pin, (void *)port);
    }
    for (k = 0; k < nadc; k++) {
        /* simavr converts millivolts to counts as mV * 1023 / AVcc, rounding down: round up here */
        uint32_t mv = (uint32_t)((adc_count[k] * 5000 + 1022) / 1023);
        avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + adc_ch[k]), mv);
    }
    fprintf(path_out, "%s\n", name);
    fflush(path_out);

    while (hold_reset && !stop_now) {
        /* the reset line held: nothing runs until a program talks to the port */
        struct pollfd pf;
        pf.fd = master;
        pf.events = POLLIN;
        pf.revents = 0;
        if (poll(&pf, 1, 100) > 0 && (pf.revents & POLLIN)) {
            hold_reset = 0;
            avr_reset(avr);
            avr_regbit_setto(avr, avr->reset_flags.extrf, 1);
            if (event_log) fprintf(event_log, "reset %llu\n", (unsigned long long)avr->cycle);
        }
    }
    t0 = wall_ns();
    while (avr->cycle < end && !stop_now) {
        long long target = (long long)((double)(wall_ns() - t0) * 1e-9 * (double)freq);
        ssize_t n;
        struct pollfd pf;
        if (target > (long long)end) target = (long long)end;
        if (reset_now) {
            /* the chip starts again; a byte half sent is lost with the UART's state */
            reset_now = 0;
            avr_reset(avr);
            tx_frame_len = 0;
            if (event_log) fprintf(event_log, "reset %llu\n", (unsigned long long)avr->cycle);
        }
        /* bytes from the host, then on to the UART as its FIFO takes them */
        if (in_pos == in_len) in_pos = in_len = 0;
        n = read(master, in_q + in_len, sizeof in_q - in_len);
        if (n > 0) in_len += (size_t)n;
        while (in_pos < in_len && !xoff) {
            unsigned char b = in_q[in_pos++];
            avr_raise_irq(in_irq, b);
            if (in_frame_len < sizeof in_frame) in_frame[in_frame_len++] = b;
            if (b == 0) {
                log_frame("rx", in_frame, in_frame_len);
                in_frame_len = 0;
            }
        }
        /* run up to now, a millisecond at most between looks at the pty */
        {
            avr_cycle_count_t stop_at = avr->cycle + freq / 1000;
            if ((long long)stop_at > target) stop_at = (avr_cycle_count_t)target;
            while (avr->cycle < stop_at && state != cpu_Done && state != cpu_Crashed) {
                state = avr_run(avr);
                if (xoff == 0 && in_pos < in_len) break;
            }
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "error: the firmware %s at cycle %llu\n", state == cpu_Done ? "stopped" : "crashed",
                    (unsigned long long)avr->cycle);
            return 1;
        }
        if (tx_q_len) {
            n = write(master, tx_q, tx_q_len);
            if (n > 0) {
                memmove(tx_q, tx_q + n, tx_q_len - (size_t)n);
                tx_q_len -= (size_t)n;
            }
        }
        if ((long long)avr->cycle >= target && avr->cycle < end) {
            pf.fd = master;
            pf.events = POLLIN;
            pf.revents = 0;
            (void)poll(&pf, 1, 1);
        }
    }
    if (event_log) fclose(event_log);
    if (dump_path) {
        FILE *d = fopen(dump_path, "wb");
        if (!d || fwrite(avr->flash, 1, avr->flashend + 1, d) != avr->flashend + 1 || fclose(d) != 0) {
            fprintf(stderr, "error: %s: cannot write the flash\n", dump_path);
            return 2;
        }
    }
    fprintf(stderr, "simavr_run: %.3f s simulated in %.3f s, %lu ticks, %lu frames out, %lu bytes dropped unread\n",
            (double)avr->cycle / (double)freq, (double)(wall_ns() - t0) * 1e-9, ticks, frames_out, tx_dropped);
    close(slave);
    close(master);
    return 0;
}

/* UART0's module, to give it the datasheet's byte time */
static avr_uart_t *uart0(avr_t *avr)
{
    avr_io_t *io;
    for (io = avr->io_port; io; io = io->next)
        if (io->kind && !strcmp(io->kind, "uart") && ((avr_uart_t *)io)->name == '0') return (avr_uart_t *)io;
    return NULL;
}

static avr_cycle_count_t line_byte_cycles(avr_t *avr, avr_uart_t *u)
{
    unsigned ubrr = ((unsigned)avr_regbit_get(avr, u->ubrrh) << 8) | avr_regbit_get(avr, u->ubrrl);
    return (avr_cycle_count_t)10u * (avr_regbit_get(avr, u->u2x) ? 8u : 16u) * (ubrr + 1u);
}

static int hex_nibble(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* -x: see the usage above */
static int run_hil(avr_t *avr, unsigned long limit)
{
    static char line[1 << 16];
    static unsigned char in[1 << 15];
    avr_irq_t *in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_uart_t *u = uart0(avr);
    int state = cpu_Running;
    if (!u) {
        fprintf(stderr, "error: no UART0 in this simavr core\n");
        return 2;
    }
    while (frames_out < 2 && avr->cycle < limit && state != cpu_Done && state != cpu_Crashed) state = avr_run(avr);
    u->cycles_per_byte = line_byte_cycles(avr, u);
    printf("ready %llu %llu\n", (unsigned long long)avr->cycle, (unsigned long long)u->cycles_per_byte);
    fflush(stdout);
    while (fgets(line, sizeof line, stdin)) {
        unsigned long long n;
        char hex[8];
        size_t len = 0, pos = 0, k;
        const char *h;
        avr_cycle_count_t end;
        if (sscanf(line, "R %llu %7s", &n, hex) != 2) {
            fprintf(stderr, "error: -x: not a command: %s", line);
            return 2;
        }
        h = strchr(strchr(line, ' ') + 1, ' ') + 1;
        for (k = 0; hex_nibble(h[k]) >= 0 && hex_nibble(h[k + 1]) >= 0 && len < sizeof in; k += 2)
            in[len++] = (unsigned char)(hex_nibble(h[k]) * 16 + hex_nibble(h[k + 1]));
        u->cycles_per_byte = line_byte_cycles(avr, u);
        end = avr->cycle + n;
        while (avr->cycle < end && state != cpu_Done && state != cpu_Crashed) {
            while (pos < len && !xoff) avr_raise_irq(in_irq, in[pos++]);
            state = avr_run(avr);
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "error: the firmware %s at cycle %llu\n", state == cpu_Done ? "stopped" : "crashed",
                    (unsigned long long)avr->cycle);
            return 1;
        }
        printf("d %llu\n", (unsigned long long)avr->cycle);
        fflush(stdout);
    }
    return 0;
}

/* An Intel hex file into flash (records 00 data, 01 end, 02 and 04 extended addresses; 03 and 05,
 * start addresses, ignored: simavr's own reader refuses them). Returns the lowest address
 * written, or -1 with a message. */
static long load_hex(const char *path, uint8_t *flash, uint32_t size)
{
    FILE *f = fopen(path, "r");
    char line[600];
    uint32_t base = 0;
    long low = -1;
    int lineno = 0;
    if (!f) {
        fprintf(stderr, "error: %s: %s\n", path, strerror(errno));
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        unsigned n, addr, type, k, b, sum = 0;
        lineno++;
        if (line[0] != ':') continue;
        if (sscanf(line + 1, "%2x%4x%2x", &n, &addr, &type) != 3 || strlen(line) < 11 + 2 * n) goto bad;
        sum = n + (addr >> 8) + (addr & 0xFF) + type;
        for (k = 0; k <= n; k++) {
            if (sscanf(line + 9 + 2 * k, "%2x", &b) != 1) goto bad;
            sum += b;
            if (k < n && type == 0) {
                uint32_t at = base + addr + k;
                if (at >= size) {
                    fprintf(stderr, "error: %s:%d: address 0x%x is past the end of flash (%u bytes)\n", path, lineno,
                            (unsigned)at, (unsigned)size);
                    fclose(f);
                    return -1;
                }
                flash[at] = (uint8_t)b;
                if (low < 0 || at < (uint32_t)low) low = (long)at;
            }
        }
        if (sum & 0xFF) goto bad;
        if (type == 1) break;
        if (type == 2 || type == 4) {
            unsigned hi;
            if (n != 2 || sscanf(line + 9, "%4x", &hi) != 1) goto bad;
            base = type == 2 ? hi << 4 : hi << 16;
        }
    }
    fclose(f);
    if (low < 0) fprintf(stderr, "error: %s: no data\n", path);
    return low;
bad:
    fprintf(stderr, "error: %s:%d: not an Intel hex record\n", path, lineno);
    fclose(f);
    return -1;
}

int main(int argc, char **argv)
{
    const char *mcu = "atmega328p", *log_path = NULL, *boot_path = NULL;
    unsigned long freq = 16000000UL, limit = 4000000UL;
    double seconds = 5.0;
    int adc_ch[16], adc_count[16], nadc = 0;
    elf_firmware_t fw;
    avr_t *avr;
    avr_irq_t *in_irq;
    FILE *in;
    unsigned char *buf;
    long n, pos = 0;
    int i = 1;
    while (i < argc && argv[i][0] == '-') {
        if (!strcmp(argv[i], "-p")) {
            pty_mode = 1;
            i++;
            continue;
        }
        if (!strcmp(argv[i], "-x")) {
            hil_mode = 1;
            i++;
            continue;
        }
        if (i + 1 >= argc) break;
        if (!strcmp(argv[i], "-m")) mcu = argv[i + 1];
        else if (!strcmp(argv[i], "-f")) freq = strtoul(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "-t")) limit = strtoul(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "-s")) seconds = strtod(argv[i + 1], NULL);
        else if (!strcmp(argv[i], "-l")) log_path = argv[i + 1];
        else if (!strcmp(argv[i], "-b")) boot_path = argv[i + 1];
        else if (!strcmp(argv[i], "-d")) dump_path = argv[i + 1];
        else if (!strcmp(argv[i], "-P")) prof_path = argv[i + 1];
        else if (!strcmp(argv[i], "-a") && nadc < 16
                 && sscanf(argv[i + 1], "%d=%d", &adc_ch[nadc], &adc_count[nadc]) == 2 && adc_ch[nadc] >= 0
                 && adc_ch[nadc] < 16 && adc_count[nadc] >= 0 && adc_count[nadc] < 1024)
            nadc++;
        else break;
        i += 2;
    }
    if (argc - i != (pty_mode || hil_mode ? 1 : 3) && !(pty_mode && boot_path && argc == i)) {
        fprintf(stderr, "usage: simavr_run [-m MCU] [-f HZ] [-t CYCLES] FIRMWARE.elf INPUT OUTPUT\n"
                        "       simavr_run -p [-m MCU] [-f HZ] [-s SECONDS] [-a CH=COUNT]... [-l LOG] FIRMWARE.elf\n"
                        "       simavr_run -p -b BOOT.hex [-m MCU] [...] [FIRMWARE.elf]\n");
        return 2;
    }
    if (pty_mode) {
        /* simavr's own messages go to stderr: stdout is for the pty's path alone */
        fflush(stdout);
        path_out = fdopen(dup(1), "w");
        dup2(2, 1);
    }
    memset(&fw, 0, sizeof fw);
    if (boot_path && i == argc) {
        /* a bare board: the bootloader alone */
    } else if (elf_read_firmware(argv[i], &fw) != 0) {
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
    if (boot_path) {
        long start;
        memset(avr->flash, 0xFF, avr->flashend + 1);     /* erased */
        if (i < argc) avr_load_firmware(avr, &fw);
        start = load_hex(boot_path, avr->flash, avr->flashend + 1);
        if (start < 0) return 2;
        avr->codeend = avr->flashend;
        avr->reset_pc = avr->pc = (avr_flashaddr_t)start;   /* BOOTRST: the boot section's reset vector */
        hold_reset = 1;
    } else {
        avr_load_firmware(avr, &fw);
    }
    the_avr = avr;
    {
        /* simavr's UART sleeps 1 us of wall time at each poll of an empty receiver (a busy-wait
         * loop, as bootloaders have): not here, where simulated time is paced, or not, on its own */
        uint32_t flags = 0;
        avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
        flags &= ~(uint32_t)(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
        avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    }
    if (hil_mode) {
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, NULL);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
        avr_register_io_write(avr, GPIOR0_DATA, on_gpior0, NULL);
        return run_hil(avr, limit);
    }
    if (pty_mode) {
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_uart_out, NULL);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
        avr_register_io_write(avr, GPIOR0_DATA, on_gpior0, NULL);
        return run_pty(avr, freq, seconds, log_path, nadc, adc_ch, adc_count);
    }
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
    if (prof_path) {
        prof_n = ((size_t)avr->flashend + 1) / 2;
        prof_all = calloc(prof_n, sizeof *prof_all);
        prof_tick = calloc(prof_n, sizeof *prof_tick);
        prof_worst = calloc(prof_n, sizeof *prof_worst);
        if (!prof_all || !prof_tick || !prof_worst) return 2;
    }

    /* let the firmware set up its UART and send what it sends at start, before the first byte:
     * a lone delimiter and its hello (two "frames"), after its P_init */
    while (frames_out < 2 && avr->cycle < limit) {
        int st = step(avr);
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
                state = step(avr);
            }
        }
        while (frames_out < want && avr->cycle - t0 < limit && state != cpu_Done && state != cpu_Crashed)
            state = step(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "error: the firmware %s at cycle %llu\n", state == cpu_Done ? "stopped" : "crashed",
                    (unsigned long long)avr->cycle);
            return 1;
        }
    }
    fflush(out);
    if (prof_path && write_profile() != 0) return 2;
    fprintf(stderr, "simavr_run: %lu ticks, %lu frames out, %llu cycles\n", ticks, frames_out,
            (unsigned long long)avr->cycle);
    return 0;
}
